"""The animation's length is the kernel's: frames 0 to the last constant cue, controllers' scripts
a fixed time, a static scene frame 0 alone; the render loop and the exporters use this one."""

import pytest

import charli
from charli.errors import CharliError
from charli.export import sampling
from charli.kernel.animation import CONTROLLED_SECONDS, animation_frames, last_cue_time, parse_frames
from charli.render import loop


def test_frames_run_to_the_last_constant_cue():
    assert animation_frames(charli.loads("cube;")) == range(0, 1)
    assert animation_frames(charli.loads("cube rotatey({0 at 0 sec linear 360 at 4 sec});")) == range(0, 97)
    assert animation_frames(charli.loads("cube rotatey({0 at 0 sec linear 360 at 100/24 sec});")) == range(0, 101)
    assert animation_frames(charli.loads("cube({1 at frame 0 linear 2 at frame 30});")) == range(0, 31)
    assert animation_frames(charli.loads("cube({1 at 0 sec linear 2 at 1 sec});", fps=10)) == range(0, 11)
    k = charli.loads("var t = 3;\ncube({1 at 0 sec linear 2 at t sec});")
    assert last_cue_time(k.description, k.fps) == 0.0 and animation_frames(k) == range(0, 1)


def test_a_script_moved_only_by_controllers_runs_a_fixed_time():
    k = charli.loads('control sparks = particles("", 10, 20, 1, 1, 1, 0.3);\ncube;')
    assert animation_frames(k) == range(0, round(CONTROLLED_SECONDS * 24) + 1)


def test_ranges_as_the_command_line_writes_them():
    d = range(0, 97)
    assert parse_frames("10:20", d) == range(10, 21) and parse_frames(":3", d) == range(0, 4)
    with pytest.raises(CharliError):
        parse_frames("20:10", d)


def test_the_render_loop_and_the_exporters_use_the_kernels():
    assert loop.animation_frames is sampling.animation_frames is animation_frames
    assert loop.parse_frames is sampling.parse_frames is parse_frames
