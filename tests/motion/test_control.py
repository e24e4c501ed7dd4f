"""Controllers and the kernel: declarations, channel reads, the event list, capture, replay, staleness, bake."""

from __future__ import annotations

import warnings
from pathlib import Path

import numpy as np
import pytest

import charli
from charli.errors import CharliError
from charli.kernel.control import CaptureStale
from charli.kernel.registry import Registry
from charli.motion.bake import bake, exact_keyframes, keyframes
from charli.motion.controller import Controller
from charli.motion.events import FRAME, EventList
from charli.types.base import Param


class Follow(Controller):
    """Chases an instance with a first-order lag, integrating four sub-steps a frame."""

    name = "follow"
    params = (Param("target", "string"), Param("rate", "number", 2.0))
    channels = {"x": False, "y": False, "trail": True}
    item_noun = "point"

    def __init__(self, declared: str) -> None:
        super().__init__(declared)
        self.p = np.zeros(3)
        self.steps: list[float] = []

    def start(self, ctx) -> None:
        self.ctx = ctx
        self.h = ctx.frame_dt / 4
        ctx.every(self.h, self.step)

    def step(self) -> None:
        target, rate = self.ctx.args()
        self.steps.append(self.ctx.time)
        goal = self.ctx.position(target)
        self.p += (goal - self.p) * min(1.0, rate * self.h)

    def values(self):
        return {"x": self.p[0], "y": self.p[1], "trail": [self.p[0], self.p[1], 7.0]}


SCRIPT = """\
control f = follow("goal", {1 at 0 sec linear 5 at 2 sec});

def goal
    cube(0.2);
end;

def dog
    sphere(0.3);
end;

goal translate({0 at 0 sec ease 4 at 2 sec}, 1, 0);
dog translate(f.x, f.y, 0);
for i = 1 to 3
    dog translate(f.trail[i], 0, 1);
end;
"""


@pytest.fixture
def registry():
    reg = Registry.default()
    reg.register(Follow)
    return reg


def positions(r):
    return [m[:3, 3].copy() for rec, m, _ in r.primitives() if rec.name == "sphere"]


def test_channels_are_read_and_written_back(registry):
    k = charli.loads(SCRIPT, registry=registry)
    assert "control f = follow(\"goal\", { 1 at 0 sec linear 5 at 2 sec });" in k.to_script()
    assert "dog translate(f.trail[i], 0, 1);" in k.to_script()
    again = charli.loads(k.to_script(), registry=registry)
    assert again.description == k.description


def test_frames_are_captured_and_replayed_without_waking(registry):
    k = charli.loads(SCRIPT, registry=registry)
    k.goto_frame(10)
    assert k.stats["controller_wakes"] == 40  # four sub-steps for each of frames 1..10
    p10 = positions(k.realisation)
    k.goto_frame(20)
    assert k.stats["controller_wakes"] == 40
    k.goto_frame(10)
    assert k.stats["controller_wakes"] == 0
    assert all(np.array_equal(a, b) for a, b in zip(positions(k.realisation), p10))
    # it moved towards the goal, and the indexed channel reads its items from 1
    assert 0 < p10[0][0] < 1 and 0 < p10[0][1] < 1
    assert p10[3][0] == 7.0 and p10[1][0] == p10[0][0]


def test_a_controller_steps_between_frames_at_exact_times(registry):
    k = charli.loads(SCRIPT, registry=registry)
    k.goto_frame(2)
    steps = k.controllers["f"].steps
    assert steps == [j * (1 / 24 / 4) for j in range(1, 9)]


def test_the_arguments_are_animatable(registry):
    # the rate grows from 1 to 5: a kernel whose rate is held at 1 lags further behind
    held = SCRIPT.replace("{1 at 0 sec linear 5 at 2 sec}", "1")
    a, b = charli.loads(SCRIPT, registry=registry), charli.loads(held, registry=registry)
    pa, pb = positions(a.goto_frame(40))[0], positions(b.goto_frame(40))[0]
    assert pa[0] > pb[0] + 0.1


