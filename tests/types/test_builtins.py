"""The expression builtins: degree trigonometry, arithmetic, domain errors, determinism."""

from __future__ import annotations

import math

import pytest
from hypothesis import given
from hypothesis import strategies as st

from charli.errors import CharliEvaluationError
from charli.kernel.registry import Builtin, Registry
from charli.types.builtins import SHIPPED, gradient_noise, hash_unit

B = {b.name: b for b in SHIPPED}


def call(name: str, *args: float) -> float:
    b = B[name]
    assert b.min_args <= len(args) <= b.max_args
    out = b.fn(*args)
    assert type(out) is float
    return out


angles = st.floats(-1e4, 1e4, allow_nan=False)
unit = st.floats(-1.0, 1.0)


def test_table_is_complete_and_documented():
    assert set(B) == {"sin", "cos", "tan", "asin", "acos", "atan", "atan2", "sqrt", "abs", "floor",
                      "ceil", "round", "min", "max", "clamp", "mix", "pow", "exp", "log",
                      "random", "noise", "choose"}
    reg = Registry()
    for b in SHIPPED:
        assert isinstance(b, Builtin) and b.doc.startswith(b.name + "(")
        reg.register(b)
    assert set(reg.builtins) == set(B)
    assert (B["min"].min_args, B["max"].min_args) == (2, 2) and B["max"].max_args >= 255
    assert (B["atan2"].min_args, B["clamp"].max_args, B["mix"].max_args) == (2, 3, 3)


# -- trigonometry in degrees -----------------------------------------------------------------
def test_exact_degree_values():
    assert call("sin", 90.0) == 1.0 and call("sin", 0.0) == 0.0 and call("sin", 180.0) == 0.0
    assert call("sin", 30.0) == 0.5 and call("sin", -90.0) == -1.0 and call("sin", 270.0) == -1.0
    assert call("cos", 0.0) == 1.0 and call("cos", 90.0) == 0.0 and call("cos", 60.0) == 0.5
    assert call("cos", 180.0) == -1.0 and call("cos", 720.0) == 1.0
    assert call("tan", 45.0) == 1.0 and call("tan", 0.0) == 0.0 and call("tan", -45.0) == -1.0
    assert call("asin", 1.0) == 90.0 and call("asin", -1.0) == -90.0 and call("asin", 0.5) == 30.0
    assert call("acos", 0.0) == 90.0 and call("acos", -1.0) == 180.0 and call("acos", 0.5) == 60.0
    assert call("atan", 1.0) == 45.0
    assert call("atan2", 1.0, 1.0) == 45.0 and call("atan2", 1.0, 0.0) == 90.0
    assert call("atan2", 0.0, -1.0) == 180.0 and call("atan2", -1.0, -1.0) == -135.0
    assert call("atan2", 0.0, 0.0) == 0.0
    assert call("sin", 0.5) == pytest.approx(math.sin(math.pi / 360))


@given(angles)
def test_trig_identities(a):
    s, c = call("sin", a), call("cos", a)
    assert s * s + c * c == pytest.approx(1.0, abs=1e-12)
    assert s == pytest.approx(call("cos", 90.0 - a), abs=1e-9)
    assert s == pytest.approx(-call("sin", -a), abs=1e-12)
    assert s == pytest.approx(call("sin", a + 360.0), abs=1e-9)
    assert s == pytest.approx(math.sin(math.radians(a)), abs=1e-9)
    if abs(c) > 1e-6:
        assert call("tan", a) == pytest.approx(s / c, rel=1e-9, abs=1e-9)


@given(st.floats(-90.0, 90.0))
def test_inverse_trig(a):
    assert call("asin", call("sin", a)) == pytest.approx(a, abs=1e-6)
    assert call("acos", call("cos", a)) == pytest.approx(abs(a), abs=1e-6)
    if abs(a) < 89.9:
        assert call("atan", call("tan", a)) == pytest.approx(a, abs=1e-9)


@given(st.floats(-179.0, 179.0), st.floats(0.01, 100.0))
def test_atan2_recovers_direction(a, r):
    assert call("atan2", r * call("sin", a), r * call("cos", a)) == pytest.approx(a, abs=1e-9)


