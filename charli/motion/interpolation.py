"""Interpolation functions: the value of a `{ v0 at t0 fn1 v1 at t1 ... }` track at a time.

In: the cue times (seconds, non-decreasing) and values (floats) of one track,
the function governing each segment with its evaluated arguments, and a time.
Out: a float. `interpolate` finds the segment by bisection and asks that
segment's `Interpolation` for the value; before the first cue the value is
the first cue's, after the last the last cue's, and at a cue time it is that
cue's value exactly. Equal consecutive cue times are a jump: at that time the
later cue's value holds.

Each shipped function is a small class whose docstring is its user
documentation; `SHIPPED` lists them for `Registry.default()`. A plug-in adds
one by subclassing `Interpolation` and registering the class.
"""

from __future__ import annotations

import math
from abc import ABC, abstractmethod
from bisect import bisect_right
from itertools import islice
from operator import le
from typing import ClassVar, Sequence

from ..errors import CharliEvaluationError
from ..types.base import REQUIRED, Param
from ..types.builtins import float_key, gradient_noise

__all__ = ["Interpolation", "interpolate", "SHIPPED", "Linear", "Step", "Ease", "EaseIn", "EaseOut",
           "Spline", "TCB", "Bezier", "Noise"]


class Interpolation(ABC):
    """An interpolation function: how a track moves between two cues.

    `segment` gets every cue (cubic functions look at the neighbours) and the
    index i of the segment's first cue, with times[i] < t < times[i+1]; `args`
    are this function's evaluated arguments with defaults filled in. The
    docstring, `thesis` and `example` make its entry in the language reference
    (as for `charli.types.base.SceneType`).
    """

    category: ClassVar[str] = "interpolation"
    name: ClassVar[str] = ""
    params: ClassVar[tuple[Param, ...]] = ()
    thesis: ClassVar[str] = ""
    example: ClassVar[str] = ""

    @abstractmethod
    def segment(self, times: Sequence[float], values: Sequence[float], i: int, t: float,
                args: tuple) -> float:
        """The value at time t, times[i] <= t <= times[i+1]."""

    @classmethod
    def doc(cls) -> str:
        return (cls.__doc__ or "").strip()

    @classmethod
    def complete(cls, args: tuple = ()) -> tuple:
        """`args` with the defaults of the parameters not given appended (as floats), checked."""
        missing = cls.params[len(args):]
        if any(p.default is REQUIRED for p in missing):
            names = ", ".join(p.name for p in cls.params)
            raise CharliEvaluationError(f"`{cls.name}` needs its arguments ({names})")
        full = tuple(args) + tuple(float(p.default) for p in missing)
        cls.check(full)
        return full

    @classmethod
    def check(cls, args: tuple) -> None:
        """Raise a `CharliEvaluationError` for arguments the function cannot work with (when they are
        made: at load for constant ones, so the error is found before any frame needs it)."""

    def __repr__(self) -> str:
        return f"<interpolation {self.name}>"


def _first_decrease(times: Sequence[float]) -> CharliEvaluationError:
    for k in range(1, len(times)):
        a, b = times[k - 1], times[k]
        if a != a or b != b:
            bad = k if a == a else k - 1
            return CharliEvaluationError(f"cue time is not a number (cue {bad + 1})")
        if b < a:
            return CharliEvaluationError(f"cue times must not decrease: cue {k + 1} at {b:g} sec "
                                         f"comes after cue {k} at {a:g} sec")
    return CharliEvaluationError("cue times must not decrease")


def check_times(times: Sequence[float]) -> None:
    """Raise unless the cue times are numbers that never decrease."""
    if not times:
        raise CharliEvaluationError("a track needs at least one cue")
    if len(times) > 1 and not all(map(le, times, islice(times, 1, None))):  # also catches NaN times
        raise _first_decrease(times)


def interpolate(times: Sequence[float], values: Sequence[float],
                fns: Sequence[tuple[Interpolation, tuple]], t: float, checked: bool = True) -> float:
    """The track's value at time t; fns[j] = (function, args) governs the segment ending at cue j+1.

    `checked=False` skips the O(n) check of the times, for callers that ran
    `check_times` once on cue times that cannot change (a baked capture's).
    """
    n = len(times)
    if checked:
        check_times(times)
    if t < times[0]:
        return float(values[0])
    if t >= times[n - 1]:
        return float(values[n - 1])
    if t != t:
        return t
    i = bisect_right(times, t) - 1  # times[i] <= t < times[i+1], the last of equal times
    if t == times[i]:
        return float(values[i])
    fn, args = fns[i]
    return float(fn.segment(times, values, i, t, args))


# -- the linear family -----------------------------------------------------------------------
def _blend(times: Sequence[float], values: Sequence[float], i: int, s: float) -> float:
    a = values[i]
    return a + (values[i + 1] - a) * s


def _u(times: Sequence[float], i: int, t: float) -> float:
    t0 = times[i]
    return (t - t0) / (times[i + 1] - t0)


