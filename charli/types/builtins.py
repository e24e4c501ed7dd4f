"""The builtin functions of Charli expressions: `sin(30)`, `clamp(x, 0, 1)`, `noise(time)`.

In: floats (the evaluated arguments of a call). Out: a Python float, or a
`CharliEvaluationError` without a position (the kernel adds it) for arguments
outside a function's domain. `SHIPPED` is the tuple of `Builtin` entries a
registry starts with; angles are in degrees, as everywhere in Charli.

The deterministic hash (`hash_unit`) and 1D gradient noise (`gradient_noise`)
are public so the `noise` interpolation function uses the same generator.
"""

from __future__ import annotations

import math
import struct

from ..errors import CharliEvaluationError
from .base import Builtin

__all__ = ["SHIPPED", "hash_unit", "float_key", "gradient_noise"]

_MASK = (1 << 64) - 1
_TWO_53 = 1.0 / 9007199254740992.0  # 2**-53


# -- deterministic hashing and noise ---------------------------------------------------------
def _mix(z: int) -> int:
    """The splitmix64 finaliser: a well-spread 64-bit permutation."""
    z = (z + 0x9E3779B97F4A7C15) & _MASK
    z = ((z ^ (z >> 30)) * 0xBF58476D1CE4E5B9) & _MASK
    z = ((z ^ (z >> 27)) * 0x94D049BB133111EB) & _MASK
    return z ^ (z >> 31)


def hash_unit(*keys: int) -> float:
    """A float in [0, 1) that depends only on the integer keys (same on every run and platform)."""
    h = 0x243F6A8885A308D3
    for k in keys:
        h = _mix(h ^ (k & _MASK))
    return (h >> 11) * _TWO_53


def float_key(x: float) -> int:
    """The IEEE-754 bits of x as an integer, so every distinct float hashes differently (-0 is 0)."""
    return struct.unpack("<q", struct.pack("<d", float(x) + 0.0))[0]


def gradient_noise(x: float, *seed: int) -> float:
    """1D gradient (Perlin) noise in [-1, 1]: 0 at every integer, C2 (quintic fade).

    The slope at integer k is uniform in [-1, 1], drawn from `hash_unit(*seed, k)`.
    """
    cell = math.floor(x)
    f = x - cell
    g0 = 2.0 * hash_unit(*seed, cell) - 1.0
    g1 = 2.0 * hash_unit(*seed, cell + 1) - 1.0
    s = f * f * f * (f * (f * 6.0 - 15.0) + 10.0)
    # each gradient's ramp contributes at most 1/4 in magnitude: scale by 2 to fill [-1, 1]
    return 2.0 * (g0 * f * (1.0 - s) + g1 * (f - 1.0) * s)


# -- trigonometry in degrees -----------------------------------------------------------------
def _quadrant(x: float) -> tuple[int, float]:
    """x = 90 q + d with q in 0..3 and |d| <= 45, computed exactly (the reduction is exact)."""
    r = math.fmod(x, 360.0)
    q = round(r / 90.0)
    return q % 4, r - 90.0 * q


_SQRT_HALF = math.sqrt(0.5)


def _sin_small(d: float) -> float:
    """sin of |d| <= 45 degrees, exact at ±30 and equal to cos at ±45."""
    if d == 30.0 or d == -30.0:
        return math.copysign(0.5, d)
    if d == 45.0 or d == -45.0:
        return math.copysign(_SQRT_HALF, d)
    return math.sin(math.radians(d))


def _cos_small(d: float) -> float:
    return _SQRT_HALF if d == 45.0 or d == -45.0 else math.cos(math.radians(d))


def _finite(name: str, x: float) -> float:
    x = float(x)
    if math.isinf(x):
        raise CharliEvaluationError(f"{name} of an infinite number ({x})")
    if x != x:
        raise CharliEvaluationError(f"{name} of NaN (what an undefined operation gives)")
    return x


def sin(x: float) -> float:
    """sin(x): sine of x degrees (exact at multiples of 30 where the value is 0, ±1/2 or ±1)."""
    q, d = _quadrant(_finite("sin", x))
    if q == 0:
        return _sin_small(d) + 0.0
    if q == 1:
        return _cos_small(d)
    if q == 2:
        return -_sin_small(d) + 0.0
    return -_cos_small(d)


def cos(x: float) -> float:
    """cos(x): cosine of x degrees (exact at multiples of 30 where the value is 0, ±1/2 or ±1)."""
    q, d = _quadrant(_finite("cos", x))
    if q == 0:
        return _cos_small(d)
    if q == 1:
        return -_sin_small(d) + 0.0
    if q == 2:
        return -_cos_small(d)
    return _sin_small(d) + 0.0


