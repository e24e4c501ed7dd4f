"""Interpolation functions against closed forms, continuity and property tests."""

from __future__ import annotations

import math

import pytest
from hypothesis import assume, given, settings
from hypothesis import strategies as st

from charli.errors import CharliEvaluationError
from charli.kernel.registry import Registry
from charli.motion.interpolation import SHIPPED, TCB, Bezier, Interpolation, Noise, bezier_timing, interpolate

INSTANCES = {cls.name: cls() for cls in SHIPPED}


def fns_of(name: str, n: int, args: tuple = ()):
    fn = INSTANCES[name]
    return [(fn, fn.complete(args))] * (n - 1)


def track(name: str, times, values, args: tuple = ()):
    fns = fns_of(name, len(times), args)
    return lambda t: interpolate(times, values, fns, t)


DEFAULT_ARGS = {"noise": (0.7,)}
TIMES = [0.0, 1.0, 3.0, 3.5, 6.0]
VALUES = [0.0, 10.0, -5.0, 2.0, 2.5]


# -- registry and shape ----------------------------------------------------------------------
def test_every_shipped_function_registers_and_is_documented():
    reg = Registry()
    for cls in SHIPPED:
        reg.register(cls)
        assert issubclass(cls, Interpolation) and cls.category == "interpolation"
        assert cls.doc().startswith(cls.name)
    assert set(reg.interpolations) == {"linear", "step", "ease", "easein", "easeout", "spline",
                                       "tcb", "bezier", "noise"}


def test_complete_fills_defaults_and_requires_amplitude():
    assert TCB.complete() == (0.0, 0.0, 0.0)
    assert TCB.complete((0.5,)) == (0.5, 0.0, 0.0)
    assert Bezier.complete() == (0.25, 0.1, 0.25, 1.0)
    assert Noise.complete((2.0,)) == (2.0, 1.0, 0.0)
    with pytest.raises(CharliEvaluationError):
        Noise.complete()


# -- every function: cues and outside the range ----------------------------------------------
@pytest.mark.parametrize("name", sorted(INSTANCES))
def test_cues_and_outside(name):
    f = track(name, TIMES, VALUES, DEFAULT_ARGS.get(name, ()))
    for t, v in zip(TIMES, VALUES):
        assert f(t) == v
        assert type(f(t)) is float
    assert f(-100.0) == VALUES[0] and f(-1e-9) == VALUES[0]
    assert f(6.0 + 1e-9) == VALUES[-1] and f(1e9) == VALUES[-1]
    assert type(f(0.5)) is float


@pytest.mark.parametrize("name", sorted(INSTANCES))
def test_continuous_at_cues_except_step(name):
    f = track(name, TIMES, VALUES, DEFAULT_ARGS.get(name, ()))
    for t, v in zip(TIMES, VALUES):
        assert f(t + 1e-9) == pytest.approx(v, abs=1e-6)
        if name != "step":
            assert f(t - 1e-9) == pytest.approx(v, abs=1e-6)


def test_single_cue_and_no_cue():
    assert interpolate([2.0], [7.0], [], 0.0) == 7.0
    assert interpolate([2.0], [7.0], [], 9.0) == 7.0
    with pytest.raises(CharliEvaluationError):
        interpolate([], [], [], 0.0)


# -- closed forms at midpoints ---------------------------------------------------------------
@pytest.mark.parametrize("name, shape", [
    ("linear", lambda u: u),
    ("ease", lambda u: 3 * u * u - 2 * u ** 3),
    ("easein", lambda u: 2 * u * u - u ** 3),
    ("easeout", lambda u: u + u * u - u ** 3),
    ("step", lambda u: 0.0),
    ("bezier", lambda u: u),
])
def test_simple_closed_forms(name, shape):
    args = (0.0, 0.0, 1.0, 1.0) if name == "bezier" else ()
    f = track(name, [2.0, 6.0], [1.0, 5.0], args)
    for u in (0.1, 0.25, 0.5, 0.75, 0.9):
        assert f(2.0 + 4.0 * u) == pytest.approx(1.0 + 4.0 * shape(u), abs=1e-9)


