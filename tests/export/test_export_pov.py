"""POV-Ray export: well-formed scenes, one per frame, with the mirrored coordinates; rendered by POV-Ray
when it is installed (Debian package `povray`)."""

from __future__ import annotations

import os
import re
import shutil
import subprocess
from pathlib import Path

import numpy as np
import pytest

import charli
from charli.export import export
from charli.export.pov import pov_matrix
from charli.export.sampling import walk

from export_helpers import pov_balanced

THESIS = Path(__file__).resolve().parents[2] / "examples" / "thesis"
POVRAY = shutil.which("povray")
needs_povray = pytest.mark.skipif(POVRAY is None, reason="POV-Ray is not installed (apt-get install povray)")


def thesis(name: str):
    return charli.load(THESIS / f"{name}.charli")


def _vec(text: str) -> np.ndarray:
    return np.array([float(x) for x in text.strip("<> ").split(",")])


@pytest.mark.parametrize("name", ["body_fixed", "tree", "h", "two_lines", "colours", "h_animated"])
def test_conformance_examples_are_well_formed(tmp_path, name):
    k = thesis(name)
    files = export(k, tmp_path / f"{name}.pov", frames=range(0, 2))
    assert files == [str(tmp_path / f"{name}_0000.pov"), str(tmp_path / f"{name}_0001.pov")]
    for f, path in enumerate(files):
        text = Path(path).read_text()
        assert text.splitlines()[2] == "#version 3.7;"
        assert pov_balanced(text)
        assert text.count("camera {") == 1 and "light_source" in text
        r = k.goto_frame(f)
        drawn = [e for e in walk(r) if e.kind in ("surface", "line") and e.record.geometry is not None]
        placed = re.findall(r"^// (.*)\n(?:object|union) \{", text, re.M)
        assert placed == [e.path for e in drawn]  # one object per primitive, named by its path


def test_objects_are_placed_by_the_mirrored_world_matrix(tmp_path):
    k = charli.loads("cube(1) scale(1, 2, 3) rotatey(30) translate(1, 2, 3) colour(1, 0, 0) opacity(0.75);")
    export(k, tmp_path / "m.pov")
    text = (tmp_path / "m.pov").read_text()
    r = k.goto_frame(0)
    m = re.search(r"matrix <([^>]*)>", text).group(1)
    values = np.array([float(x) for x in m.split(",")])
    world = r.world[0]
    # POV-Ray's matrix applied to a local point (row vector) gives the mirrored world point
    p = np.array([0.5, -0.5, 0.5])
    pov = p @ values[:9].reshape(3, 3) + values[9:]
    charli_world = world[:3, :3] @ p + world[:3, 3]
    np.testing.assert_allclose(pov, charli_world * [1, 1, -1], atol=1e-7)
    assert pov_matrix(np.eye(4)) == "matrix <1, 0, 0, 0, 1, 0, 0, 0, -1, 0, 0, 0>"
    assert "color rgbt <1, 0, 0, 0.25>" in text
    assert "mesh2 {" in text and "face_indices { 12," in text  # a cube: 12 triangles


def test_the_camera_is_mirrored_too(tmp_path):
    k = charli.loads("camera(40) lookat(<3, 4, 5>, <0, 0, 0>); cube(1);")
    export(k, tmp_path / "c.pov", size=(200, 100))
    text = (tmp_path / "c.pov").read_text()
    cam = re.search(r"camera \{(.*?)\}", text, re.S).group(1)
    fields = dict(re.findall(r"(location|direction|up|right) (<[^>]*>)", cam))
    loc, direction, up, right = (_vec(fields[k]) for k in ("location", "direction", "up", "right"))
    np.testing.assert_allclose(loc, [3, 4, -5], atol=1e-7)
    # it looks at the (mirrored) target, with the length that gives the vertical fov
    np.testing.assert_allclose(direction / np.linalg.norm(direction), -loc / np.linalg.norm(loc), atol=1e-7)
    assert np.linalg.norm(direction) == pytest.approx(0.5 / np.tan(np.radians(20)))
    assert np.linalg.norm(up) == pytest.approx(1) and np.linalg.norm(right) == pytest.approx(2)
    assert abs(np.dot(up, direction)) < 1e-6 and up[1] > 0