class Linear(Interpolation):
    """linear: constant speed from one cue's value to the next."""

    name = "linear"
    thesis = "§4.2"
    example = "cube(1) translatex({ 0 at 0 sec linear 4 at 2 sec });"

    def segment(self, times, values, i, t, args):
        return _blend(times, values, i, _u(times, i, t))


class Step(Interpolation):
    """step: hold the previous cue's value, then jump to the next cue's value at its time."""

    name = "step"
    thesis = "§4.2"
    example = "cube(1) translatey({ 0 at 0 sec step 1 at 1 sec step 2 at 2 sec });"

    def segment(self, times, values, i, t, args):
        return values[i]


class Ease(Interpolation):
    """ease: slow in and slow out; starts and arrives at rest.

    The smoothstep 3u² − 2u³ of the segment's fraction u: a cubic with zero
    speed at both cues and 1.5 times the linear speed halfway.
    """

    name = "ease"
    thesis = "§4.2"
    example = "cube(1) rotatey({ 0 at 0 sec ease 90 at 2 sec });"

    def segment(self, times, values, i, t, args):
        u = _u(times, i, t)
        return _blend(times, values, i, u * u * (3.0 - 2.0 * u))


class EaseIn(Interpolation):
    """easein: starts at rest and accelerates (as CSS ease-in), arriving at linear speed.

    The cubic 2u² − u³: zero speed at the first cue, the segment's average
    speed at the second, so it runs on smoothly into a `linear` segment of the
    same slope.
    """

    name = "easein"
    thesis = "§4.2"
    example = "sphere(0.5) translatey({ 3 at 0 sec easein 0 at 1 sec });"

    def segment(self, times, values, i, t, args):
        u = _u(times, i, t)
        return _blend(times, values, i, u * u * (2.0 - u))


class EaseOut(Interpolation):
    """easeout: leaves at linear speed and decelerates to rest at the cue (as CSS ease-out).

    The cubic u + u² − u³, the mirror image of `easein`.
    """

    name = "easeout"
    thesis = "§4.2"
    example = "sphere(0.5) translatey({ 0 at 0 sec easeout 3 at 1 sec });"

    def segment(self, times, values, i, t, args):
        u = _u(times, i, t)
        return _blend(times, values, i, u * (1.0 + u * (1.0 - u)))


# -- cubic Hermite: tcb and spline -----------------------------------------------------------
def _tcb(times: Sequence[float], values: Sequence[float], i: int, t: float,
         tension: float, continuity: float, bias: float) -> float:
    """A Kochanek–Bartels segment, tangents scaled for uneven cue spacing (KB 1984 §4).

    At the first and last cue, and at a jump (equal cue times), the missing
    neighbour is taken to be the end key itself, one segment length away.
    """
    t0, t1 = times[i], times[i + 1]
    h = t1 - t0
    p0, p1 = values[i], values[i + 1]
    d = p1 - p0
    if i > 0 and times[i - 1] < t0:
        hp, dp = t0 - times[i - 1], p0 - values[i - 1]
    else:
        hp, dp = h, 0.0
    if i + 2 < len(times) and times[i + 2] > t1:
        hn, dn = times[i + 2] - t1, values[i + 2] - p1
    else:
        hn, dn = h, 0.0
    a = 0.5 * (1.0 - tension)
    bp, bm = 1.0 + bias, 1.0 - bias
    cp, cm = 1.0 + continuity, 1.0 - continuity
    # outgoing tangent at cue i and incoming tangent at cue i+1, in units of the segment
    m0 = a * (bp * cp * dp + bm * cm * d) * (2.0 * h / (hp + h))
    m1 = a * (bp * cm * d + bm * cp * dn) * (2.0 * h / (h + hn))
    u = (t - t0) / h
    u2 = u * u
    u3 = u2 * u
    return p0 + d * (3.0 * u2 - 2.0 * u3) + m0 * (u3 - 2.0 * u2 + u) + m1 * (u3 - u2)


class TCB(Interpolation):
    """tcb(tension, continuity, bias): Kochanek–Bartels spline through the cues.

    Each parameter is in [-1, 1] and 0 by default. tension > 0 tightens the
    curve at the cues (1 stops it there), < 0 rounds it out; continuity ≠ 0
    puts a corner at the cues; bias > 0 overshoots past a cue in the direction
    of the previous segment, < 0 anticipates the next. `tcb(0, 0, 0)` is
    `spline`. Tangents are scaled by the lengths of the neighbouring intervals
    so the speed is continuous across a cue for unevenly spaced cues (with
    continuity 0). The first and last cue, and both sides of a jump, act as if
    the end key were repeated: the curve leaves or arrives with half the
    segment's average speed (times (1 − tension)).
    """

    name = "tcb"
    thesis = "§4.2"
    example = "cube(1) translatex({ 0 at 0 sec tcb(0.5, 0, 0) 2 at 1 sec tcb(0.5, 0, 0) 1 at 2 sec });"
    params = (Param("tension", default=0.0, low=-1.0, high=1.0),
              Param("continuity", default=0.0, low=-1.0, high=1.0),
              Param("bias", default=0.0, low=-1.0, high=1.0))

    def segment(self, times, values, i, t, args):
        tension, continuity, bias = args
        return _tcb(times, values, i, t, tension, continuity, bias)