def test_a_fresh_kernel_at_a_frame_equals_one_that_ran_there(registry):
    k = charli.loads(SCRIPT, registry=registry)
    k.run(range(0, 30))
    fresh = charli.loads(SCRIPT, registry=registry)
    for n in (29, 3, 17):
        assert [p.tolist() for p in positions(k.goto_frame(n))] == \
               [p.tolist() for p in positions(fresh.goto_frame(n))]


def test_an_edit_to_what_the_controller_read_makes_the_capture_stale(registry):
    k = charli.loads(SCRIPT, registry=registry)
    k.goto_frame(24)
    before = positions(k.realisation)[0]
    goal = k.node("").items[0]
    k.set_argument(goal, 1, 3.0, modifier=0)  # the goal moves up: what `follow` read has changed
    with pytest.warns(CaptureStale, match="controller `f` is stale"):
        k.goto_frame(24)
    assert "f" in k.stale
    assert k.stats["controller_wakes"] == 0 and np.array_equal(positions(k.realisation)[0], before)
    k.rerun()
    assert k.stale == {}
    after = positions(k.realisation)[0]
    assert after[1] > before[1] + 0.5


def test_an_edit_elsewhere_leaves_the_capture_fresh(registry):
    k = charli.loads(SCRIPT, registry=registry)
    k.goto_frame(5)
    dog = k.node("dog").items[0]
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        k.set_argument(dog, 0, 0.5)  # the dog's own shape: not something `follow` read
        k.goto_frame(5)
    assert k.stale == {}


def test_bake_renders_the_same_frames_without_the_controller(registry):
    k = charli.loads(SCRIPT, registry=registry)
    text, report = bake(k, range(0, 49), tolerance=1e-4)
    code = "\n".join(line for line in text.splitlines() if not line.startswith("//"))
    assert "control" not in code and "f." not in code
    assert "choose(i, " in text
    assert report.reads == 3 and report.max_error <= 1e-4
    baked = charli.loads(text)  # the default registry: no `follow` is needed any more
    for n in range(0, 49, 4):
        a, b = positions(k.goto_frame(n)), positions(baked.goto_frame(n))
        assert max(float(np.abs(x - y).max()) for x, y in zip(a, b)) <= 1e-4


def test_an_exact_bake_gives_every_frame_bit_for_bit(registry):
    k = charli.loads(SCRIPT, registry=registry)
    text, report = bake(k, range(0, 25), exact=True)
    baked = charli.loads(text)
    for n in range(25):
        assert [p.tolist() for p in positions(k.goto_frame(n))] == \
               [p.tolist() for p in positions(baked.goto_frame(n))]


def test_keyframes_keep_what_linear_interpolation_needs():
    v = np.array([0, 1, 2, 3, 3, 3, 10.0])
    assert keyframes(v, 0.0) == [0, 3, 5, 6]
    assert exact_keyframes(v) == [0, 1, 2, 3, 5, 6]
    t = np.linspace(0, 1, 50)
    keep = keyframes(t ** 2, 1e-3)
    approx = np.interp(np.arange(50), keep, (t ** 2)[keep])
    assert np.max(np.abs(approx - t ** 2)) <= 1e-3 and len(keep) < 20


# ------------------------------------------------------------------------- the event list
def test_event_list_orders_by_time_then_priority_then_scheduling():
    ev = EventList()
    seen = []
    ev.schedule(1.0, lambda: seen.append("frame"), FRAME)
    ev.schedule(1.0, lambda: seen.append("b"))
    ev.schedule(0.5, lambda: seen.append("a"))
    ev.schedule(1.0, lambda: seen.append("c"))
    ev.run_until(1.0)
    assert seen == ["a", "b", "c", "frame"] and ev.now == 1.0


def test_event_list_refuses_the_past():
    ev = EventList()
    ev.schedule(2.0, lambda: None)
    ev.run_until(2.0)
    with pytest.raises(CharliError, match="earlier than the current time, 2 s"):
        ev.schedule(1.5, lambda: None, label="late")


def test_a_controller_scheduling_the_past_gets_a_placed_error(registry):
    class Late(Follow):
        name = "late"

        def start(self, ctx):
            ctx.schedule(ctx.time + 0.1, lambda: ctx.schedule(0.05, lambda: None))

    registry.register(Late)
    k = charli.loads('control f = late("goal");\ndef goal cube(1); end;\ngoal;\n', registry=registry)
    with pytest.raises(CharliError) as err:
        k.goto_frame(5)
    text = err.value.format()
    assert "earlier than the current time" in text and "control f = late" in text


