"""The viewport's soft ground shadows drawn frame by frame (issue 16, point 4): the moving layer's ground
is drawn only where what moves can cast a shadow, and the picture is the one the whole ground draws
(Debian's Chromium, headless)."""

import numpy as np
import pytest

from studio_browser import needs_chromium, studio_on

sync_api = needs_chromium()
Image = pytest.importorskip("PIL.Image")

SCRIPT = """cube(1) colour(0.8, 0.8, 0.8) translate(-3, 0.5, 0);
cube(1) colour(0.8, 0.8, 0.8) translate(3, 0.5, -1);
cube(0.6) colour(0.9, 0.2, 0.2) rotatey({0 at 0 sec linear 90 at 1 sec}) translate({-1 at 0 sec linear 1 at 1 sec}, 1.2, 0);
"""


@pytest.fixture(scope="module")
def studio(tmp_path_factory):
    path = tmp_path_factory.mktemp("shadows") / "moving.charli"
    path.write_text(SCRIPT)
    with studio_on(sync_api, path) as s:
        yield s


def goto(s, frame):
    drawn = s.drawn_frames()
    s.page.fill("#frame", str(frame))
    s.page.press("#frame", "Enter")
    s.wait(f"() => window.charliStudio.viewport.stats.frameRenders > {drawn} && window.charliStudio.viewport.frame === {frame}")


def redrawn(s, setup):
    """The picture drawn again after `setup` (JavaScript run on the viewport `v` first)."""
    renders = s.js("() => window.charliStudio.viewport.stats.renders")
    s.js(f"() => {{ const v = window.charliStudio.viewport; {setup}; v.requestRender(); }}")
    s.wait(f"() => window.charliStudio.viewport.stats.renders > {renders}")
    return np.asarray(s.picture()).astype(int)


def test_the_moving_ground_is_confined_and_draws_the_whole_grounds_picture(studio):
    for frame in (6, 12):
        goto(studio, frame)
        confined = redrawn(studio, "v.confined = true")
        area = studio.js("() => { const [still, moving] = window.charliStudio.viewport.rig.grounds;"
                         " return [still.scale.x * still.scale.z, moving.visible ? moving.scale.x * moving.scale.z : 0]; }")
        whole = redrawn(studio, "v.confined = false")
        unshadowed = redrawn(studio, "v.confined = true; v.rig.confine = (k) => { v.rig.grounds[k].visible = false; }")
        studio.js("() => { delete window.charliStudio.viewport.rig.confine; }")
        assert 0 < area[1] < 0.05 * area[0], area                 # a small part of the ground is drawn ...
        # ... and the picture is the same: the moving cube's shadow, soft edge and all, is where the whole
        # ground draws it (a few levels apart on that edge, where the shadow's coordinates are interpolated
        # over other triangles)
        shadow = (unshadowed - whole).min(axis=-1) > 20
        assert shadow.sum() > 50, shadow.sum()                    # (the moving cube does cast one)
        assert np.abs(confined - whole).max() <= 6
        edge = lambda picture: (unshadowed - picture).max(axis=-1) > 2
        assert (edge(confined) != edge(whole)).sum() <= 0.01 * edge(whole).sum()


def test_frames_drawn_by_tiles_are_the_whole_pictures(studio):
    """Playing, a frame copies the still picture and draws what moves only over the tiles of what moves
    (its boxes and its shadows' reach, now and in the frame before); the canvas keeps the rest, and the
    picture is the one drawn whole."""
    copied = []
    for frame in (2, 20, 4, 16, 8, 12):   # (far apart: what moved leaves the tiles it was in)
        goto(studio, frame)
        copied.append(studio.js("() => window.charliStudio.viewport.layers.copied"))
    tiles = studio.js("() => window.charliStudio.viewport.layers.patch.geometry.attributes.position.count / 6")
    assert all(0 < n < 0.25 * tiles for n in copied[1:]), (copied, tiles)
    tiled = np.asarray(studio.picture()).astype(int)
    whole = redrawn(studio, "v.layers.last = null")
    assert studio.js("() => window.charliStudio.viewport.layers.copied") == -1
    assert np.array_equal(tiled, whole)


def test_a_changed_highlight_or_the_gizmo_draws_the_whole_picture(studio):
    goto(studio, 10)
    # each draw: whether the outlines changed before it, whether the gizmo was shown, the tiles copied
    studio.js("""() => { const v = window.charliStudio.viewport, draw = v.draw.bind(v); window.draws = [];
        v.draw = () => { const outlined = v.outline.changed, gizmo = window.charliStudio.posing.controls.object !== undefined;
                         draw(); window.draws.push([outlined, gizmo, v.layers.copied]); }; }""")
    redrawn(studio, "")
    # the cursor on another statement: other instances are outlined, anywhere in the picture
    studio.cursor_at(SCRIPT.index("cube(1) colour(0.8, 0.8, 0.8) translate(3"))
    studio.wait("() => window.draws.some(([outlined]) => outlined)")
    redrawn(studio, "")
    # the gizmo shown: drawn whole while it is
    studio.js("() => window.charliStudio.posing.controls.attach(window.charliStudio.posing.proxy)")
    redrawn(studio, "")
    studio.js("() => window.charliStudio.posing.controls.detach()")
    redrawn(studio, "")
    redrawn(studio, "")
    draws = studio.js("() => window.draws")
    studio.js("() => { delete window.charliStudio.viewport.draw; }")
    assert any(o for o, _, _ in draws) and any(g for _, g, _ in draws)
    assert all(copied == -1 for outlined, gizmo, copied in draws if outlined or gizmo), draws
    assert draws[-1][2] > 0, draws        # (and by tiles again after)
