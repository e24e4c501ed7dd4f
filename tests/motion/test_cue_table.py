"""Constant tracks compiled to cue tables give exactly the values `interpolate` gives."""

from __future__ import annotations

import math

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

import charli
from charli.errors import CharliEvaluationError
from charli.motion.interpolation import SHIPPED, interpolate
from charli.motion.table import CueTable

INSTANCES = {cls.name: cls() for cls in SHIPPED}
finite = st.floats(-1e6, 1e6, allow_nan=False)
unit = st.floats(0.0, 1.0)
ARGS = {
    "tcb": st.tuples(st.floats(-1, 1), st.floats(-1, 1), st.floats(-1, 1)),
    "bezier": st.tuples(unit, st.floats(-2, 2), unit, st.floats(-2, 2)),
    "noise": st.tuples(st.floats(-5, 5), st.floats(0, 30), st.floats(0, 100)),
}


@st.composite
def cues(draw, least: int = 1):
    """Cue times (some equal: jumps), values, and a function with arguments per segment."""
    n = draw(st.integers(least, 40))
    gaps = draw(st.lists(st.one_of(st.just(0.0), st.floats(1e-6, 10.0)), min_size=n - 1, max_size=n - 1))
    t = draw(st.floats(-100, 100))
    times = [t]
    for g in gaps:
        times.append(times[-1] + g)
    values = draw(st.lists(finite, min_size=n, max_size=n))
    fns = []
    for _ in range(n - 1):
        name = draw(st.sampled_from(sorted(INSTANCES)))
        fn = INSTANCES[name]
        args = draw(ARGS[name]) if name in ARGS and (name == "noise" or draw(st.booleans())) else ()
        fns.append((fn, fn.complete(args)))
    return times, values, fns


def instants(times, data):
    inside = data.draw(st.lists(st.floats(times[0] - 5, times[-1] + 5), max_size=20))
    return [*times, *inside, times[0] - 1e-9, math.nextafter(times[-1], math.inf), math.nan, -math.inf,
            math.inf]


def same(a: float, b: float) -> bool:
    return (a == b and math.copysign(1, a) == math.copysign(1, b)) or (a != a and b != b)


@settings(max_examples=300, deadline=None)
@given(cues(), st.data())
def test_table_equals_interpolate_exactly(track, data):
    times, values, fns = track
    table = CueTable(times, values, fns)
    for t in instants(times, data):
        try:
            want = interpolate(times, values, fns, t)
        except CharliEvaluationError as err:
            with pytest.raises(CharliEvaluationError, match=str(err.message)):
                table.at(t)
            continue
        got = table.at(t)
        assert type(got) is float
        assert same(got, want), (t, got, want)


def test_decreasing_times_are_refused():
    linear = INSTANCES["linear"]
    with pytest.raises(CharliEvaluationError, match="must not decrease"):
        CueTable([0.0, 2.0, 1.0], [0.0, 1.0, 2.0], [(linear, ())] * 2)


def fmt(x: float) -> str:
    return repr(float(x))


@settings(max_examples=60, deadline=None)
@given(cues(least=2), st.data(), st.sampled_from(["sec", "frame"]))
def test_a_loaded_track_equals_interpolate_of_its_cues(track, data, unit):
    """Through the kernel: the script's track, compiled, against `interpolate` of the same cues."""
    times, values, fns = track
    fps = 24.0
    written = [t * fps if unit == "frame" else t for t in times]
    at = (lambda t: f"at frame {fmt(t)}") if unit == "frame" else (lambda t: f"at {fmt(t)} sec")
    parts = [f"{fmt(values[0])} {at(written[0])}"]
    for (fn, args), v, t in zip(fns, values[1:], written[1:]):
        spec = fn.name + ("(" + ", ".join(map(fmt, args)) + ")" if args else "")
        parts.append(f"{spec} {fmt(v)} {at(t)}")
    k = charli.loads("var x = 0;\nx = {" + " ".join(parts) + "};\ncube(1) translatex(x);")
    exact = [t / fps for t in written] if unit == "frame" else times
    for t in data.draw(st.lists(st.floats(exact[0] - 2, exact[-1] + 2), min_size=1, max_size=5)):
        try:
            want = interpolate(exact, values, fns, t)
        except CharliEvaluationError:
            with pytest.raises(CharliEvaluationError):
                k.goto_time(t)
            continue
        k.goto_time(t)
        (translate,) = [r for r in k.realisation if r.kind == "transform"]
        assert same(translate.params[0], want + 0.0), (t, translate.params[0], want)


def test_a_point_track_is_a_table_per_part():
    k = charli.loads("cube(1) rotate(30, {<0, 1, 0> at 0 sec ease <2, 4, 6> at 2 sec});")
    k.goto_time(0.5)
    (tr,) = [r for r in k.realisation if r.kind == "transform"]
    ease = INSTANCES["ease"]
    for part, start, end in zip(tr.params[1], (0.0, 1.0, 0.0), (2.0, 4.0, 6.0)):
        assert part == interpolate([0.0, 2.0], [start, end], [(ease, ())], 0.5)
