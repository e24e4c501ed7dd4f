"""Vectorised expressions: an expression and the loop variables it reads in, one evaluation over many iterations out.

In: a statement's argument expressions, compiled by `ExprCompiler`, and the
slots of the body's `env` bindings they read (its loop variables: `lanes`).
Out: `f(F, C, L0, L1, ...)` returning each argument for every iteration at
once — a float where the argument does not read a lane, else an (n,) array
— with `Lk` the array of lane k's values in the iterations evaluated. A patch
of `rotatey(time * 90 * (i % 10 = 5 & j % 10 = 5))` over a 100 × 100 loop
then costs a few NumPy operations instead of 10,000 evaluations.

Only what NumPy computes to the same bit as the scalar code is vectorised:
numbers, `+ - * / %`, comparisons, `& | !`, unary minus, `floor`, `ceil`
and `abs`; a part that reads no lane (`time * 90`, an interpolation) is the
scalar code itself. Anything else (a builtin such as `sin`, an interpolation
whose cues read a loop variable, a point) is not vectorised: `vectorise`
returns None and the caller evaluates iteration by iteration. Where the
scalar code would fail (a division by zero), `Unvectorised` is raised and
the caller evaluates again the exact way, which reports the error as a fresh
traversal does.
"""

from __future__ import annotations

from typing import Callable

import numpy as np

from ..scene.expr import Binary, Number, Unary, walk_expr
from ..scene import description as D
from ..scene import expr as E
from ..types.builtins import SHIPPED

MAX_NODES = 200
"""Expressions larger than this are evaluated iteration by iteration (and a walk of them stays shallow)."""


class Unvectorised(Exception):
    """The vectorised evaluation met what the scalar code reports as an error: evaluate it that way."""


def _div(a, b):
    if np.any(b == 0.0):
        raise Unvectorised
    return a / b


def _mod(a, b):
    if np.any(b == 0.0):
        raise Unvectorised
    return np.fmod(a, b)


def _floor(x):
    return np.floor(x) + 0.0  # (the scalar floor of -0.5 < x <= -0.0 is 0.0, not -0.0)


def _ceil(x):
    return np.ceil(x) + 0.0


HELPERS = {"_v_div": _div, "_v_mod": _mod, "_v_floor": _floor, "_v_ceil": _ceil, "_v_abs": np.abs}

_COMPARE = {"<": "<", ">": ">", "leq": "<=", "geq": ">=", "=": "==", "neq": "!="}


def _shipped_builtins() -> dict:
    names = {"floor": "_v_floor", "ceil": "_v_ceil", "abs": "_v_abs"}
    return {b.fn: names[b.name] for b in SHIPPED if b.name in names}


class _Compiler:
    def __init__(self, ec, node: D.Node, lanes: tuple) -> None:
        self.ec = ec
        self.node = node
        self.lanes = {slot: f"L{k}" for k, slot in enumerate(lanes)}
        self.builtins = _shipped_builtins()
        self.nodes = 0
        self.memo: dict[int, bool] = {}

    def reads_lane(self, e) -> bool:
        """Whether the expression reads a lane (remembered for each node walked)."""
        hit = self.memo.get(id(e))
        if hit is None:
            hit = False
            for sub in walk_expr(e):
                if type(sub) is E.VarRef and self.lane_of(sub) is not None:
                    hit = True
                    break
            self.memo[id(e)] = hit
        return hit

    def count(self, e) -> None:
        for _ in walk_expr(e):
            self.nodes += 1
            if self.nodes > MAX_NODES:
                raise _Refused

    def lane_of(self, ref: E.VarRef) -> str | None:
        a = self.ec.analysis
        if a.owner.get(ref.binding) is not self.node:
            return None
        return self.lanes.get(a.slot[ref.binding])

    def top(self, e) -> str:
        """Source of one argument: the scalar code when it reads no lane, else NumPy code."""
        self.count(e)
        if not self.reads_lane(e):
            return self.ec.src(e, self.node)[0]
        return self.src(e)

    def src(self, e) -> str:
        """NumPy source of an expression that reads a lane (its value is an array of numbers)."""
        t = type(e)
        if t is Number:
            return repr(float(e.value))
        if t is E.VarRef:
            lane = self.lane_of(e)
            if lane is not None:
                return lane
            s, kind = self.ec.src(e, self.node)
            if kind != "number":
                raise _Refused
            return s
        if not self.reads_lane(e):  # (time, an interpolation of constants, ...): the scalar code
            s, kind = self.ec.src(e, self.node)
            if kind != "number":
                raise _Refused
            return s
        if t is Unary:
            x = self.src(e.operand)
            return f"(-{x})" if e.op == "-" else f"(({x}) == 0.0) * 1.0"
        if t is Binary:
            a, b, op = self.src(e.left), self.src(e.right), e.op
            if op in ("+", "-", "*"):
                return f"({a} {op} {b})"
            if op == "/":
                return f"_v_div({a}, {b})"
            if op == "%":
                return f"_v_mod({a}, {b})"
            if op in _COMPARE:
                return f"(({a}) {_COMPARE[op]} ({b})) * 1.0"
            if op == "&":
                return f"((({a}) != 0.0) & (({b}) != 0.0)) * 1.0"
            if op == "|":
                return f"((({a}) != 0.0) | (({b}) != 0.0)) * 1.0"
            raise _Refused  # ^: NumPy's power is not the scalar one to the bit
        if t is E.BuiltinCall and not e.builtin.lazy:
            name = self.builtins.get(e.builtin.fn)
            if name is None or len(e.args) != 1:
                raise _Refused
            return f"{name}({self.src(e.args[0])})"
        raise _Refused


class _Refused(Exception):
    """This expression is not vectorised."""


def vectorise(ec, exprs: list, node: D.Node, lanes: tuple) -> Callable | None:
    """f(F, C, *lane arrays) -> the tuple of the expressions' values over the iterations, or None
    when one of them cannot be vectorised."""
    if not lanes:
        return None
    c = _Compiler(ec, node, lanes)
    try:
        parts = [c.top(e) for e in exprs]
    except _Refused:
        return None
    for name, fn in HELPERS.items():
        ec.ns.setdefault(name, fn)
    params = "".join(f", {name}" for name in c.lanes.values())
    return ec.compiled(f"({''.join(p + ', ' for p in parts)})", "F, C" + params)
