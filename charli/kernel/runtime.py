"""The run time of compiled expressions: the helpers generated code calls (`Runtime`, which
knows the source and places the errors it raises), and the values it handles beside numbers,
points and strings (`ModelRef`, a model as a value; `Lazy`, a lazy builtin's arguments).

`charli.kernel.codegen` writes the calls; a traversal makes one `Runtime` per loaded script.
"""

from __future__ import annotations

import math
from typing import Any, Callable

from ..errors import MATH_ERRORS, CharliEvaluationError, Source, math_reason
from ..motion.interpolation import interpolate


class ModelRef:
    """A model as a value at run time: which node, its static link, and its evaluated arguments."""

    __slots__ = ("node", "static", "args")

    def __init__(self, node: int, static: list, args: tuple) -> None:
        self.node = node
        self.static = static
        self.args = args

    def __repr__(self) -> str:
        return f"<model #{self.node}{self.args!r}>"


def kind_name(v: Any) -> str:
    """What a value is, with its article ("a number", "a point"), for an error's message."""
    if type(v) is float:
        return "a number"
    if type(v) is tuple:
        return "a point"
    if type(v) is str:
        return "a string"
    if type(v) is ModelRef:
        return "a model"
    return type(v).__name__


class Runtime:
    """The helpers generated code calls; they know the source, to place their errors."""

    def __init__(self, source: Source) -> None:
        self.source = source

    def fail(self, message: str, start: int, end: int):
        raise CharliEvaluationError(message, self.source, start, end)

    @staticmethod
    def undefined(exc: Exception):
        """What a compiled function raises when Python's arithmetic failed in it: an error without a
        position, for the statement evaluating the function to place."""
        raise CharliEvaluationError(f"this value cannot be computed ({math_reason(exc)})") from None

    def remainder(self, a: float, b: float, start: int, end: int) -> float:
        """`a % b` for a constant `b` that is not zero: only an infinite `a` has no remainder."""
        if a - a != 0.0 and a == a:
            self.fail(f"the remainder of {a:g} cannot be computed", start, end)
        return math.fmod(a, b)

    def num(self, v, start, end) -> float:
        if type(v) is float:
            return v
        self.fail(f"expected a number here, got {kind_name(v)}", start, end)

    def truth(self, v, start, end) -> bool:
        if type(v) is float:
            return v != 0.0
        self.fail(f"a condition must be a number, got {kind_name(v)}", start, end)

    def arith(self, op: str, a, b, start, end):
        ta, tb = type(a), type(b)
        if ta is float and tb is float:
            if op == "+":
                return a + b
            if op == "-":
                return a - b
            if op == "*":
                return a * b
            if op == "/":
                if b == 0.0:
                    self.fail("division by zero", start, end)
                return a / b
            if op == "%":
                if b == 0.0:
                    self.fail("remainder of division by zero", start, end)
                if a - a != 0.0:  # (math.fmod refuses an infinite dividend; NaN propagates)
                    self.fail(f"the remainder of {a:g} cannot be computed", start, end)
                return math.fmod(a, b)
            if op == "^":
                try:
                    r = a ** b
                except (OverflowError, ZeroDivisionError):
                    self.fail(f"{a:g} ^ {b:g} cannot be computed", start, end)
                if type(r) is not float:
                    self.fail(f"{a:g} ^ {b:g} is not a real number", start, end)
                return r
        if ta is tuple and tb is tuple and op in "+-":
            return tuple(x + y for x, y in zip(a, b)) if op == "+" else tuple(x - y for x, y in zip(a, b))
        if ta is tuple and tb is float and op in "*/":
            if op == "/" and b == 0.0:
                self.fail("division by zero", start, end)
            return tuple(x * b for x in a) if op == "*" else tuple(x / b for x in a)
        if ta is float and tb is tuple and op == "*":
            return tuple(a * y for y in b)
        self.fail(f"cannot compute {kind_name(a)} {op} {kind_name(b)}", start, end)

    def add(self, a, b, start, end):
        """`a + b` where the kinds are not known when compiling (a parameter): numbers first."""
        if type(a) is float and type(b) is float:
            return a + b
        return self.arith("+", a, b, start, end)

    def sub(self, a, b, start, end):
        if type(a) is float and type(b) is float:
            return a - b
        return self.arith("-", a, b, start, end)

    def mul(self, a, b, start, end):
        if type(a) is float and type(b) is float:
            return a * b
        return self.arith("*", a, b, start, end)

    def compare(self, op: str, a, b, start, end) -> float:
        if op in ("=", "neq"):
            if type(a) is not type(b) or type(a) is ModelRef:
                self.fail(f"cannot compare {kind_name(a)} with {kind_name(b)}", start, end)
            return 1.0 if (a == b) == (op == "=") else 0.0
        if type(a) is float and type(b) is float:
            if op == "<":
                return 1.0 if a < b else 0.0
            if op == ">":
                return 1.0 if a > b else 0.0
            if op == "leq":
                return 1.0 if a <= b else 0.0
            return 1.0 if a >= b else 0.0
        self.fail(f"cannot order {kind_name(a)} and {kind_name(b)}", start, end)

    def neg(self, v, start, end):
        if type(v) is float:
            return -v
        if type(v) is tuple:
            return tuple(-x for x in v)
        self.fail(f"cannot negate {kind_name(v)}", start, end)

    def builtin(self, fn: Callable, name: str, start: int, end: int, lazy: bool = False) -> Callable:
        """`fn` with its errors placed at the call's span, and its arguments checked to be numbers."""
        fail = self.fail
        if lazy:  # fn(first, values): values is a sequence evaluated only where it is indexed
            def call_lazy(first, thunks, F, C):
                if type(first) is not float:
                    fail(f"`{name}` takes numbers, not {kind_name(first)}", start, end)
                try:
                    return fn(first, Lazy(thunks, F, C, self, name, start, end))
                except CharliEvaluationError as err:
                    raise err.placed(self.source, start, end) from None
                except MATH_ERRORS as exc:
                    fail(f"`{name}` cannot be computed here ({math_reason(exc)})", start, end)
            return call_lazy

        def call(*args):
            for a in args:
                if type(a) is not float:
                    fail(f"`{name}` takes numbers, not {kind_name(a)}", start, end)
            try:
                return fn(*args)
            except CharliEvaluationError as err:
                raise err.located(self.source, start, end) from None
            except MATH_ERRORS as exc:  # (a plug-in's builtin outside its domain)
                fail(f"`{name}` of {', '.join(f'{a:g}' for a in args)} cannot be computed "
                     f"({math_reason(exc)})", start, end)
        return call

    def complete(self, fn, args: tuple, start: int, end: int) -> tuple:
        """An interpolation function's evaluated arguments, defaults added and checked; an error
        placed at the function as written."""
        for a in args:
            if type(a) is not float:
                self.fail(f"`{fn.name}` takes numbers, not {kind_name(a)}", start, end)
            if a - a != 0.0:
                self.fail(f"an argument of `{fn.name}` is not finite: {a!r}", start, end)
        try:
            return fn.complete(args)
        except CharliEvaluationError as err:
            raise err.located(self.source, start, end) from None
        except MATH_ERRORS as exc:
            self.fail(f"the arguments of `{fn.name}` cannot be taken ({math_reason(exc)})", start, end)

    def channel(self, channels, name: str, channel: str, start: int, end: int) -> float:
        """The value a controller wrote into a channel, for the instant being realised."""
        try:
            return channels[name][channel]
        except KeyError:
            self.fail(f"controller `{name}` has written no value to `{channel}` yet", start, end)

    def channel_at(self, channels, name: str, channel: str, i, start: int, end: int) -> float:
        """Element `i` (from 1) of an indexed channel."""
        try:
            seq = channels[name][channel]
        except KeyError:
            self.fail(f"controller `{name}` has written no value to `{channel}` yet", start, end)
        if type(i) is float and i.is_integer() and 1 <= i <= len(seq):
            return seq[int(i) - 1]
        if type(i) is not float:
            self.fail(f"an index must be a number, got {kind_name(i)}", start, end)
        self.fail(f"index {i:g} is outside `{name}.{channel}`, which holds {len(seq)} value"
                  f"{'' if len(seq) == 1 else 's'} (counted from 1)", start, end)

    def track(self, times, values, fns, t, start, end):
        """Interpolate a track whose cues are evaluated: numbers, or points component by component."""
        try:
            if values and type(values[0]) is tuple:
                if any(type(v) is not tuple for v in values):
                    self.fail("the cues of an interpolation must all be numbers or all be points", start, end)
                return tuple(interpolate(times, [v[k] for v in values], fns, t) for k in range(3))
            for v in values:
                if type(v) is not float:
                    self.fail(f"a cue's value must be a number or a point, got {kind_name(v)}", start, end)
            for x in times:
                if type(x) is not float:
                    self.fail(f"a cue's time must be a number, got {kind_name(x)}", start, end)
            return interpolate(times, values, fns, t)
        except CharliEvaluationError as err:
            raise err.placed(self.source, start, end) from None
        except MATH_ERRORS as exc:  # (an interpolation function outside its domain)
            self.fail(f"this interpolation cannot be computed at {t:g} s ({math_reason(exc)})",
                      start, end)


class Lazy:
    """The arguments of a lazy builtin after the first: each evaluated when indexed."""

    __slots__ = ("thunks", "F", "C", "rt", "name", "start", "end")

    def __init__(self, thunks, F, C, rt, name, start, end) -> None:
        self.thunks, self.F, self.C = thunks, F, C
        self.rt, self.name, self.start, self.end = rt, name, start, end

    def __len__(self) -> int:
        return len(self.thunks)

    def __getitem__(self, i: int) -> float:
        v = self.thunks[i](self.F, self.C)
        if type(v) is not float:
            self.rt.fail(f"`{self.name}` takes numbers, not {kind_name(v)}", self.start, self.end)
        return v