# ------------------------------------------------------------------------- load-time errors
@pytest.mark.parametrize("script, message", [
    ('control f = nothing();\n', "unknown controller `nothing`"),
    ('control f = follow();\n', "`follow` takes 1 to 2 arguments"),
    ('control f = follow(3);\n', "must be a string, not a number"),
    ('var a = 1;\ncontrol f = follow("g", a);\n', "but not `a`"),
    ('control f = follow("g");\ncube(f.z);\n', "has no channel `z`"),
    ('control f = follow("g");\ncube(f.trail);\n', "one value per point: index it"),
    ('control f = follow("g");\ncube(f.x[1]);\n', "holds a single value: it takes no index"),
    ('var f;\ncube(f.x);\n', "`f` is a variable, not a controller"),
    ('cube(g.x);\n', "unknown controller `g`"),
    ('def m control f = follow("g"); cube(1); end;\nm;\n', "belong at the top of the script"),
    ('cube(1);\ncontrol f = follow("g");\n', "come after the `var` declarations"),
])
def test_declaration_errors_are_placed(registry, script, message):
    with pytest.raises(CharliError) as err:
        charli.loads(script, registry=registry)
    assert message in err.value.format()


def test_an_index_outside_the_channel_is_a_placed_error(registry):
    k = charli.loads('control f = follow("g");\ndef g cube(1); end;\ng;\ncube(f.trail[4]);\n',
                     registry=registry)
    with pytest.raises(CharliError) as err:
        k.goto_frame(0)
    assert "index 4 is outside `f.trail`, which holds 3 values" in err.value.format()


def test_reading_an_instance_that_is_not_there_says_what_is(registry):
    k = charli.loads('control f = follow("gaol");\ndef goal cube(1); end;\ngoal;\n', registry=registry)
    with pytest.raises(CharliError) as err:
        k.goto_frame(3)
    assert "no instance `gaol`" in str(err.value) and "goal" in err.value.format()


def test_a_replayed_frame_is_not_traversed_again_and_an_edit_still_shows(registry):
    k = charli.loads(SCRIPT, registry=registry)
    k.run(range(0, 12))
    listing = k.goto_frame(6).listing()
    assert k.stats["frames_replayed"] == 1 and k.stats["records_evaluated"] == 0
    assert listing == charli.loads(SCRIPT, registry=registry).goto_frame(6).listing()
    k.set_argument(k.node("dog").items[0], 0, 0.5)
    r = k.goto_frame(6)
    assert k.stats.get("frames_replayed", 0) == 0 and "sphere( 0.5 )" in r.listing()
    assert k.stats["controller_wakes"] == 0


def test_a_controller_attaches_through_the_api_to_an_item_parameter(registry):
    k = charli.loads(SCRIPT.replace("dog translate(f.x, f.y, 0);", "dog translate(2, 0, 0);"),
                     registry=registry)
    dog = k.node("").items[1]
    k.set_argument(dog, 1, "f.y", modifier=0)  # the second parameter of its translate, by position
    assert "dog translate(2, f.y, 0);" in k.to_script()
    k.goto_frame(24)
    assert positions(k.realisation)[0][1] == k.captured("f")[24]["y"]


def test_rerun_runs_the_controllers_again_to_the_current_frame():
    # the springs read the hand's position when they start: realising that instant for them must not
    # move the kernel to it (rerun used to leave the kernel at frame 0, with only frame 0 captured)
    whip = (Path(__file__).resolve().parents[2] / "examples" / "motion" / "whip.charli").read_text()
    k = charli.loads(whip)
    k.goto_frame(12)
    before = k.realisation.listing()
    r = k.rerun()
    assert (k.frame, k.time) == (12, 0.5) and (r.instant.frame, r.instant.time) == (12, 0.5)
    assert sorted(k.captured("whip")) == list(range(13))
    assert r is k.realisation and r.listing() == before
    fresh = charli.loads(whip)
    assert fresh.goto_frame(12).listing() == r.listing()
