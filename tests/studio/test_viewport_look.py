"""The studio's viewport in the gl renderer's look (issue 19): the default rig in linear light with
sRGB output, the key's shadow on the shadow-catching ground (Debian's Chromium, headless)."""

import numpy as np
import pytest

from charli.colour import linear_to_srgb, srgb_to_linear
from charli.render.look import GROUND, SKY, rig_directions
from studio_browser import needs_chromium, studio_on

sync_api = needs_chromium()
Image = pytest.importorskip("PIL.Image")

GREY = 0.8
SCRIPT = f"cube(1) translatey(0.5) colour({GREY}, {GREY}, {GREY});\n"


@pytest.fixture(scope="module")
def studio(tmp_path_factory):
    path = tmp_path_factory.mktemp("look") / "cube.charli"
    path.write_text(SCRIPT)
    with studio_on(sync_api, path) as s:
        yield s


def cube_outline(studio):
    """The pixels inside the cube's silhouette: the hull of its eight corners, as the page projects them."""
    from PIL import ImageDraw
    from scipy.spatial import ConvexHull

    corners = [studio.pixel_of((x, y, z)) for x in (-0.5, 0.5) for y in (0, 1) for z in (-0.5, 0.5)]
    hull = ConvexHull(np.array(corners))
    picture = studio.picture()
    mask = Image.new("L", picture.size, 0)
    ImageDraw.Draw(mask).polygon([tuple(corners[i]) for i in hull.vertices], fill=255)
    return np.asarray(picture).astype(int), np.asarray(mask) > 0


def test_the_key_casts_a_shadow_on_the_ground(studio):
    pixels, cube = cube_outline(studio)
    background = np.median(pixels[:10, :, :].reshape(-1, 3), axis=0)           # the top rows: nothing drawn
    darker = (background - pixels).min(axis=-1) > 25                            # darker in every channel
    grown = np.zeros_like(cube)                                                 # the cube's edge, a few pixels out
    for dy in range(-3, 4):
        for dx in range(-3, 4):
            grown |= np.roll(np.roll(cube, dy, 0), dx, 1)
    shadow = darker & ~grown
    assert shadow.sum() > 0.05 * cube.sum(), (shadow.sum(), cube.sum())   # (framed to the cube: part of it)
    # the key comes from the camera's left and above: the shadow lies right of the cube's middle
    xs = np.nonzero(shadow)[1]
    assert np.median(xs) > np.nonzero(cube)[1].mean()


def test_the_top_face_is_shaded_as_the_gl_renderer_shades_it(studio):
    # the rig in the camera's frame (look.py), Lambert in linear light, written as sRGB: the same
    # arithmetic as the gl renderer's surface shader for a face turned up
    m = np.array(studio.js("() => window.charliStudio.viewport.camera.matrixWorld.elements")).reshape(4, 4)
    right, up, back = m[0, :3], m[1, :3], m[2, :3]
    base = srgb_to_linear(np.full(3, GREY))
    n = np.array([0.0, 1.0, 0.0])
    light = np.array(SKY, dtype=float)                         # the hemisphere, straight up: its sky
    for rig, rays in rig_directions(right, up, back):
        light += np.array(rig.colour) * max(float(np.dot(n, -rays)), 0.0)
    expected = np.round(np.asarray(linear_to_srgb(np.clip(base * light, 0, 1))) * 255)
    x, y = studio.pixel_of((0.0, 1.0, 0.0))
    got = np.asarray(studio.picture())[int(round(y)), int(round(x))].astype(int)
    assert np.abs(got - expected).max() <= 8, (got, expected)
    assert GROUND  # (the hemisphere's ground colour lights faces turned down, none here)
