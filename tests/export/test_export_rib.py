"""RenderMan RIB export: well formed, and an interpretation of the stream gives the kernel's scene."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest

import charli
from charli.export import export
from charli.export.sampling import animation_frames, realise

from export_helpers import balanced, kernel_drawn, rib_frames, rib_requests

THESIS = Path(__file__).resolve().parents[2] / "examples" / "thesis"
KNOWN = {"version", "FrameBegin", "FrameEnd", "WorldBegin", "WorldEnd", "AttributeBegin", "AttributeEnd",
         "ObjectBegin", "ObjectEnd", "ObjectInstance", "Display", "Format", "Projection", "Scale",
         "ConcatTransform", "LightSource", "Color", "Opacity", "Surface", "PointsPolygons", "Curves",
         "TransformBegin", "TransformEnd", "CoordSysTransform"}


def thesis(name: str):
    return charli.load(THESIS / f"{name}.charli")


def check(text: str, k, frames):
    requests = rib_requests(text)
    assert balanced(requests)
    assert {name for name, _ in requests} <= KNOWN
    assert text.startswith("##RenderMan RIB\n")
    got = rib_frames(requests)
    assert [f["number"] for f in got] == list(frames)
    for frame in got:
        r = realise(k, frame["number"])
        expected = kernel_drawn(r)
        assert len(frame["prims"]) == len(expected)
        for (req, pts, args), (role, w) in zip(frame["prims"], expected):
            assert req == ("Curves" if role == "line" else "PointsPolygons")
            np.testing.assert_allclose(pts, w, atol=1e-6)
            if req == "PointsPolygons":
                counts, verts = args[0], args[1]
                assert sum(counts) == len(verts) and max(verts) < len(pts)
    return got


@pytest.mark.parametrize("name", ["body_fixed", "tree", "h", "two_lines", "colours", "h_animated"])
def test_conformance_examples(tmp_path, name):
    k = thesis(name)
    out = tmp_path / f"{name}.rib"
    assert export(k, out) == [str(out)]
    frames = animation_frames(k)
    check(out.read_text(), k, frames)


def test_the_camera_transform_makes_renderman_camera_space(tmp_path):
    k = charli.loads("camera(30) lookat(<3, 4, 5>, <0, 0, 0>); cube(1) colour(1, 0, 0);")
    export(k, tmp_path / "c.rib", size=(400, 800))
    text = (tmp_path / "c.rib").read_text()
    (frame,) = check(text, k, range(0, 1))
    cam = frame["camera"]
    eye = np.array([3.0, 4.0, 5.0, 1.0])
    np.testing.assert_allclose((cam @ eye)[:3], 0, atol=1e-7)  # 9 significant digits
    # the target is straight ahead, on +z (RenderMan's camera space is left-handed, looking down +z)
    ahead = cam @ np.array([0.0, 0.0, 0.0, 1.0])
    np.testing.assert_allclose(ahead[:2], 0, atol=1e-7)
    assert ahead[2] == pytest.approx(math.sqrt(50), abs=1e-6)
    # up stays up, right stays right
    r = k.goto_frame(0)
    m = r.cameras[0].world_matrix
    assert (cam @ np.r_[m[:3, 3] + m[:3, 1], 1])[1] > 0.99
    assert (cam @ np.r_[m[:3, 3] + m[:3, 0], 1])[0] > 0.99
    # a portrait picture: the fov is the horizontal one (the shorter side)
    proj = [a for n, a in frame["requests"] if n == "Projection"][0]
    assert proj[0] == "perspective" and proj[1] == "fov"
    assert proj[2][0] == pytest.approx(math.degrees(2 * math.atan(math.tan(math.radians(15)) / 2)))
    assert [a for n, a in frame["requests"] if n == "Format"] == [[400.0, 800.0, 1.0]]
    assert 'Color [1 0 0]' in text


def test_attributes_lights_and_instancing(tmp_path):
    k = charli.loads("pointlight(2) translatey(3); dirlight(0.5); ambient(0.3);\n"
                     "cube(1) opacity(0.5) shininess(20); cube(1) translatex(2); line(<0,0,0>, <1,0,0>);")
    export(k, tmp_path / "a.rib")
    text = (tmp_path / "a.rib").read_text()
    (frame,) = check(text, k, range(0, 1))
    names = [n for n, _ in frame["requests"]]
    assert names.count("ObjectBegin") == 1 and names.count("ObjectInstance") == 2
    lights = [a for n, a in frame["requests"] if n == "LightSource"]
    assert [a[0] for a in lights] == ["pointlight", "distantlight", "ambientlight"]
    assert lights[0][lights[0].index("from") + 1] == [0, 3, 0]
    assert 'Opacity [0.5 0.5 0.5]' in text
    assert 'Surface "plastic" "Ks" [0.5] "roughness" [0.05]' in text
    assert 'Curves "linear" [2] "nonperiodic"' in text


def test_a_scene_without_lights_gets_the_default_rig(tmp_path):
    export(thesis("body_fixed"), tmp_path / "b.rib")
    (frame,) = rib_frames(rib_requests((tmp_path / "b.rib").read_text()))
    lights = [a[0] for n, a in frame["requests"] if n == "LightSource"]
    assert lights == ["distantlight", "distantlight", "distantlight", "ambientlight"]   # key, fill, rim


def test_blobs_are_blended_and_placed_where_the_kernel_puts_them(tmp_path):
    k = charli.loads("blob(<0, 0, 0>, 1, 1) translatex(0.5);\n"
                     "blob(<1, 0, 0>, 1, 1) translatey({0 at 0 sec linear 1 at 1 sec});\n"
                     "cube(1) translatez(3);")
    export(k, tmp_path / "b.rib", frames=range(0, 3))
    text = (tmp_path / "b.rib").read_text()
    check(text, k, range(0, 3))  # every primitive, the blended blob mesh too, where the kernel puts it


def test_colours_are_linear_and_lines_unshaded(tmp_path):
    """RenderMan's colours are linear (the script's sRGB converted, charli.colour); lines and
    polylines are drawn with a constant surface, unshaded as Charli's renderers draw them."""
    from charli.colour import srgb_to_linear

    k = charli.loads("pointlight(1) colour(1, 0.5, 0) translatey(3);\ncube(1) colour(0.5, 0.2, 0.9);\n"
                     "line(<0,0,0>, <1,0,0>);\npolyline(<0,0,0>, <1,1,0>, <2,0,0>) colour(0, 0, 1);")
    export(k, tmp_path / "c.rib")
    requests = rib_requests((tmp_path / "c.rib").read_text())
    colours = [a[0] for n, a in requests if n == "Color"]
    assert colours[0] == pytest.approx(srgb_to_linear([0.8] * 3), abs=1e-8)  # the default grey
    assert any(c == pytest.approx(list(srgb_to_linear([0.5, 0.2, 0.9])), abs=1e-8) for c in colours)
    light = next(a for n, a in requests if n == "LightSource")
    assert light[light.index("lightcolor") + 1] == pytest.approx(list(srgb_to_linear([1, 0.5, 0])), abs=1e-8)
    # every Curves request has a constant surface in force: the nearest Surface before it
    surfaces = []
    for n, a in requests:
        if n == "Surface":
            surfaces.append(a[0])
        elif n == "Curves":
            assert surfaces[-1] == "constant"
    assert sum(n == "Curves" for n, _ in requests) == 2
