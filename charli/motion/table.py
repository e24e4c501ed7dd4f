"""Constant tracks as arrays: a track's evaluated cues in, its value at a time out.

A `{ v at t fn v at t ... }` whose cue times, values and function arguments
are all constants (a baked capture holds thousands of such cues) is evaluated
once, at load, into a `CueTable`: the cue times and values as lists of floats
and one (function, arguments) pair per segment. Its value at a time is found
by binary search and that segment's formula, with no code generated per cue.

The values are exactly those of `charli.motion.interpolation.interpolate` on
the same cues (a property test holds the two together): the same order of
operations, the linear and step segments inlined, every other function asked
through its `segment` as `interpolate` asks it. The search is `bisect` on a
list rather than `numpy.searchsorted`: for one time at a call, bisect is the
faster of the two (bench/parse.py measures both), and segment functions,
plug-ins' included, index plain lists of floats.
"""

from __future__ import annotations

from bisect import bisect_right
from typing import Sequence

from ..errors import MATH_ERRORS, CharliEvaluationError, math_reason
from .interpolation import Interpolation, Linear, Step, check_times

__all__ = ["CueTable", "segments"]


def segments(fns: Sequence[tuple[Interpolation, tuple]]) -> list[tuple[Interpolation, tuple]]:
    """The (function, arguments) of each segment, equal pairs shared (a baked track repeats one)."""
    if fns and all(pair is fns[0] for pair in fns):
        return list(fns)
    shared: dict = {}
    out = []
    for fn, args in fns:
        key = (id(fn), args)
        pair = shared.get(key)
        if pair is None:
            pair = shared[key] = (fn, args)
        out.append(pair)
    return out


class CueTable:
    """A track with constant cues: `at(t)` is its value at time t (seconds).

    `times` must not decrease (checked when it is made); `fns[i]` governs the
    segment from cue i to cue i + 1.
    """

    __slots__ = ("times", "values", "fns", "t_first", "t_last", "v_first", "v_last")

    def __init__(self, times: Sequence[float], values: Sequence[float],
                 fns: Sequence[tuple[Interpolation, tuple]]) -> None:
        times = [float(x) for x in times]
        check_times(times)
        if len(values) != len(times) or len(fns) < len(times) - 1:
            raise ValueError("a cue table needs a value per cue and a function per segment")
        self.times = times
        self.values = [float(v) for v in values]
        self.fns = segments(fns)
        self.t_first, self.t_last = times[0], times[-1]
        self.v_first, self.v_last = self.values[0], self.values[-1]

    def __len__(self) -> int:
        return len(self.times)

    def __repr__(self) -> str:
        return f"<cue table of {len(self.times)} cues, {self.t_first:g} to {self.t_last:g} sec>"

    def at(self, t: float) -> float:
        """The value at time t: the first cue's before it, the last's from it on, a cue's at its time."""
        if t < self.t_first:
            return self.v_first
        if t >= self.t_last:
            return self.v_last
        if t != t:
            return t
        times = self.times
        i = bisect_right(times, t) - 1  # times[i] <= t < times[i+1], the last of equal times
        t0 = times[i]
        values = self.values
        if t == t0:
            return values[i]
        fn, args = self.fns[i]
        cls = fn.__class__
        if cls is Linear:  # (Linear.segment inlined, in its order of operations)
            a = values[i]
            return a + (values[i + 1] - a) * ((t - t0) / (times[i + 1] - t0))
        if cls is Step:
            return values[i]
        return float(fn.segment(times, values, i, t, args))

    def thunk(self, F, C) -> float:
        """`at` in the form of a compiled expression, `f(F, C)`: the value at the context's time (an
        error of Python's arithmetic in a segment function is a `CharliEvaluationError` there, for the
        statement to place, as compiled expressions raise it)."""
        try:
            return self.at(C.time)
        except MATH_ERRORS as exc:
            raise CharliEvaluationError(f"this track cannot be computed at {C.time:g} s "
                                        f"({math_reason(exc)})") from None