def tan(x: float) -> float:
    """tan(x): tangent of x degrees; an error at odd multiples of 90."""
    x = _finite("tan", x)
    q, d = _quadrant(x)
    if d == 45.0 or d == -45.0:
        t = math.copysign(1.0, d)
    else:
        t = math.tan(math.radians(d))
    if q % 2 == 0:
        return t + 0.0
    if t == 0.0:
        raise CharliEvaluationError(f"tan of {x:g} is undefined (an odd multiple of 90 degrees)")
    return -1.0 / t


def asin(x: float) -> float:
    """asin(x): the angle in degrees, in [-90, 90], whose sine is x (x in [-1, 1])."""
    x = float(x)
    if not -1.0 <= x <= 1.0:
        raise CharliEvaluationError(f"asin of a number outside [-1, 1] ({x:g})")
    if x == 0.5 or x == -0.5:
        return math.copysign(30.0, x)
    return math.degrees(math.asin(x))


def acos(x: float) -> float:
    """acos(x): the angle in degrees, in [0, 180], whose cosine is x (x in [-1, 1])."""
    x = float(x)
    if not -1.0 <= x <= 1.0:
        raise CharliEvaluationError(f"acos of a number outside [-1, 1] ({x:g})")
    if x == 0.5:
        return 60.0
    if x == -0.5:
        return 120.0
    return math.degrees(math.acos(x))


def atan(x: float) -> float:
    """atan(x): the angle in degrees, in (-90, 90), whose tangent is x."""
    return math.degrees(math.atan(float(x)))


def atan2(y: float, x: float) -> float:
    """atan2(y, x): the direction of the point (x, y) in degrees, in (-180, 180]; 0 for (0, 0)."""
    return math.degrees(math.atan2(float(y), float(x)))


# -- arithmetic ------------------------------------------------------------------------------
def sqrt(x: float) -> float:
    """sqrt(x): the square root of x (x >= 0)."""
    x = float(x)
    if x < 0.0:
        raise CharliEvaluationError(f"sqrt of a negative number ({x:g})")
    return math.sqrt(x)


def _abs(x: float) -> float:
    """abs(x): the magnitude of x."""
    return abs(float(x))


def floor(x: float) -> float:
    """floor(x): the largest integer not greater than x."""
    x = float(x)
    return float(math.floor(x)) if math.isfinite(x) else x


def ceil(x: float) -> float:
    """ceil(x): the smallest integer not less than x."""
    x = float(x)
    return float(math.ceil(x)) if math.isfinite(x) else x


def _round(x: float) -> float:
    """round(x): the nearest integer; halves round away from zero (round(2.5) = 3, round(-2.5) = -3)."""
    x = float(x)
    if not math.isfinite(x):
        return x
    f = math.floor(x)
    rest = x - f  # exact for every float with a fractional part
    if rest > 0.5 or (rest == 0.5 and x > 0.0):
        f += 1
    return float(f) + 0.0


def _min(*xs: float) -> float:
    """min(a, b, ...): the smallest of two or more numbers."""
    return float(min(xs))


def _max(*xs: float) -> float:
    """max(a, b, ...): the largest of two or more numbers."""
    return float(max(xs))


def clamp(x: float, lo: float, hi: float) -> float:
    """clamp(x, lo, hi): x limited to [lo, hi] (an error if lo > hi)."""
    x, lo, hi = float(x), float(lo), float(hi)
    if lo > hi:
        raise CharliEvaluationError(f"clamp: the low bound ({lo:g}) is greater than the high bound ({hi:g})")
    return lo if x < lo else hi if x > hi else x


def mix(a: float, b: float, t: float) -> float:
    """mix(a, b, t): linear blend, a at t = 0 and b at t = 1 (t is not limited to [0, 1])."""
    a, b, t = float(a), float(b), float(t)
    return b if t == 1.0 else a + (b - a) * t


def _pow(x: float, y: float) -> float:
    """pow(x, y): x to the power y (a negative x needs an integer y; 0 needs y >= 0)."""
    x, y = float(x), float(y)
    if x == 0.0 and y < 0.0:
        raise CharliEvaluationError(f"pow of 0 to a negative power ({y:g})")
    if x < 0.0 and math.isfinite(y) and y != math.floor(y):
        raise CharliEvaluationError(f"pow of a negative number ({x:g}) to a non-integer power ({y:g})")
    try:
        return math.pow(x, y)
    except (OverflowError, ValueError):
        raise CharliEvaluationError(f"pow({x:g}, {y:g}) is too large") from None


def exp(x: float) -> float:
    """exp(x): e to the power x."""
    x = float(x)
    try:
        return math.exp(x)
    except OverflowError:
        raise CharliEvaluationError(f"exp({x:g}) is too large") from None