# -- arithmetic ------------------------------------------------------------------------------
def test_arithmetic_closed_forms():
    assert call("sqrt", 16.0) == 4.0 and call("sqrt", 0.0) == 0.0
    assert call("abs", -2.5) == 2.5
    assert (call("floor", -1.5), call("ceil", -1.5), call("floor", 2.0)) == (-2.0, -1.0, 2.0)
    assert [call("round", x) for x in (2.5, -2.5, 0.5, 1.4999, -0.4, 0.49999999999999994)] == \
        [3.0, -3.0, 1.0, 1.0, 0.0, 0.0]
    assert call("min", 3.0, 1.0) == 1.0 and call("min", 3.0, 1.0, -2.0, 5.0) == -2.0
    assert call("max", 3.0, 1.0) == 3.0 and call("max", *range(200)) == 199.0
    assert (call("clamp", 5.0, 0.0, 1.0), call("clamp", -5.0, 0.0, 1.0), call("clamp", 0.3, 0.0, 1.0)) \
        == (1.0, 0.0, 0.3)
    assert (call("mix", 2.0, 4.0, 0.0), call("mix", 2.0, 4.0, 0.5), call("mix", 2.0, 4.0, 1.0)) == (2.0, 3.0, 4.0)
    assert call("mix", 0.1, 0.7, 1.0) == 0.7 and call("mix", 0.0, 1.0, 2.0) == 2.0
    assert call("pow", 2.0, 10.0) == 1024.0 and call("pow", -2.0, 3.0) == -8.0
    assert call("pow", 9.0, 0.5) == 3.0 and call("pow", 0.0, 0.0) == 1.0
    assert call("exp", 0.0) == 1.0 and call("log", 1.0) == 0.0
    assert call("log", math.e) == pytest.approx(1.0) and call("log", 8.0, 2.0) == pytest.approx(3.0)
    assert call("floor", math.inf) == math.inf


@pytest.mark.parametrize("name, args, message", [
    ("sqrt", (-1.0,), "sqrt of a negative number (-1)"),
    ("log", (0.0,), "log of a number that is not positive (0)"),
    ("log", (-3.0,), "not positive"),
    ("log", (2.0, 1.0), "base"),
    ("asin", (2.0,), "asin of a number outside [-1, 1] (2)"),
    ("acos", (-1.5,), "acos of a number outside"),
    ("pow", (-8.0, 1 / 3), "negative number (-8) to a non-integer power"),
    ("pow", (0.0, -1.0), "pow of 0 to a negative power"),
    ("pow", (10.0, 400.0), "too large"),
    ("exp", (1000.0,), "too large"),
    ("tan", (90.0,), "tan of 90 is undefined"),
    ("tan", (-270.0,), "undefined"),
    ("sin", (math.inf,), "infinite"),
    ("clamp", (1.0, 5.0, 0.0), "greater than the high bound"),
    ("random", (math.nan,), "not a number"),
    ("noise", (math.inf,), "not finite"),
])
def test_domain_errors(name, args, message):
    with pytest.raises(CharliEvaluationError) as info:
        B[name].fn(*args)
    assert message in info.value.message
    assert info.value.line is None and info.value.source is None


# -- deterministic randomness ----------------------------------------------------------------
def test_random_is_deterministic_uniform_and_seed_sensitive():
    xs = [call("random", float(k)) for k in range(2000)]
    assert xs == [call("random", float(k)) for k in range(2000)]
    assert all(0.0 <= x < 1.0 for x in xs)
    assert len(set(xs)) == len(xs)
    assert sum(xs) / len(xs) == pytest.approx(0.5, abs=0.03)
    assert sum(x < 0.25 for x in xs) / len(xs) == pytest.approx(0.25, abs=0.04)
    assert call("random", 1.5) != call("random", 1.0)
    assert call("random", -0.0) == call("random", 0.0)
    assert hash_unit(1, 2) == hash_unit(1, 2) != hash_unit(2, 1)


def test_random_known_value_is_stable_across_runs():
    # pinned: a script's scatter must not change between Charli versions or platforms
    assert call("random", 1.0) == pytest.approx(0.2172500017052832, abs=0.0)


@given(st.floats(-1e6, 1e6))
def test_noise_range_and_determinism(x):
    n = call("noise", x)
    assert -1.0 <= n <= 1.0
    assert n == call("noise", x)


def test_noise_zero_at_integers_smooth_and_not_trivial():
    assert all(call("noise", float(k)) == 0.0 for k in range(-20, 21))
    xs = [k / 100 for k in range(-500, 500)]
    ns = [call("noise", x) for x in xs]
    assert max(abs(a - b) for a, b in zip(ns, ns[1:])) < 0.05  # continuous
    assert max(abs(n) for n in ns) > 0.3
    h = 1e-5
    for x in (0.3, 1.0, 2.71, -4.0):  # continuous slope, including at the lattice points
        right = (call("noise", x + h) - call("noise", x)) / h
        left = (call("noise", x) - call("noise", x - h)) / h
        assert right == pytest.approx(left, abs=1e-3)


@given(st.floats(-100.0, 100.0), st.integers(0, 2 ** 40))
def test_gradient_noise_bounded_for_any_seed(x, seed):
    assert -1.0 <= gradient_noise(x, seed) <= 1.0


def test_choose_evaluates_only_the_value_it_picks():
    import charli

    k = charli.loads("for i = 1 to 3 cube(choose(i, 1, 2, 1 / 0)); end;")
    try:
        k.goto_frame(0)
    except charli.CharliError as err:  # the third is evaluated only for i = 3
        assert "division by zero" in err.format() and "1 / 0" in err.format()
    else:
        raise AssertionError("the third value was never evaluated")
    k = charli.loads("for i = 1 to 2 cube(choose(i, 1, 2, 1 / 0)); end;")
    assert [r.params for r in k.goto_frame(0) if r.kind == "primitive"] == [(1.0,), (2.0,)]
