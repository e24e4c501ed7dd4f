"""Framing over the whole animation: moving things stay in the picture, still scenes framed as before."""

import os

import numpy as np
import pytest

import charli
from charli.render import look
from charli.render import scene as scene_module
from charli.render.camera import frame, hull_points
from charli.render.loop import animation_frames, hold_camera, pictures
from charli.render.scene import GeometryCache, layout, world_points
from render_helpers import ink

MOTION = os.path.join(os.path.dirname(__file__), "..", "..", "examples", "motion")
MARGIN = 3      # pixels at each border of the picture that nothing drawn may reach


def _border_ink(px, margin=MARGIN):
    drawn = ink(px)
    return int(drawn[:margin].sum() + drawn[-margin:].sum() + drawn[:, :margin].sum() + drawn[:, -margin:].sum())


@pytest.mark.parametrize("name", ["flock", "sparks"])
def test_every_frame_of_a_moving_example_keeps_its_pixels_inside_the_picture(gl, name):
    k = charli.load(os.path.join(MOTION, f"{name}.charli"))
    frames = animation_frames(k)
    size = (160, 90)
    r = gl(size=size, samples=0, camera=hold_camera(k, frames, size))
    touching, drawn = [], 0
    for f, px in pictures(k, r, frames):
        drawn += int(ink(px).sum())
        if _border_ink(px):
            touching.append(f)
    assert len(frames) > 48 and drawn > 0
    assert touching == []


def test_the_animation_fit_frames_what_the_first_frame_fit_leaves_out(gl):
    # the flock flies off the picture of a camera fitted to frame 0 alone
    k = charli.load(os.path.join(MOTION, "flock.charli"))
    frames = animation_frames(k)
    size = (160, 90)
    first = hold_camera(k, range(0, 1), size)
    r = gl(size=size, samples=0, camera=first)
    assert any(_border_ink(px) for _, px in pictures(k, r, frames))


def test_a_still_scene_is_framed_by_its_one_frame_and_read_once(monkeypatch):
    text = "def f\n" + "\n".join(f"    cube(1) translate({i}, 0, {i % 7});" for i in range(40)) + "\nend;\nf;\n"
    r = charli.loads(text).goto_frame(0)
    boxes = world_points(layout(r.prims, r.attributes(), GeometryCache()).batches, r.world)
    calls = []
    original = scene_module.world_points
    monkeypatch.setattr(scene_module, "world_points", lambda *a: calls.append(1) or original(*a))
    held = hold_camera(charli.loads(text), range(0, 49), (320, 240))
    assert len(calls) == 1
    assert np.array_equal(held.matrix, frame(boxes, 320 / 240).matrix)


def test_a_patched_frame_adds_only_the_instances_it_moved(monkeypatch):
    text = "def f\n" + "\n".join(f"    cube(1) translate({i}, 0, {i % 7});" for i in range(40)) + "\nend;\nf;\n"
    moving = text.replace("translate(0, 0, 0)", "translate(0, {0 at 0 sec linear 9 at 2 sec}, 0)")
    calls, read = [], []
    original, original_instances = scene_module.world_points, look._instance_points
    monkeypatch.setattr(scene_module, "world_points", lambda *a: calls.append(1) or original(*a))
    monkeypatch.setattr(look, "_instance_points", lambda r, idx, c: read.append(len(idx)) or original_instances(r, idx, c))
    k = charli.loads(moving)
    pts = look.animation_points(k, range(0, 49))
    assert len(calls) == 1 and len(read) == 48 and set(read) == {1}    # one cube a frame
    # the union over the frames: the moving cube's highest corner is the last frame's
    assert pts[:, 1].max() == pytest.approx(9.5)
    # and the same camera as framing every frame's boxes together
    every = []
    for f in range(49):
        r = k.goto_frame(f)
        every.append(original(layout(r.prims, r.attributes(), GeometryCache()).batches, r.world))
    every = np.concatenate(every)
    assert np.allclose(frame(pts, 16 / 9).matrix, frame(every[hull_points(every)], 16 / 9).matrix)


def test_camera_fit_frame_fits_each_frame_alone_and_a_scene_camera_wins():
    k = charli.load(os.path.join(MOTION, "sparks.charli"))
    assert hold_camera(k, range(0, 10), (160, 90), "frame") is None
    assert hold_camera(charli.loads("camera(40) translatez(5); cube(1);"), range(0, 3), (160, 90)) is None
    with pytest.raises(charli.CharliError, match="camera fit"):
        charli.render.render(k, "/tmp/never.png", camera_fit="sideways")


def test_with_a_ground_the_default_camera_fits_the_key_shadow_in(gl):
    # a tall post: its shadow on the ground reaches beyond its box, and the camera that fits the
    # shadow in shows all of the shadow's dark pixels inside the picture
    text = "cylinder(0.3, 6) translatey(3);\n"
    k = charli.loads(text)
    size = (160, 90)
    plain, grounded = hold_camera(k, range(0, 1), size), hold_camera(k, range(0, 1), size, ground=True)
    assert np.linalg.norm(grounded.eye - plain.eye) > 0.1
    px = gl(size=size, camera=grounded, ground=True).render(k.goto_frame(0))
    assert ink(px).sum() > 200 and _border_ink(px, 2) == 0
