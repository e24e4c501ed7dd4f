"""The svg renderer: vector line drawings, with and without hidden-line removal."""

import xml.etree.ElementTree as ET

import numpy as np
import pytest

import charli
from charli.errors import CharliError
from charli.render.svg import SVGRenderer
from render_helpers import box, example, ink

SVG = "{http://www.w3.org/2000/svg}"
FRONT = "camera(45) lookat(<0, 0, 5>, <0, 0, 0>);\n"
CORNER = "camera(40) lookat(<3, 2.5, 4>, <0, 0, 0>);\n"


def paths(text):
    root = ET.fromstring(text)
    assert root.tag == SVG + "svg"
    return root.findall(f".//{SVG}path")


def segments(text):
    """Every straight piece drawn: the M...L pairs of line paths and the sides of face paths."""
    n = 0
    for p in paths(text):
        d = p.get("d")
        if d.endswith("Z"):
            n += d.count("L") + 1
        else:
            n += d.count("M")
    return n


def test_the_h_fractal_is_31_lines():
    k = example("h.charli")
    text = SVGRenderer(size=(400, 300), hidden=False).svg(k.goto_frame(0))
    assert segments(text) == 31
    root = ET.fromstring(text)
    assert root.get("width") == "400" and root.get("height") == "300"


def test_hidden_line_removal_draws_only_the_faces_a_closed_cube_turns_to_the_camera():
    k = charli.loads(CORNER + "cube(1);")
    hidden = SVGRenderer(size=(200, 200)).svg(k.goto_frame(0))
    faces = [p for p in paths(hidden) if p.get("d").endswith("Z")]
    assert len(faces) == 3                              # top, front, right
    assert all(p.get("fill") == "#ffffff" for p in faces)
    every = SVGRenderer(size=(200, 200), hidden=False).svg(k.goto_frame(0))
    assert segments(every) == 12                        # each edge once


def test_faces_are_painted_far_to_near():
    k = charli.loads(FRONT + "cube(1) colour(1, 0, 0) translatez(-3); cube(1) colour(0, 0, 1);")
    colours = [p.get("stroke") for p in paths(SVGRenderer(size=(200, 200)).svg(k.goto_frame(0)))]
    assert colours.index("#ff0000") < colours.index("#0000ff")
    assert max(i for i, c in enumerate(colours) if c == "#ff0000") < colours.index("#0000ff")


def test_an_open_polygon_is_drawn_from_behind_too():
    back = charli.loads(FRONT + "polygon(<-1, -1, 0>, <-1, 1, 0>, <1, 1, 0>, <1, -1, 0>);")
    assert len(paths(SVGRenderer(size=(100, 100)).svg(back.goto_frame(0)))) == 1


def test_lines_behind_the_camera_are_clipped():
    k = charli.loads(FRONT + "line(<0, 0, 0>, <0, 0, 10>);")
    text = SVGRenderer(size=(100, 100)).svg(k.goto_frame(0))
    for p in paths(text):
        nums = [float(x) for x in p.get("d").replace("M", " ").replace("L", " ").split()]
        assert all(abs(x) < 1e6 for x in nums)


def test_render_rasterises_the_same_drawing():
    k = example("h.charli")
    px = SVGRenderer(size=(320, 240)).render(k.goto_frame(0))
    assert px.shape == (240, 320, 3) and px.dtype == np.uint8
    drawn = ink(px)
    row = drawn[118:123].any(axis=0)
    assert row[int(320 * 0.3): int(320 * 0.7)].all()     # the first line runs across the middle
    x0, y0, x1, y1 = box(drawn)
    assert x0 > 0 and y0 > 0 and x1 < 319 and y1 < 239


def test_colours_and_opacity_are_kept():
    k = charli.loads(FRONT + "line(<-1, 0, 0>, <1, 0, 0>) colour(0, 0.5, 1) opacity(0.5);")
    (p,) = paths(SVGRenderer(size=(100, 100)).svg(k.goto_frame(0)))
    assert p.get("stroke") == "#0080ff" and p.get("stroke-opacity") == "0.5"


def test_the_same_camera_as_gl():
    # the gl renderer's camera puts the cube in the middle; so does the svg renderer's
    k = charli.loads("camera(45) lookat(<1, 0, 5>, <1, 0, 0>); cube(1);")
    drawn = ink(SVGRenderer(size=(160, 120)).render(k.goto_frame(0)))
    x0, y0, x1, y1 = box(drawn)
    assert (x0 + x1) / 2 < 60


def test_write_is_atomic_and_well_formed(tmp_path):
    out = tmp_path / "body.svg"
    SVGRenderer(size=(300, 400)).write(example("body_fixed.charli").goto_frame(0), out)
    assert paths(out.read_text())
    assert [p.name for p in tmp_path.iterdir()] == ["body.svg"]


def test_refuses_types_it_does_not_accept():
    from charli.kernel.registry import Registry
    from charli.types.base import Geometry, Primitive

    class Blob(Primitive):
        name = "blobby"

        def build(self, args, settings):
            return Geometry(np.zeros((3, 3)), faces=((0, 1, 2),))

    reg = Registry.default()
    reg.register(Blob)
    with pytest.raises(CharliError, match="svg renderer cannot draw `blobby`"):
        SVGRenderer().svg(charli.loads("blobby;", registry=reg).goto_frame(0))