class Spline(Interpolation):
    """spline: a smooth Catmull–Rom curve through the cues.

    At each cue the speed is the slope from the previous cue to the next, so
    the motion is smooth (C1) across cues however unevenly they are spaced; it
    may overshoot between cues. At the first and last cue the curve leaves or
    arrives with half the segment's average speed. Same as `tcb(0, 0, 0)`.
    """

    name = "spline"
    thesis = "§4.2"
    example = "cube(1) translatex({ 0 at 0 sec spline 2 at 1 sec spline 1 at 2 sec spline 3 at frame 72 });"

    def segment(self, times, values, i, t, args):
        return _tcb(times, values, i, t, 0.0, 0.0, 0.0)


# -- bezier ----------------------------------------------------------------------------------
def bezier_timing(u: float, x1: float, y1: float, x2: float, y2: float) -> float:
    """The CSS cubic-bezier(x1, y1, x2, y2) curve at time fraction u: solve x(s) = u, return y(s)."""
    cx = 3.0 * x1
    bx = 3.0 * (x2 - x1) - cx
    ax = 1.0 - cx - bx
    s = u
    for _ in range(8):  # Newton: quadratic convergence from s = u on well-behaved curves
        err = ((ax * s + bx) * s + cx) * s - u
        if -1e-12 < err < 1e-12:
            break
        slope = (3.0 * ax * s + 2.0 * bx) * s + cx
        if -1e-9 < slope < 1e-9:
            s = -1.0
            break
        s -= err / slope
    else:
        s = -1.0
    if not 0.0 <= s <= 1.0:  # x(s) is monotone on [0, 1] for x1, x2 in [0, 1]: bisect
        lo, hi = 0.0, 1.0
        s = u
        for _ in range(60):
            x = ((ax * s + bx) * s + cx) * s
            if x < u:
                lo = s
            else:
                hi = s
            s = 0.5 * (lo + hi)
    cy = 3.0 * y1
    by = 3.0 * (y2 - y1) - cy
    ay = 1.0 - cy - by
    return ((ay * s + by) * s + cy) * s


class Bezier(Interpolation):
    """bezier(x1, y1, x2, y2): a timing curve as CSS cubic-bezier().

    The cubic Bézier from (0, 0) to (1, 1) with control points (x1, y1) and
    (x2, y2) maps the fraction of the segment's time (x) to the fraction of
    the way from one value to the next (y). x1 and x2 are in [0, 1]; y1 and y2
    may go outside to overshoot. The defaults (0.25, 0.1, 0.25, 1) are CSS
    `ease`; bezier(0, 0, 1, 1) is linear.
    """

    name = "bezier"
    thesis = "§4.2"
    example = "cube(1) translatex({ 0 at 0 sec bezier(0.42, 0, 0.58, 1) 4 at 2 sec });"
    params = (Param("x1", default=0.25, low=0.0, high=1.0), Param("y1", default=0.1),
              Param("x2", default=0.25, low=0.0, high=1.0), Param("y2", default=1.0))

    @classmethod
    def check(cls, args: tuple) -> None:
        x1, _, x2, _ = args
        if not (0.0 <= x1 <= 1.0 and 0.0 <= x2 <= 1.0):
            raise CharliEvaluationError(f"bezier: x1 and x2 must be in [0, 1] (got {x1:g} and {x2:g})")

    def segment(self, times, values, i, t, args):
        x1, y1, x2, y2 = args
        self.check(args)
        return _blend(times, values, i, bezier_timing(_u(times, i, t), x1, y1, x2, y2))


# -- noise -----------------------------------------------------------------------------------
class Noise(Interpolation):
    """noise(amplitude, hz, seed): linear, plus jerks and limps.

    Adds smooth gradient noise of at most `amplitude` (either way) to a linear
    segment. The noise is zero at a whole number of evenly spaced instants in
    the segment, about `hz` per second (default 1; at least one per segment,
    none if hz is 0), the cue times among them, so the track still passes
    through every cue. It depends only on `seed` (default 0) and the segment's
    position in the track, so every run and every frame agree; give tracks
    different seeds to make them move independently.
    """

    name = "noise"
    thesis = "§4.2"
    example = "cube(1) translatey({ 0 at 0 sec noise(0.2, 4) 0 at 3 sec });"
    params = (Param("amplitude", unit="value units"), Param("hz", default=1.0, low=0.0, unit="per second"), Param("seed", default=0.0))

    def segment(self, times, values, i, t, args):
        amplitude, hz, seed = args
        t0 = times[i]
        h = times[i + 1] - t0
        u = (t - t0) / h
        base = _blend(times, values, i, u)
        if amplitude == 0.0 or not hz > 0.0:
            return base
        cells = max(1, round(hz * h)) if math.isfinite(hz * h) else 1
        return base + amplitude * gradient_noise(u * cells, float_key(seed), i)


SHIPPED: tuple[type[Interpolation], ...] = (Linear, Step, Ease, EaseIn, EaseOut, Spline, TCB, Bezier, Noise)
