"""The kept picture (charli.render.glkept, the gl renderer's default): what keeps still drawn once, each
frame drawn again only in the tiles a moving instance or its shadow can reach. The pictures are those
of frames drawn whole, byte for byte, and the counts say that only those tiles' instances were drawn."""

import numpy as np
import pytest

import charli
from charli.render import damage
from charli.render.camera import View, frame
from charli.render.loop import hold_camera, pictures

FRAMES = range(0, 9)
SIZE = (400, 240)

# a wide field of posts; one turns in place, one slides along the field's edge, one rises later
FIELD = """
def field
    for i = 0 to 255
        cube(0.5) scale(1, 2, 1) translate(i % 16 - 7.5, 0.5, floor(i / 16) - 7.5);
    end;
end;
field;
cube(0.5) rotatey({0 at 0 sec linear 90 at 8/24 sec}) translate(-7.5, 1.6, -7.5);
cube(0.4) translate({-7 at 0 sec linear -5 at 8/24 sec}, 0.2, 8.3);
cube(0.3) translate(7.5, {1.5 at 4/24 sec linear 1.8 at 8/24 sec}, 7.5);
"""

# lines, wireframes and transparent surfaces among them, moving and still
MIXED = FIELD + """
polyline(<-8, 0, -8>, <-8, 2, -8>, <-6, 2, -8>) translatex({0 at 0 sec linear 1 at 8/24 sec}) colour(0.8, 0.1, 0.1);
line(<4, 0, 8>, <6, 0, 8>) linewidth(4);
cube(0.6) opacity(0.5) colour(0.2, 0.4, 1) rotatey({0 at 0 sec linear 60 at 8/24 sec}) translate(3, 1.5, -7);
cube(0.6) opacity(0.5) translate(0, 1.5, 3);
cube(0.7) wireframe translate({6 at 0 sec linear 6.5 at 8/24 sec}, 1.2, 0);
"""


def run(gl, text=FIELD, frames=FRAMES, keep=True, **options):
    """The pictures of `frames` drawn two in flight, as `charli render` draws them, and each
    frame's stats."""
    k = charli.loads(text)
    options.setdefault("ground", True)
    r = gl(size=SIZE, camera=hold_camera(k, FRAMES, SIZE, ground=options["ground"]), keep_picture=keep, **options)
    stats = []
    real = r.submit

    def submit(job):
        real(job)
        stats.append(dict(r.stats))

    r.submit = submit
    return [px.copy() for _, px in pictures(k, r, frames)], stats


@pytest.mark.parametrize("options", [{}, {"shadows": False, "ground": False}, {"fxaa": False}],
                         ids=["shadows", "no-shadows", "no-fxaa"])
def test_frames_over_the_kept_picture_are_the_frames_drawn_whole(gl, options):
    kept, stats = run(gl, **options)
    whole, whole_stats = run(gl, keep=False, **options)
    for f, (a, b) in enumerate(zip(kept, whole)):
        assert np.array_equal(a, b), f"frame {f}: {int((a != b).any(axis=-1).sum())} pixels differ"
    assert np.abs(kept[0].astype(int) - kept[-1]).max() > 40     # (things moved)
    total = stats[0]["instances"]
    assert [s["picture_instances_drawn"] for s in whole_stats] == [total] * len(FRAMES)
    # the first frame knows nothing of what moves, the second learns it (and is the first of its
    # key), the third draws the kept picture and the damaged tiles over it; the rising cube starts
    # moving at frame 5, which is drawn whole, and the kept picture is drawn again at frame 6
    assert [s["kept_picture_drawn"] for s in stats] == [0, 0, 1, 0, 0, 0, 1, 0, 0]
    over = [f for f, s in enumerate(stats) if s["damaged_tiles"] >= 0]
    assert over == [2, 3, 4, 6, 7, 8]
    assert all(0 < stats[f]["picture_instances_drawn"] < 0.7 * total for f in (2, 3, 4))
    assert all(0 < stats[f]["picture_instances_drawn"] < total for f in over)
    over = [stats[f] for f in over]
    # what is uploaded: every instance of the frame (its shadow pass reads them) and those drawn
    # again; when the kept picture is drawn, its instances once more
    for s in over:
        drawn_again = total + s["picture_instances_drawn"]
        assert s["instances_uploaded"] == drawn_again if not s["kept_picture_drawn"] else \
            s["instances_uploaded"] > drawn_again + total / 2


def test_a_frame_after_one_with_the_same_view_places_only_the_moving_instances(gl):
    # the instance data of what keeps still is written once a view and a set of still instances
    _, stats = run(gl)
    placed = [s["instances_placed"] for s in stats]
    total = stats[0]["instances"]
    assert placed[:2] == [total, total]         # (nothing known to keep still, then the first of a view)
    assert placed[2:5] == [2, 2, 2]             # the turning and the sliding cube
    assert placed[5] == total and placed[6:] == [3, 3, 3]   # (the rising cube joins them)
    _, whole = run(gl, keep=False)              # (the same without the kept picture)
    assert [s["instances_placed"] for s in whole] == placed


def test_lines_wireframes_and_transparent_surfaces_over_the_kept_picture(gl):
    kept, stats = run(gl, MIXED)
    whole, _ = run(gl, MIXED, keep=False)
    for f, (a, b) in enumerate(zip(kept, whole)):
        assert np.array_equal(a, b), f"frame {f}: {int((a != b).any(axis=-1).sum())} pixels differ"
    assert sum(s["damaged_tiles"] >= 0 for s in stats) >= 5