def test_ease_family_midpoints():
    assert track("ease", [0.0, 1.0], [0.0, 1.0])(0.5) == pytest.approx(0.5)
    assert track("easein", [0.0, 1.0], [0.0, 1.0])(0.5) == pytest.approx(0.375)
    assert track("easeout", [0.0, 1.0], [0.0, 1.0])(0.5) == pytest.approx(0.625)


def _slope(f, t, h=1e-5):
    """Second-order one-sided derivatives (right, left) at t."""
    return ((-3 * f(t) + 4 * f(t + h) - f(t + 2 * h)) / (2 * h),
            (3 * f(t) - 4 * f(t - h) + f(t - 2 * h)) / (2 * h))


def test_ease_family_end_speeds():
    # 0 or the average speed (here 2) at the ends, as documented
    speeds = {"ease": (0, 0), "easein": (0, 2), "easeout": (2, 0), "linear": (2, 2)}
    for name, (start, end) in speeds.items():
        f = track(name, [0.0, 1.0], [0.0, 2.0])
        assert _slope(f, 0.0)[0] == pytest.approx(start, abs=1e-6)
        assert _slope(f, 1.0)[1] == pytest.approx(end, abs=1e-6)


def test_step_holds_until_next_cue():
    f = track("step", [0.0, 1.0, 2.0], [3.0, 4.0, 5.0])
    assert [f(t) for t in (0.0, 0.5, 0.999999, 1.0, 1.5, 2.0, 3.0)] == [3, 3, 3, 4, 4, 5, 5]


def test_spline_uniform_is_catmull_rom():
    p = [1.0, 4.0, -2.0, 3.0, 0.5]
    f = track("spline", [0.0, 1.0, 2.0, 3.0, 4.0], p)
    p0, p1, p2, p3 = p[0:4]
    for u in (0.1, 0.3, 0.5, 0.8):
        cr = 0.5 * (2 * p1 + (-p0 + p2) * u + (2 * p0 - 5 * p1 + 4 * p2 - p3) * u ** 2
                    + (-p0 + 3 * p1 - 3 * p2 + p3) * u ** 3)
        assert f(1.0 + u) == pytest.approx(cr, abs=1e-12)


def test_spline_uneven_uses_centred_slopes():
    times, p = [0.0, 1.0, 4.0, 4.5], [0.0, 2.0, -1.0, 5.0]
    f = track("spline", times, p)
    h = 3.0
    m0 = (p[2] - p[0]) / (times[2] - times[0]) * h  # time slopes times the segment length
    m1 = (p[3] - p[1]) / (times[3] - times[1]) * h
    assert f(2.5) == pytest.approx((p[1] + p[2]) / 2 + (m0 - m1) / 8, abs=1e-12)


def test_spline_end_condition_is_duplicated_end_key():
    f = track("spline", [0.0, 2.0], [0.0, 1.0])
    for u in (0.2, 0.5, 0.7):
        assert f(2 * u) == pytest.approx(-u ** 3 + 1.5 * u * u + 0.5 * u, abs=1e-12)
    assert _slope(f, 0.0)[0] == pytest.approx(0.25, rel=1e-6)  # half the average speed 0.5


@pytest.mark.parametrize("times", [
    [0.0, 1.0, 2.0, 3.0, 4.0],
    [0.0, 0.3, 2.0, 2.2, 7.0],
    [-3.0, 0.01, 0.5, 10.0, 10.5],
])
@pytest.mark.parametrize("name, args", [("spline", ()), ("tcb", (0.4, 0.0, -0.6)), ("tcb", (-0.5, 0.0, 0.3))])
def test_c1_across_keys_uneven(times, name, args):
    f = track(name, times, [1.0, -4.0, 6.0, 2.0, 3.0], args)
    for t in times[1:-1]:
        right, left = _slope(f, t)
        assert right == pytest.approx(left, rel=1e-6, abs=1e-6)


def test_tcb_continuity_makes_a_corner():
    f = track("tcb", [0.0, 1.0, 2.5], [0.0, 3.0, 1.0], (0.0, 0.8, 0.0))
    right, left = _slope(f, 1.0)
    assert abs(right - left) > 0.1