def log(x: float, base: float | None = None) -> float:
    """log(x): the natural logarithm of x (x > 0); log(x, b): the logarithm to base b."""
    x = float(x)
    if x <= 0.0:
        raise CharliEvaluationError(f"log of a number that is not positive ({x:g})")
    if base is None:
        return math.log(x)
    base = float(base)
    if base <= 0.0 or base == 1.0:
        raise CharliEvaluationError(f"log to base {base:g}: the base must be positive and not 1")
    return math.log(x) / math.log(base)


# -- deterministic randomness ----------------------------------------------------------------
def random(seed: float) -> float:
    """random(seed): a float in [0, 1) that is the same every time for the same seed.

    Distinct seeds (1, 2, 1.5) give unrelated values, so `random(i)` in a `for` loop
    scatters copies reproducibly. Not a stateful generator: there is no hidden sequence.
    """
    seed = float(seed)
    if math.isnan(seed):
        raise CharliEvaluationError("random of a seed that is not a number")
    return hash_unit(float_key(seed))


def noise(x: float) -> float:
    """noise(x): smooth deterministic 1D gradient noise in [-1, 1], 0 at every integer x.

    Perlin noise with a random slope at each integer, blended with a quintic
    fade, so it is smooth (C2); `noise(time * 3)` wiggles about three times a second.
    """
    x = float(x)
    if not math.isfinite(x):
        raise CharliEvaluationError(f"noise of a number that is not finite ({x})")
    return gradient_noise(x)


def choose(i: float, values) -> float:
    """choose(i, v1, v2, ...): the i-th value (from 1); only that one is evaluated.

    `charli bake` writes an indexed controller channel as `choose(i, {...}, {...}, ...)`,
    one interpolation per item. `values` is evaluated where indexed (the kernel passes
    a lazy sequence).
    """
    if not float(i).is_integer() or not 1 <= i <= len(values):
        raise CharliEvaluationError(f"choose({i:g}, ...) needs an index from 1 to {len(values)}")
    return values[int(i) - 1]


def _entry(name: str, fn, min_args: int, max_args: int | None = None, lazy: bool = False,
           example: str = "") -> Builtin:
    return Builtin(name, fn, min_args, min_args if max_args is None else max_args,
                   (fn.__doc__ or "").strip(), lazy, example)


MAX_ARGS = 255
"""The most arguments `min` and `max` accept."""

SHIPPED: tuple[Builtin, ...] = (
    _entry("sin", sin, 1, example="for i = 1 to 12 cube(0.2) translate(i / 4, sin(i * 30), 0); end;"),
    _entry("cos", cos, 1, example="for i = 1 to 12 sphere(0.1) translate(cos(i * 30), sin(i * 30), 0); end;"),
    _entry("tan", tan, 1, example="line(<0, 0, 0>, <1, tan(30), 0>);"),
    _entry("asin", asin, 1, example="cube(1) rotatez(asin(0.5));"),
    _entry("acos", acos, 1, example="cube(1) rotatez(acos(0.5));"),
    _entry("atan", atan, 1, example="cube(1) rotatez(atan(1));"),
    _entry("atan2", atan2, 2, example="cube(1) scale(2, 0.1, 0.1) rotatez(atan2(3, 4));"),
    _entry("sqrt", sqrt, 1, example="cube(sqrt(2));"),
    _entry("abs", _abs, 1, example="for i = -3 to 3 cube(0.4) translate(i, abs(i), 0); end;"),
    _entry("floor", floor, 1, example="cube(1) translatey(floor(time * 2) / 2);"),
    _entry("ceil", ceil, 1, example="cube(1) translatey(ceil(time * 2) / 2);"),
    _entry("round", _round, 1, example="cube(1) translatex(round(2.6));"),
    _entry("min", _min, 2, MAX_ARGS, example="cube(1) translatey(min(time, 1, 2));"),
    _entry("max", _max, 2, MAX_ARGS, example="cube(1) translatey(max(0, sin(time * 180)));"),
    _entry("clamp", clamp, 3, example="cube(1) translatex(clamp(time * 2, 0, 3));"),
    _entry("mix", mix, 3, example="sphere(1) colour(mix(1, 0, 0.25), 0.2, mix(0, 1, 0.25));"),
    _entry("pow", _pow, 2, example="for i = 1 to 5 cube(pow(0.7, i)) translatex(i); end;"),
    _entry("exp", exp, 1, example="cube(1) translatey(exp(-time));"),
    _entry("log", log, 1, 2, example="for i = 1 to 8 cube(0.3) translate(i, log(i), 0); end;"),
    _entry("random", random, 1, example="for i = 1 to 20 sphere(0.1) translate(random(i) * 4, random(i + 100) * 4, 0); end;"),
    _entry("noise", noise, 1, example="cube(1) translatey(noise(time * 3) * 0.5);"),
    _entry("choose", choose, 2, 1 << 20, lazy=True, example="for i = 1 to 3 cube(choose(i, 0.5, 1, 1.5)) translatex(i * 2); end;"),
)
