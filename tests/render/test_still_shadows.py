"""The shadow map of the casters that keep still, kept between frames (charli.render.still, the gl
renderer's default): the pictures are those of a map drawn whole every frame, byte for byte, and only
the casters that moved are drawn."""

import numpy as np

import charli
from charli.render.loop import hold_camera, pictures
from render_helpers import FIELD

FRAMES = range(0, 11)


def test_the_still_map_is_kept_by_default(gl):
    assert gl(size=(64, 48)).keep_still


def test_a_frame_gives_the_same_bytes_first_in_a_chunk_or_after_others(gl):
    # a frame farm's chunk starts anywhere: its first frame draws the map whole, the same frame
    # after others in one process draws the movers over the kept still map
    kept, drawn, _ = run(gl, True)
    assert min(drawn) < 39                       # (the still map was used)
    for f in (1, 3, 6, 9):
        alone, first, _ = run(gl, True, range(f, f + 2))
        assert first[0] == 39
        assert np.array_equal(alone[0], kept[f]) and np.array_equal(alone[1], kept[f + 1]), f"frame {f}"


def run(gl, keep_still, frames=FRAMES):
    k = charli.loads(FIELD)
    camera = hold_camera(k, FRAMES, (200, 150), ground=True)   # (the whole run's, as a farm holds it)
    r = gl(size=(200, 150), camera=camera, ground=True, keep_still=keep_still)
    out, drawn, redrawn = [], [], []
    # two frames in flight, as `charli render` draws them
    real_submit = r.submit

    def submit(job):
        real_submit(job)
        drawn.append(r.stats["shadow_instances_drawn"])
        redrawn.append(r.stats["still_map_drawn"])

    r.submit = submit
    for _, px in pictures(k, r, frames):
        out.append(px.astype(int))
    return out, drawn, redrawn


def test_kept_still_casters_draw_the_pictures_of_a_map_drawn_whole(gl):
    kept, drawn, redrawn = run(gl, True)
    whole, drawn_whole, _ = run(gl, False)
    assert len(kept) == len(whole) == len(FRAMES)
    for f, (a, b) in enumerate(zip(kept, whole)):
        assert np.array_equal(a, b), f"frame {f}: {int((a != b).any(axis=-1).sum())} pixels differ"
    # the slider's shadow moves: the pictures are not all one
    assert np.abs(kept[0] - kept[-1]).max() > 40
    # the whole map every frame: 39 casters; kept: the first frame draws every caster (nothing is
    # known to move yet), then the still map is drawn once more when the movers are known and again
    # when the third starts, and otherwise only the movers are drawn
    assert drawn_whole == [39] * len(FRAMES)
    assert drawn[0] == 39 and redrawn[0] == 0
    assert redrawn == [0, 1, 0, 0, 0, 1, 0, 0, 0, 0, 0]      # (the third leaves its place after frame 4)
    assert drawn == [39, 39, 2, 2, 2, 39, 3, 3, 3, 3, 3]


def test_a_frame_the_renderer_did_not_see_the_change_to_draws_the_map_whole(gl):
    # the kernel's change report covers one update: after an update that was not drawn, which
    # casters moved since the last picture is not known, so the map is drawn whole and kept again
    k = charli.loads(FIELD)
    r = gl(size=(200, 150), ground=True, camera=hold_camera(k, FRAMES, (200, 150), ground=True), keep_still=True)
    seen = []
    for f in (0, 1, 2, 3):
        r.render(k.goto_frame(f))
        seen.append((r.stats["shadow_instances_drawn"], r.stats["still_map_drawn"]))
    k.goto_frame(7)
    for f in (8, 9, 10):
        r.render(k.goto_frame(f))
        seen.append((r.stats["shadow_instances_drawn"], r.stats["still_map_drawn"]))
    assert seen == [(39, 0), (39, 1), (2, 0), (2, 0), (39, 0), (39, 1), (3, 0)]


def test_a_light_view_that_moves_every_frame_draws_the_map_whole(gl):
    # fitted to each frame, the shadow map's view follows a cube rising above the field: a kept
    # still map would be drawn again every frame, so none is kept
    k = charli.loads(FIELD + "cube(0.3) translate(2, {3 at 0 sec linear 6 at 10/24 sec}, 2);")
    r = gl(size=(200, 150), ground=True)
    seen = []
    for f in range(0, 6):
        r.render(k.goto_frame(f))
        seen.append((r.stats["shadow_instances_drawn"], r.stats["still_map_drawn"]))
    assert seen == [(40, 0)] * 6
