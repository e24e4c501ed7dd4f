"""The pov renderer: through POV-Ray when it is installed, a clear error when it is not."""

import numpy as np
import pytest

import charli
from charli.errors import CharliError
from charli.render import renderer_for
from charli.render.pov import povray_path
from render_helpers import box, centroid, ink

FRONT = "camera(45) lookat(<0, 0, 5>, <0, 0, 0>);\n"
needs_povray = pytest.mark.skipif(povray_path() is None, reason="povray is not installed")


def test_without_povray_the_error_names_the_package(monkeypatch):
    monkeypatch.setattr("charli.render.pov.povray_path", lambda: None)
    with pytest.raises(CharliError, match="povray") as info:
        renderer_for("pov")
    assert "apt-get install povray" in str(info.value)


@needs_povray
def test_povray_draws_what_gl_draws():
    k = charli.loads(FRONT + "cube(1) colour(1, 0, 0);")
    with renderer_for("pov", size=(80, 60)) as pov:
        px = pov.render(k.goto_frame(0))
        assert "mesh2" in pov.last_scene and "camera" in pov.last_scene
    assert px.shape == (60, 80, 3) and px.dtype == np.uint8
    drawn = ink(px)
    x, y = centroid(drawn)
    assert abs(x - 40) < 3 and abs(y - 30) < 3
    r, g, b = px[30, 40].astype(int)
    assert r > 100 and g < 40 and b < 40
    x0, y0, x1, y1 = box(drawn)
    assert 10 < x1 - x0 < 30          # the gl renderer's camera: the cube spans about a quarter


@needs_povray
def test_povray_lines_and_a_moved_camera():
    k = charli.loads("camera(45) lookat(<1, 0, 5>, <1, 0, 0>); line(<-1, 0, 0>, <1, 0, 0>);")
    with renderer_for("pov", size=(80, 60)) as pov:
        drawn = ink(pov.render(k.goto_frame(0)))
    assert drawn.any() and centroid(drawn)[0] < 35