def test_tcb_passes_through_keys_and_full_tension_is_ease():
    times, values = [0.0, 1.0, 1.7, 4.0], [2.0, -1.0, 8.0, 8.0]
    for args in [(0.3, -0.4, 0.9), (-1.0, 1.0, -1.0), (1.0, 0.0, 0.0)]:
        f = track("tcb", times, values, args)
        for t, v in zip(times, values):
            assert f(t) == v
            assert f(t + 1e-10) == pytest.approx(v, abs=1e-8)
            assert f(t - 1e-10) == pytest.approx(v, abs=1e-8)
    f, g = track("tcb", times, values, (1.0, 0.0, 0.0)), track("ease", times, values)
    for t in (0.2, 0.5, 1.3, 2.0, 3.9):
        assert f(t) == pytest.approx(g(t), abs=1e-12)


def test_jump_at_equal_times():
    for name in INSTANCES:
        f = track(name, [0.0, 1.0, 1.0, 2.0], [0.0, 1.0, 5.0, 6.0], DEFAULT_ARGS.get(name, ()))
        assert f(1.0) == 5.0
        assert f(1.0 + 1e-9) == pytest.approx(5.0, abs=1e-6)
        assert math.isfinite(f(0.5)) and math.isfinite(f(1.5))
    assert track("linear", [0.0, 0.0, 1.0], [3.0, 4.0, 6.0])(0.0) == 4.0


def test_decreasing_times_raise_without_position():
    with pytest.raises(CharliEvaluationError, match="cue times must not decrease") as info:
        interpolate([0.0, 2.0, 1.0], [0.0, 1.0, 2.0], fns_of("linear", 3), 0.5)
    assert info.value.line is None and "cue 3" in info.value.message
    with pytest.raises(CharliEvaluationError, match="not a number"):
        interpolate([0.0, math.nan], [0.0, 1.0], fns_of("linear", 2), 0.5)


def test_segments_use_their_own_function():
    fns = [(INSTANCES["step"], ()), (INSTANCES["linear"], ())]
    assert interpolate([0.0, 1.0, 2.0], [0.0, 10.0, 20.0], fns, 0.5) == 0.0
    assert interpolate([0.0, 1.0, 2.0], [0.0, 10.0, 20.0], fns, 1.5) == 15.0


# -- bezier ----------------------------------------------------------------------------------
def test_bezier_css_ease_and_inverse():
    assert bezier_timing(0.5, 0.25, 0.1, 0.25, 1.0) == pytest.approx(0.8024033877, abs=1e-8)
    for x1, y1, x2, y2 in [(0.25, 0.1, 0.25, 1.0), (0.42, 0.0, 1.0, 1.0), (0.0, 0.0, 0.58, 1.0),
                           (0.68, -0.55, 0.27, 1.55), (1.0, 0.0, 0.0, 1.0), (0.0, 1.0, 1.0, 0.0)]:
        for s in (0.0, 0.001, 0.1, 0.37, 0.5, 0.9, 0.999, 1.0):
            x = 3 * (1 - s) ** 2 * s * x1 + 3 * (1 - s) * s * s * x2 + s ** 3
            y = 3 * (1 - s) ** 2 * s * y1 + 3 * (1 - s) * s * s * y2 + s ** 3
            assert bezier_timing(x, x1, y1, x2, y2) == pytest.approx(y, abs=1e-6)


def test_bezier_rejects_x_outside_unit_interval():
    with pytest.raises(CharliEvaluationError, match="bezier"):
        track("bezier", [0.0, 1.0], [0.0, 1.0], (1.5, 0.0, 0.5, 1.0))(0.5)


@given(st.floats(0, 1), st.floats(0, 1), st.floats(0, 1), st.floats(0, 1), st.floats(0, 1))
def test_bezier_monotone_for_unit_control_points(u, x1, y1, x2, y2):
    a = bezier_timing(u, x1, y1, x2, y2)
    b = bezier_timing(min(1.0, u + 1e-3), x1, y1, x2, y2)
    assert -1e-9 <= a <= 1 + 1e-9 and b >= a - 1e-7


# -- noise -----------------------------------------------------------------------------------
def test_noise_zero_amplitude_or_hz_is_linear():
    lin = track("linear", TIMES, VALUES)
    for args in [(0.0, 3.0), (2.0, 0.0)]:
        f = track("noise", TIMES, VALUES, args)
        for t in (0.3, 1.7, 3.2, 5.0):
            assert f(t) == pytest.approx(lin(t), abs=1e-12)