@needs_povray
@pytest.mark.parametrize("name", ["body_fixed", "h"])
def test_povray_renders_the_export(tmp_path, name):
    pytest.importorskip("PIL")
    from PIL import Image

    export(thesis(name), tmp_path / "s.pov", size=(160, 90))
    done = subprocess.run([POVRAY, "+Is.pov", "+Os.png", "+W160", "+H90", "-D", "-V", "+FN", "File_Gamma=1.0"],
                          cwd=tmp_path, capture_output=True, text=True, timeout=120)
    assert done.returncode == 0, done.stderr[-2000:]
    pixels = np.asarray(Image.open(tmp_path / "s.png").convert("RGB"), dtype=np.float64) / 255
    assert pixels.shape == (90, 160, 3)
    ink = (pixels < 0.9).any(axis=2)
    assert ink[:3].sum() + ink[-3:].sum() + ink[:, :3].sum() < ink.sum() / 4  # mostly framed inside
    assert ink[30:60, 60:100].sum() > 0  # something in the middle
    assert ink.mean() > 0.005


@needs_povray
def test_povray_shows_the_colour_where_the_camera_sees_it(tmp_path):
    from PIL import Image

    k = charli.loads("camera(40) translatez(4); cube(1) colour(1, 0, 0) translatex(-1);"
                     "cube(1) colour(0, 0, 1) translatex(1);")
    export(k, tmp_path / "c.pov", size=(160, 90))
    done = subprocess.run([POVRAY, "+Ic.pov", "+Oc.png", "+W160", "+H90", "-D", "-V", "File_Gamma=1.0"],
                          cwd=tmp_path, capture_output=True, text=True, timeout=120)
    assert done.returncode == 0, done.stderr[-2000:]
    pixels = np.asarray(Image.open(tmp_path / "c.png").convert("RGB"), dtype=np.float64)
    left, right = pixels[35:55, 35:55].mean(axis=(0, 1)), pixels[35:55, 105:125].mean(axis=(0, 1))
    assert left[0] > 100 and left[0] > 3 * left[2]  # red on the left, as Charli's camera sees it
    assert right[2] > 100 and right[2] > 3 * right[0]
    assert pixels[2, 2].min() > 250  # white background
    assert os.path.exists(tmp_path / "c.png")


def test_camera_vectors_are_orthonormal_to_the_last_digit_and_colours_linear(tmp_path):
    """POV-Ray warns "Camera vectors are not perpendicular" when they are not to about 1e-9: they
    are made orthonormal and written with every digit. Colours are linear (assumed_gamma 1.0)."""
    from charli.colour import srgb_to_linear

    k = charli.loads("camera(37) lookat(<3.3, 4.7, 5.1>, <0.2, 0.1, -0.3>); cube(1) colour(0.5, 0.2, 0.9);")
    export(k, tmp_path / "c.pov", size=(160, 90))
    text = (tmp_path / "c.pov").read_text()
    cam = re.search(r"camera \{(.*?)\}", text, re.S).group(1)
    fields = dict(re.findall(r"(location|direction|up|right) (<[^>]*>)", cam))
    direction, up, right = (_vec(fields[k]) for k in ("direction", "up", "right"))
    unit = [v / np.linalg.norm(v) for v in (direction, up, right)]
    for a in range(3):
        for b in range(a + 1, 3):
            assert abs(np.dot(unit[a], unit[b])) < 1e-15
    assert "assumed_gamma 1.0" in text
    r, g, b = srgb_to_linear([0.5, 0.2, 0.9])
    assert re.search(rf"rgbt <{r:.9g}, {g:.9g}, {b:.9g}, 0>", text)


def test_a_lights_colour_is_converted_to_linear_light_once(tmp_path):
    """A light's sRGB colour reaches POV-Ray in linear light, converted once (not twice, as a
    light already linear from `charli.render.lights` was before)."""
    from charli.colour import srgb_to_linear

    k = charli.loads("pointlight(1) colour(1, 0.5, 0) translatey(3);\ncube(1);")
    export(k, tmp_path / "l.pov")
    text = (tmp_path / "l.pov").read_text()
    m = re.search(r"light_source \{[^}]*?color rgb <([^>]*)>", text)
    assert m, text
    got = [float(x) for x in m.group(1).split(",")]
    assert got == pytest.approx(list(srgb_to_linear([1.0, 0.5, 0.0])), abs=1e-6)