def test_a_frame_gives_the_same_bytes_first_in_a_chunk_or_after_others(gl):
    # a farm's chunk starts anywhere: its first frames are drawn whole
    kept, _ = run(gl)
    for f in (1, 5):
        alone, stats = run(gl, frames=range(f, f + 4))
        assert stats[0]["damaged_tiles"] == -1 and stats[-1]["damaged_tiles"] >= 0
        for i, px in enumerate(alone):
            assert np.array_equal(px, kept[f + i]), f"frame {f + i}"


def test_a_camera_that_moves_every_frame_keeps_no_picture(gl):
    # framed each frame alone, the view follows the rising cube: nothing is kept
    k = charli.loads(FIELD)
    r = gl(size=SIZE, ground=True)
    seen = []
    for f in FRAMES:
        r.render(k.goto_frame(f))
        seen.append((r.stats["kept_picture_drawn"], r.stats["picture_instances_drawn"]))
    assert seen[:5] == [(0, 259)] * 5 and all(s[0] == 0 for s in seen)


def test_switched_off_or_under_multisampling_or_occlusion_nothing_is_kept(gl):
    assert gl(size=(64, 48)).keep_picture
    assert not gl(size=(64, 48), keep_picture=False).keep_picture
    assert not gl(size=(64, 48), keep_still=False).keep_picture
    assert not gl(size=(64, 48), ssao=True).keep_picture
    r = gl(size=(64, 48), samples=4)
    assert not r.keep_picture or not r.samples


# ------------------------------------------------------------------ the damage worked out
def view():
    cam = frame(np.array([[-1.0, -1.0, -1.0], [1.0, 1.0, 1.0]]), 1.6)
    return View(cam, (160, 100), 0.1, 100.0)


def test_a_box_is_the_tiles_its_picture_covers():
    v, grid = view(), damage.Grid((160, 100))
    assert grid.shape == (13, 20)
    centre = np.zeros((1, 3))
    small = grid.tile_boxes(v, centre - 0.05, centre + 0.05, np.zeros(1))
    x0, y0, x1, y1 = small[0]
    assert 0 < x0 <= x1 < 19 and 0 < y0 <= y1 < 12 and (x1 - x0) <= 2
    # behind the camera: every tile; off to the side: none
    eye = v.eye[None, :]
    assert (grid.tile_boxes(v, eye - 0.5, eye + 0.5, np.zeros(1))[0] == (0, 0, 19, 12)).all()
    aside = centre + 50 * v.right
    assert not grid.mask(grid.tile_boxes(v, aside - 0.1, aside + 0.1, np.zeros(1))).any()


def test_marked_tiles_as_runs_and_quads():
    grid = damage.Grid((20, 12))         # 3 x 2 tiles, the last ones cut
    tiles = np.array([[True, False, True], [True, True, True]])
    rects = damage.runs(grid, tiles)
    assert rects.tolist() == [[0, 0, 8, 8], [16, 0, 20, 8], [0, 8, 20, 12]]
    q = damage.quads(rects, grid.size)
    assert q.shape == (18, 2) and q.min() == -1.0 and q.max() == 1.0
    assert len(damage.runs(grid, np.zeros((2, 3), bool))) == 0
    grown = damage.widened(np.pad([[True]], 2), 1)
    assert grown.sum() == 9 and grown[1:4, 1:4].all()
    assert damage.touching(tiles, np.array([[1, 0, 1, 0], [2, 0, 2, 0], [0, 0, -1, -1]])).tolist() == \
        [False, True, False]


def test_a_shadow_reaches_from_the_caster_to_the_ground_along_the_light():
    half = np.full(3, 0.5 / np.sqrt(3))               # a box whose bounding sphere's radius is 0.5
    towards = np.array([1.0, 1.0, 0.0]) / np.sqrt(2)      # rays travel down and to -x
    centre = np.array([[0.0, 2.0, 0.0]])
    lo, hi = damage.shadow_boxes(centre - half, centre + half, towards, 0.25, np.array([-10.0, 0.0, -10.0]),
                                 np.array([10.0, 3.0, 10.0]))
    assert lo.shape == (damage.PIECES, 3)
    # together the boxes hold the caster and its shadow on the ground at (-2, 0, 0), the cylinder
    # widened by the sphere's radius and 0.25, from the caster on away from the light, and cut to the
    # box where receivers are (also widened)
    assert lo.min(axis=0) == pytest.approx([-3.5, -1.5, -0.75])
    assert hi.max(axis=0) == pytest.approx([0.75, 2.75, 0.75])
    # a sphere's radius given smaller than the box's half-diagonal narrows the cylinder
    lo2, hi2 = damage.shadow_boxes(centre - half, centre + half, towards, 0.25, np.array([-10.0, 0.0, -10.0]),
                                   np.array([10.0, 3.0, 10.0]), radii=np.array([0.25]))
    assert hi2.max(axis=0) == pytest.approx([0.5, 2.5, 0.5])


def test_a_turned_box_is_held_by_a_sphere_tighter_than_its_world_box():
    corners = np.array([[x, y, z, 1.0] for z in (-0.5, 0.5) for y in (-0.5, 0.5) for x in (-0.5, 0.5)])
    c = s = np.sqrt(0.5)
    m = np.array([[[2 * c, 0, 2 * s, 0], [0, 2, 0, 0], [-2 * s, 0, 2 * c, 0], [0, 0, 0, 1.0]]])   # turned, twice the size
    lo, hi = damage.boxes(m, corners)
    assert np.linalg.norm(hi - lo) / 2 > damage.radii(m, corners)[0] == pytest.approx(np.sqrt(3.0))
