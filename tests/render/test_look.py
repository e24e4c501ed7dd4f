"""The default look of the gl renderer: linear light, the rig, shadows, the ground, occlusion, line widths."""

import numpy as np
import pytest

import charli
from charli.colour import linear_to_srgb
from charli.render import look
from charli.render.lights import scene_lights
from render_helpers import ink

FRONT = "camera(45) lookat(<0, 0, 5>, <0, 0, 0>);\n"
ABOVE = "camera(40) lookat(<0, 6, 6>, <0, 0, 0>);\n"
# a lit cube standing over a floor of the scene's own
TABLE = ABOVE + "dirlight(1) lookat(<-3, 5, 0>, <0, 0, 0>);\nambient(0.3);\n" \
    "cube(1) translate(0, 1, 0);\ncube(1) scale(6, 0.1, 6) translate(0, -0.05, 0) colour(0.7, 0.7, 0.7);\n"


def picture(gl, text, frame=0, **options):
    return gl(**options).render(charli.loads(text).goto_frame(frame)).astype(int)


@pytest.mark.parametrize("a", [0.05, 0.2, 0.5, 0.9])
def test_shading_is_in_linear_light_written_as_srgb(gl, a):
    px = picture(gl, FRONT + f"ambient({a}); cube(1) colour(1, 1, 1);", shadows=False)
    assert abs(px[60, 80].mean() - 255 * linear_to_srgb(a)) <= 1.0


def test_a_colour_as_written_is_srgb(gl):
    # a white light straight on: the surface shows the colour written, whatever the curve
    px = picture(gl, FRONT + "dirlight(1) lookat(<0, 0, 1>, <0, 0, 0>); cube(1) colour(0.2, 0.5, 0.8);")
    assert np.allclose(px[60, 80], [51, 128, 204], atol=1)


def test_a_lit_cube_casts_a_shadow_on_the_floor_under_it(gl):
    lit = picture(gl, TABLE, size=(160, 120), fxaa=False)
    flat = picture(gl, TABLE, size=(160, 120), shadows=False, fxaa=False)
    # lit from the left: the shadow is on the floor to the cube's right, darker than the floor
    # without shadows by the light the cube takes away
    darker = lit.sum(-1) < flat.sum(-1) - 3 * 40
    ys, xs = np.nonzero(darker)
    assert darker.sum() > 150 and xs.mean() > 80
    assert (lit.sum(-1) <= flat.sum(-1) + 3).all()
    assert gl(shadows=False).look.shadows is None


def test_the_ground_catches_the_shadow_of_a_scene_without_a_floor(gl):
    text = ABOVE + "cube(1) translate(0, 0.5, 0);\n"
    on = picture(gl, text, size=(160, 120), ground=True)
    off = picture(gl, text, size=(160, 120), ground=False)
    bg = ink(off)
    assert (ink(on) & ~bg).sum() > 100                  # darker pixels beside the cube: its shadow
    assert not (ink(off) & ~bg).any()
    assert (on[~bg] <= 255).all() and on[~ink(on)].min() >= 243   # elsewhere the ground is the background


def test_the_rig_is_key_fill_and_rim_with_a_hemisphere_and_the_key_casts_shadows(gl):
    r = charli.loads("cube(1);").goto_frame(0)
    renderer = gl()
    job = renderer.prepare(r)
    names = [light.name for light in job.lights]
    assert names == ["key", "fill", "rim", "hemisphere"]
    assert [light.shadows for light in job.lights] == [True, False, False, False]
    # the key shines from the camera's left, above and in front; the rim from behind
    view = job.view
    key, _, rim, _ = job.lights
    assert np.dot(key.direction, view.right) > 0 and np.dot(key.direction, view.up) < 0
    assert np.dot(rim.direction, view.forward) < 0
    # a scene light replaces the rig; the brightest of the scene's lights casts the shadows
    own = scene_lights(charli.loads("pointlight(0.3) translatey(4); dirlight(0.9); cube(1);").goto_frame(0), view)
    assert [(light.kind, light.shadows) for light in own] == [("point", False), ("dir", True)]


def test_three_faces_of_a_cube_read_apart_under_the_rig(gl):
    px = picture(gl, "cube(1);", size=(200, 150))
    shades = sorted({tuple(p) for p in px.reshape(-1, 3).tolist() if p != [255, 255, 255]},
                    key=lambda p: -sum(p))
    counts = {}
    for p in px.reshape(-1, 3).tolist():
        counts[tuple(p)] = counts.get(tuple(p), 0) + 1
    faces = sorted((c, s) for s, c in counts.items() if s != (255, 255, 255))[-3:]   # the three faces seen
    lum = sorted(sum(s) / 3 for _, s in faces)
    assert lum[1] - lum[0] > 15 and lum[2] - lum[1] > 15 and shades


def test_linewidth_sets_the_width_of_lines_in_pixels_at_720_lines(gl):
    def width(text, size):
        px = picture(gl, FRONT + text, size=size, shadows=False, fxaa=False)
        column = ink(px)[:, size[0] // 2]
        return column.sum()

    assert width("line(<-1, 0, 0>, <1, 0, 0>);", (640, 360)) == pytest.approx(1.0, abs=1)       # 2 px at 720
    assert width("line(<-1, 0, 0>, <1, 0, 0>) linewidth(8);", (640, 360)) == pytest.approx(4, abs=1)
    assert width("line(<-1, 0, 0>, <1, 0, 0>) linewidth(8);", (1280, 720)) == pytest.approx(8, abs=1)
    # an anti-aliased edge: partial pixels beside the line's body
    px = picture(gl, FRONT + "line(<-1, 0, 0>, <1, 0.3, 0>) linewidth(12);", size=(640, 360), shadows=False, fxaa=False)
    grey = (px.min(axis=-1) > 30) & (px.max(axis=-1) < 225)
    assert grey.sum() > 50


def test_occlusion_darkens_the_inner_corner_of_two_walls(gl):
    text = "camera(40) lookat(<3, 3, 5>, <0, 0.5, 0>);\ncube(1) scale(3, 0.1, 3);\n" \
           "cube(1) scale(3, 2, 0.1) translate(0, 1, -1.5);\n"
    plain = picture(gl, text, size=(160, 120), ssao=False, shadows=False, fxaa=False)
    occluded = picture(gl, text, size=(160, 120), ssao=True, shadows=False, fxaa=False)
    darker = (occluded.sum(-1) < plain.sum(-1) - 12)
    assert darker.sum() > 30
    assert (occluded.sum(-1) <= plain.sum(-1) + 3).all()           # occlusion only takes light away


def test_fxaa_softens_edges_and_keeps_flat_areas(gl):
    text = FRONT + "ambient(1); cube(1) rotatez(20) colour(0, 0, 0);"
    hard = picture(gl, text, fxaa=False, shadows=False)
    soft = picture(gl, text, fxaa=True, shadows=False)
    mid = lambda px: ((px.mean(-1) > 20) & (px.mean(-1) < 235)).sum()   # noqa: E731
    assert mid(soft) > mid(hard) + 10
    assert (soft[60, 80] == hard[60, 80]).all() and (soft[5, 5] == hard[5, 5]).all()


def test_look_options_switch_features():
    lk = look.Look().with_options(shadows=False, ssao=True, ground=False)
    assert lk.shadows is None and lk.occlusion is not None and lk.ground is None
    assert look.line_pixels(2.0, (1920, 1080)) == 3.0 and look.line_pixels(2.0, (1280, 720)) == 2.0