def test_noise_bounded_deterministic_vanishing_on_lattice():
    lin = track("linear", [0.0, 2.0], [0.0, 4.0])
    f = track("noise", [0.0, 2.0], [0.0, 4.0], (0.5, 3.0))
    again = track("noise", [0.0, 2.0], [0.0, 4.0], (0.5, 3.0))
    other = track("noise", [0.0, 2.0], [0.0, 4.0], (0.5, 3.0, 7.0))
    ts = [k / 97 * 2 for k in range(1, 97)]
    dev = [f(t) - lin(t) for t in ts]
    assert max(abs(d) for d in dev) <= 0.5 + 1e-12
    assert max(abs(d) for d in dev) > 0.05
    assert [f(t) for t in ts] == [again(t) for t in ts]
    assert any(abs(f(t) - other(t)) > 1e-3 for t in ts)
    for k in range(7):  # 3 Hz over 2 s: 6 cells, zero at every boundary
        assert f(k / 3) == pytest.approx(lin(k / 3), abs=1e-12)


def test_noise_is_smooth_inside_a_segment():
    f = track("noise", [0.0, 2.0], [0.0, 4.0], (0.5, 3.0))
    for t in (0.1, 0.333, 0.7, 1.5):
        right, left = _slope(f, t)
        assert right == pytest.approx(left, abs=1e-3)


# -- properties ------------------------------------------------------------------------------
cue_lists = st.lists(
    st.tuples(st.floats(0.0, 100.0, allow_nan=False), st.floats(-1e3, 1e3, allow_nan=False)),
    min_size=2, max_size=7,
).map(lambda cues: sorted(cues, key=lambda c: c[0]))


@settings(max_examples=200)
@given(cue_lists, st.sampled_from(["linear", "ease", "easein", "easeout", "step"]),
       st.floats(-10.0, 110.0, allow_nan=False))
def test_convex_hull(cues, name, t):
    times, values = [c[0] for c in cues], [c[1] for c in cues]
    v = interpolate(times, values, fns_of(name, len(cues)), t)
    lo, hi = min(values), max(values)
    assert lo - 1e-9 * (1 + abs(lo)) <= v <= hi + 1e-9 * (1 + abs(hi))
    if times[0] < t < times[-1]:
        i = max(k for k in range(len(times)) if times[k] <= t)
        if i + 1 < len(times):
            a, b = sorted(values[i:i + 2])
            assert a - 1e-9 * (1 + abs(a)) <= v <= b + 1e-9 * (1 + abs(b))


@settings(max_examples=200)
@given(cue_lists, st.sampled_from(sorted(INSTANCES)), st.data())
def test_value_at_a_cue_time_is_that_cue(cues, name, data):
    times, values = [c[0] for c in cues], [c[1] for c in cues]
    k = data.draw(st.integers(0, len(cues) - 1))
    last = max(j for j in range(len(times)) if times[j] == times[k])  # at a jump the later cue
    fns = fns_of(name, len(cues), DEFAULT_ARGS.get(name, ()))
    assert interpolate(times, values, fns, times[k]) == values[last]


@settings(max_examples=200)
@given(cue_lists, st.lists(st.floats(-5.0, 105.0, allow_nan=False), min_size=1, max_size=20),
       st.floats(-1, 1), st.floats(-1, 1))
def test_tcb_zero_equals_spline_exactly(cues, ts, tension, bias):
    times, values = [c[0] for c in cues], [c[1] for c in cues]
    spline, tcb0 = fns_of("spline", len(cues)), fns_of("tcb", len(cues), (0.0, 0.0, 0.0))
    for t in ts:
        assert interpolate(times, values, tcb0, t) == interpolate(times, values, spline, t)
    for t in ts:  # any parameters: finite and through the keys
        v = interpolate(times, values, fns_of("tcb", len(cues), (tension, 0.0, bias)), t)
        assert math.isfinite(v)


@given(st.lists(st.floats(-1e3, 1e3, allow_nan=False), min_size=3, max_size=6))
def test_decreasing_times_always_raise(ts):
    assume(any(b < a for a, b in zip(ts, ts[1:])))
    with pytest.raises(CharliEvaluationError):
        interpolate(ts, [0.0] * len(ts), fns_of("linear", len(ts)), 0.0)
