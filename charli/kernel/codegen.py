"""Expression compiler: description expressions in, Python functions `f(F, C)` out.

An expression tree becomes Python source text, compiled once, so evaluating
a parameter during traversal runs as Python bytecode instead of walking a
tree. `F` is the current activation record (`[static link, slot 1, ...]`);
`C` is the traversal context (`time`, `frame`, `counters`). A variable of an
enclosing definition is `F[0][0][k]`: its distance in static links is known
at load time. Constant subexpressions are folded when they are compiled.

Operations that can fail at run time (division by zero, a point where a
number belongs, a builtin outside its domain) call helpers that raise a
`CharliEvaluationError` at the span of the expression that failed (`charli.kernel.runtime`). Whatever
else Python's arithmetic raises inside a compiled function (`MATH_ERRORS`:
what a plug-in's function raises, or an operation compiled inline) becomes a
`CharliEvaluationError` without a position, which the statement evaluating
the function places at its argument or at itself (`CharliError.placed`):
compiled code holds no spans of its own where it needs none, so that
expressions written alike share one function.

An expression nested deeper than `DEEP` (a 100,000-term sum is a left-deep
chain of that many operators) is compiled without recursion limits: walked
with an explicit stack and written as a function of assignments, each
computing a stretch of at most `DEEP` levels into a temporary, in the order
a shallow expression evaluates its parts (`deep_function`). Python itself
refuses expressions nested a few hundred deep.

Python's `compile` of a function's source costs about as much as parsing the
statement it came from, and a script has many expressions that a traversal
never evaluates (the branch not taken, a model never instanced), so a
function is compiled when it is first called (`lazy`): until then it is a
function whose first call compiles its source and takes the compiled code as its own.
"""

from __future__ import annotations

import math
from dataclasses import replace
from functools import lru_cache
from types import FunctionType
from typing import Any, Callable

import numpy as np

from ..errors import MATH_ERRORS, CharliEvaluationError
from ..scene.expr import (Binary, ControllerTrack, Cue, InterpFn, InterpolatorTrack, Number, Point, Pseudo, String,
                          Track, Unary, ValuatorTrack, is_literal, walk_expr)
from ..motion.interpolation import check_times, interpolate
from ..motion.table import CueTable
from ..scene import description as D
from ..scene import expr as E
from ..types.builtins import SHIPPED
from .runtime import ModelRef, Runtime, kind_name


DEEP = 24
"""Expressions nested deeper than this are compiled by `ExprCompiler.deep_function`: at most this
many levels go into one Python expression (a few Python levels each), far below what Python's
parser and compiler take."""


class Hoisted:
    """Stands, while a deep expression is compiled, for a part already compiled: its source text
    (a temporary, or an expression at most `DEEP` levels deep), its kind, how deep it is, and
    whether evaluating it can neither fail nor depend on when it is done (`pure`: a temporary,
    a number, a variable)."""

    __slots__ = ("src", "kind", "depth", "pure", "start", "end")

    def __init__(self, src: str, kind: str | None, depth: int, pure: bool, start: int, end: int) -> None:
        self.src, self.kind, self.depth, self.pure = src, kind, depth, pure
        self.start, self.end = start, end


_PURE = (Number, String, E.VarRef, Pseudo)
CHUNK = 64
"""Assignments a generated function holds at most: CPython compiles a long function with many
jumps in more than linear time, so a deep expression's assignments go into several."""


def _parts(e) -> list:
    """The sub-expressions `src` compiles within `e`'s own source, in the order they are evaluated.

    The right operand of `&` and `|` comes last: it is evaluated only when the left one does not
    decide (see `ExprCompiler.deep_function`); a lazy builtin's later arguments are compiled as
    functions of their own, so they are not parts."""
    t = type(e)
    if t is Binary:
        return [e.left, e.right]
    if t is Unary:
        return [e.operand]
    if t is Point:
        return [e.x, e.y, e.z]
    if t is E.BuiltinCall:
        return [e.args[0]] if e.builtin.lazy else list(e.args)
    if t is E.ModelValue:
        return list(e.args) if e.args and type(e.model) is not D.Parameter else []
    if t is ControllerTrack:
        return [] if e.index is None else [e.index]
    if isinstance(e, InterpolatorTrack):
        return [x for c in e.cues for x in (c.time, c.value)] + [a for f in e.fns for a in f.args]
    return []


def _rebuild(e, p: list):
    """A copy of `e` with its parts (`_parts`) replaced by `p`."""
    t = type(e)
    if t is Binary:
        return Binary(e.op, p[0], p[1], e.start, e.end)
    if t is Unary:
        return Unary(e.op, p[0], e.start, e.end)
    if t is Point:
        return Point(p[0], p[1], p[2], e.start, e.end)
    if t is E.BuiltinCall:
        return replace(e, args=[p[0], *e.args[1:]] if e.builtin.lazy else list(p))
    if t is E.ModelValue:
        return replace(e, args=list(p))
    if t is ControllerTrack:
        return replace(e, index=p[0])
    cues = [Cue(p[2 * k + 1], p[2 * k], c.unit, c.start, c.end) for k, c in enumerate(e.cues)]
    i, fns = 2 * len(e.cues), []
    for f in e.fns:
        fns.append(InterpFn(f.name, f.function, tuple(p[i:i + len(f.args)]), f.start, f.end))
        i += len(f.args)
    return replace(e, cues=cues, fns=fns)


def too_deep(e, limit: int | None = None) -> bool:
    """Whether an expression is nested more than `limit` (`DEEP`) levels deep (found without recursion)."""
    limit = DEEP if limit is None else limit
    t = type(e)
    if t is Number or t is String or t is E.VarRef:
        return False
    stack = [(e, 1)]
    while stack:
        x, d = stack.pop()
        if d > limit:
            return True
        for sub in _parts(x):
            stack.append((sub, d + 1))
    return False


_INLINE_ARITH = {"+", "-", "*"}
_ARITH_NAMES = {"+": "add", "-": "sub", "*": "mul"}


@lru_cache(maxsize=1)
def _total_builtins() -> frozenset:
    """The shipped builtins that take any numbers and never fail: `floor(i / 100)` calls them as they are."""
    return frozenset(b.fn for b in SHIPPED if b.name in ("floor", "ceil", "abs", "min", "max", "mix", "round"))


_COMPARE = {"<": "<", ">": ">", "leq": "<=", "geq": ">="}


def holds_spans(e) -> bool:
    """Whether the compiled code of an expression holds source offsets of its own (to place its errors):
    a plain value's holds none, nor does a constant track's (a cue table, checked at load), so moving
    their spans in the text (`Kernel.update_source`) needs no recompiling."""
    if is_literal(e):
        return False
    if type(e) is InterpolatorTrack:
        # a track of constant cues compiles to its cue table (`ExprCompiler.cue_table`: constant
        # expressions such as `100/24` evaluated at load), unless its values mix points and numbers
        constant = ExprCompiler.is_constant
        if e.plain:
            return False
        points = {type(c.value) is Point for c in e.cues}
        return not (len(points) == 1 and all(constant(c.value) and constant(c.time) for c in e.cues)
                    and all(constant(a) for f in e.fns for a in f.args))
    return True


def _first_call(*args, _src: str = "", _name: str = "", _me=None):
    """The code a `lazy` function starts with: compile the function's source, then run it."""
    return _compile_lazy(_me, _src, _name)(*args)


def _compile_lazy(fn: FunctionType, src: str, name: str) -> FunctionType:
    """Compile the source of a `lazy` function and give the function its code (once: every later
    call runs the compiled code itself, with nothing in between)."""
    scope: dict = {}
    exec(src, fn.__globals__, scope)  # noqa: S102 - compiled from our own tree
    fn.__code__ = scope[name].__code__
    fn.__kwdefaults__ = None
    compiled = fn.__globals__["_compiled"]
    compiled[0] += 1
    return fn


def lazy(src: str, ns: dict, name: str) -> FunctionType:
    """The function `name` that `src` defines, in the namespace `ns`, compiled when first called."""
    fn = FunctionType(_first_call.__code__, ns, name)
    fn.__kwdefaults__ = {"_src": src, "_name": name, "_me": fn}
    return fn


class ExprCompiler:
    """Compiles the expressions of one description; shares one namespace of constants and helpers."""

    def __init__(self, analysis, runtime: Runtime, registry, fps: float, node_index: dict) -> None:
        self.analysis = analysis
        self.rt = runtime
        self.fps = fps
        self.node_index = node_index
        self.ns: dict[str, Any] = {"_rt": runtime, "_ModelRef": ModelRef, "_trk": runtime.track,
                                   "_interp": interpolate, "_fmod": math.fmod,
                                   "_MATH": MATH_ERRORS, "_compile_lazy": _compile_lazy,
                                   "_compiled": [0]}  # (functions compiled so far: `compiles`)
        self.counter = 0
        self.names: dict = {}
        self.functions: dict[str, Callable] = {}
        self.tracks: dict[int, tuple] = {}  # id(track) -> (track, its CueTable or None)
        self.tables: dict[tuple, CueTable] = {}  # (times, values, functions) -> their table

    @property
    def compiles(self) -> int:
        """How many of its generated functions have been compiled (each when first called)."""
        return self.ns["_compiled"][0]

    def const(self, value: Any) -> str:
        """A name for a constant in the generated code; equal constants share one name."""
        try:
            key = (type(value), value)
            hash(key)
        except TypeError:
            key = ("id", id(value))
        name = self.names.get(key)
        if name is None:
            self.counter += 1
            name = self.names[key] = f"_k{self.counter}"
            self.ns[name] = value
        return name

    def compiled(self, body: str, params: str = "F, C") -> Callable:
        """The function `f(params)` returning the expression `body`, compiled once: scripts repeat
        the same expressions (a baked track, a field). Python's arithmetic failing in it raises a
        `CharliEvaluationError` (`Runtime.undefined`; the `try` costs nothing until then)."""
        src = f"def _f({params}):\n    try:\n        return {body}\n    except _MATH as e:\n        _rt.undefined(e)\n"
        fn = self.functions.get(src)
        if fn is None:
            fn = self.functions[src] = lazy(src, self.ns, "_f")
        return fn

    # ------------------------------------------------------------------ public
    def function(self, exprs: list, node: D.Node) -> Callable:
        """A function `f(F, C)` returning the tuple of the values of `exprs`."""
        if any(too_deep(e) for e in exprs):
            return self.deep_function(exprs, node, True)
        parts = [self.src(e, node)[0] for e in exprs]
        body = "(" + "".join(p + ", " for p in parts) + ")"
        return self.compiled(body)

    def scalar(self, e, node: D.Node) -> Callable:
        if type(e) is InterpolatorTrack:  # a constant track needs no code of its own
            table = self.cue_table(e, node)
            if type(table) is CueTable:
                return table.thunk
        if too_deep(e):
            return self.deep_function([e], node, False)
        return self.compiled(self.src(e, node)[0])

    @staticmethod
    def is_constant(e) -> bool:
        if is_literal(e):
            return True
        for sub in walk_expr(e):
            t = type(sub)
            if t is E.VarRef or t is Pseudo or t is E.ModelValue or t is Hoisted or isinstance(sub, Track):
                return False
        return True

    # ------------------------------------------------------------------ deep expressions
    def deep_function(self, exprs: list, node: D.Node, as_tuple: bool) -> Callable:
        """`function` (or `scalar`) for expressions nested deeper than `DEEP`: a function whose
        assignments compute the expression a stretch at a time, from the innermost out, into the
        temporaries `T[i]` (in functions of `CHUNK` assignments at most).

        Parts are evaluated in the order a shallow expression evaluates them: an
        inline part whose later sibling needs assignments of its own is assigned
        first; a deep right operand of `&` or `|` becomes a function of its own,
        called only when the left operand does not decide.
        """
        lines: list[str] = []
        results = []
        for e in exprs:
            h = self.hoist(e, node, lines)
            if len(exprs) > 1 and not h.pure:
                h = self.temp(h, lines)
            results.append(h.src)
        value = "(" + "".join(r + ", " for r in results) + ")" if as_tuple else results[0]
        calls = []
        for i in range(0, len(lines), CHUNK):
            body = "".join(f"    {line}\n" for line in lines[i:i + CHUNK])
            calls.append(f"    {self.const(self.define(f'def _deep(F, C, T):{chr(10)}{body}'))}(F, C, T)\n")
        inner = "".join("    " + c for c in calls)
        return self.define(f"def _deep(F, C):\n    T = [None] * {len(lines)}\n    try:\n{inner}"
                           f"        return {value}\n    except _MATH as e:\n        _rt.undefined(e)\n")

    def define(self, src: str) -> Callable:
        """The function `_deep` that `src` defines, compiled once."""
        fn = self.functions.get(src)
        if fn is None:
            fn = self.functions[src] = lazy(src, self.ns, "_deep")
        return fn

    @staticmethod
    def temp(h: Hoisted, lines: list[str], at: int | None = None) -> Hoisted:
        """A temporary assigned `h` (at the end of `lines`, or at `at`)."""
        name = f"T[{len(lines)}]"
        line = f"{name} = {h.src}"
        if at is None:
            lines.append(line)
        else:
            lines.insert(at, line)
        return Hoisted(name, h.kind, 1, True, h.start, h.end)

    def hoist(self, e, node: D.Node, lines: list[str]) -> Hoisted:
        """`e` as a deep function computes it, its assignments added to `lines`."""
        heights: dict[int, int] = {}  # id -> how many levels deep, for every node
        order = [e]                    # every node, parents before children
        parts = {}
        i = 0
        while i < len(order):
            x = order[i]
            if type(x) is Binary:
                order.append(x.left)
                order.append(x.right)
            else:
                sub = _parts(x)
                if sub:
                    parts[id(x)] = sub
                    order.extend(sub)
            i += 1
        get = heights.get
        for x in reversed(order):
            if type(x) is Binary:
                a, b = get(id(x.left), 1), get(id(x.right), 1)
                heights[id(x)] = 1 + (a if a > b else b)
            else:
                sub = parts.get(id(x))
                if sub:
                    heights[id(x)] = 1 + max(get(id(y), 1) for y in sub)
        del order

        def inline(x) -> Hoisted:
            src, kind = self.src(x, node)
            return Hoisted(src, kind, get(id(x), 1), type(x) in _PURE, x.start, x.end)

        if get(id(e), 1) <= DEEP:
            return inline(e)
        # an explicit stack of [node, its parts, results so far, where each part's lines began]
        stack = [[e, _parts(e), [], []]]
        done: Hoisted | None = None
        while stack:
            x, subs, got, marks = stack[-1]
            if done is not None:
                got.append(done)
                done = None
            k = len(got)
            if k < len(subs):
                sub = subs[k]
                marks.append(len(lines))
                if get(id(sub), 1) <= DEEP:
                    got.append(inline(sub))
                elif k == 1 and type(x) is Binary and x.op in ("&", "|"):
                    # evaluated only when the left operand does not decide: a function of its own
                    fn = self.const(self.scalar(sub, node))
                    got.append(Hoisted(f"{fn}(F, C)", None, 1, False, sub.start, sub.end))
                else:
                    stack.append([sub, _parts(sub), [], []])
                continue
            stack.pop()
            if len(got) > 1:
                self.order_parts(got, marks, lines)
            src, kind = self.src(_rebuild(x, got), node)
            done = Hoisted(src, kind, 1 + max(g.depth for g in got), False, x.start, x.end)
            if done.depth >= DEEP:
                done = self.temp(done, lines)
        return done

    def order_parts(self, got: list, marks: list, lines: list[str]) -> None:
        """The parts before one that needed assignments of its own are computed before those:
        each becomes a temporary assigned where that part's assignments begin."""
        for j in range(1, len(got)):
            at = marks[j]
            own_end = marks[j + 1] if j + 1 < len(marks) else len(lines)
            if own_end == at:
                continue
            for n in range(j):
                if not got[n].pure:
                    got[n] = self.temp(got[n], lines, at)
                    at += 1
                    for m in range(j, len(marks)):  # (the later parts' lines moved down by one)
                        marks[m] += 1
    # ------------------------------------------------------------------ source
    def access(self, binding, node: D.Node) -> str:
        a = self.analysis
        owner = a.owner[binding]
        up = a.facts[node].depth - a.facts[owner].depth
        return "F" + "[0]" * up + f"[{a.slot[binding]}]"

    def frame_of(self, owner: D.Node, node: D.Node) -> str:
        up = self.analysis.facts[node].depth - self.analysis.facts[owner].depth
        return "F" + "[0]" * up

    def src(self, e, node: D.Node) -> tuple[str, str | None]:
        """(Python source, kind) of an expression: kind is "number", "point", "string", "model" or None."""
        t = type(e)
        if t is Number:
            return repr(float(e.value)), "number"
        if t is String:
            return repr(e.value), "string"
        if t is E.VarRef:
            b = e.binding
            kind = "number" if type(b) is D.LoopVar else None
            return self.access(b, node), kind
        if t is Pseudo:
            if e.id == "time":
                return "C.time", "number"
            if e.id == "frame":
                return "C.frame", "number"
            return f"float(C.counters[{self.node_index[self.limit_owner(node)]}])", "number"
        if t is Point:
            parts = []
            for c in (e.x, e.y, e.z):
                s, k = self.src(c, node)
                parts.append(s if k == "number" else f"_rt.num({s}, {c.start}, {c.end})")
            return f"({parts[0]}, {parts[1]}, {parts[2]})", "point"
        if t is Unary:
            s, k = self.src(e.operand, node)
            if e.op == "!":
                test = f"({s})" if k == "number" else f"_rt.truth({s}, {e.start}, {e.end})"
                return f"(0.0 if {test} else 1.0)", "number"
            if k == "number":
                return f"(-{s})", "number"
            return f"_rt.neg({s}, {e.start}, {e.end})", k
        if t is Binary:
            return self.binary(e, node)
        if t is E.BuiltinCall and e.builtin.lazy:
            fn = self.const(self.rt.builtin(e.builtin.fn, e.name, e.start, e.end, lazy=True))
            first = self.src(e.args[0], node)[0]
            thunks = self.const(tuple(self.scalar(a, node) for a in e.args[1:]))
            return f"{fn}({first}, {thunks}, F, C)", "number"
        if t is E.BuiltinCall:
            parts = [self.src(a, node) for a in e.args]
            args = ", ".join(s for s, _ in parts)
            if e.builtin.fn in _total_builtins() and all(k == "number" for _, k in parts):
                # numbers in, and no error out for any number: called as it is (a loop calls it often)
                return f"{self.const(e.builtin.fn)}({args})", "number"
            fn = self.const(self.rt.builtin(e.builtin.fn, e.name, e.start, e.end))
            return f"{fn}({args})", "number"
        if t is E.ModelValue:
            return self.model_value(e, node), "model"
        if t is ControllerTrack:
            name, channel = repr(e.name), repr(e.channel)
            if e.index is None:
                return f"_rt.channel(C.channels, {name}, {channel}, {e.start}, {e.end})", "number"
            index, _ = self.src(e.index, node)
            return f"_rt.channel_at(C.channels, {name}, {channel}, {index}, {e.start}, {e.end})", "number"
        if isinstance(e, InterpolatorTrack):
            return self.track(e, node)
        if t is ValuatorTrack:  # read the valuator's current value at every evaluation
            return f"{self.const(e)}.value", "number"
        if t is Hoisted:  # a part of a deep expression, compiled already
            return e.src, e.kind
        raise TypeError(f"cannot compile {t.__name__}")

    def limit_owner(self, node: D.Node) -> D.Node:
        return node

    def binary(self, e: Binary, node: D.Node) -> tuple[str, str | None]:
        op = e.op
        ls, lk = self.src(e.left, node)
        rs, rk = self.src(e.right, node)
        both_numbers = lk == "number" and rk == "number"
        if op == "&" or op == "|":
            lt = f"({ls})" if lk == "number" else f"_rt.truth({ls}, {e.left.start}, {e.left.end})"
            rt = f"({rs})" if rk == "number" else f"_rt.truth({rs}, {e.right.start}, {e.right.end})"
            joiner = "and" if op == "&" else "or"
            return f"(1.0 if ({lt} {joiner} {rt}) else 0.0)", "number"
        if op in _COMPARE:
            if both_numbers:
                return f"(1.0 if {ls} {_COMPARE[op]} {rs} else 0.0)", "number"
            return f"_rt.compare({op!r}, {ls}, {rs}, {e.start}, {e.end})", "number"
        if op == "=" or op == "neq":
            if both_numbers:
                return f"(1.0 if {ls} {'==' if op == '=' else '!='} {rs} else 0.0)", "number"
            return f"_rt.compare({op!r}, {ls}, {rs}, {e.start}, {e.end})", "number"
        if op in _INLINE_ARITH and both_numbers:
            return f"({ls} {op} {rs})", "number"
        if (op == "/" or op == "%") and both_numbers and type(e.right) is Number and float(e.right.value) != 0.0:
            # by a constant that is not zero: nothing to check (`i / 100` in a loop), but that the
            # remainder of an infinite number (`i % 10` of a loop variable, finite, inline)
            if op == "/":
                return f"({ls} / {rs})", "number"
            if type(e.left) is E.VarRef and type(e.left.binding) is D.LoopVar:
                return f"_fmod({ls}, {rs})", "number"
            return f"_rt.remainder({ls}, {rs}, {e.start}, {e.end})", "number"
        kind = "number" if both_numbers else ("point" if "point" in (lk, rk) else None)
        if op in _INLINE_ARITH:
            return f"_rt.{_ARITH_NAMES[op]}({ls}, {rs}, {e.start}, {e.end})", kind
        return f"_rt.arith({op!r}, {ls}, {rs}, {e.start}, {e.end})", kind

    def model_value(self, e: E.ModelValue, node: D.Node) -> str:
        args = "(" + "".join(self.src(a, node)[0] + ", " for a in e.args or ()) + ")"
        if type(e.model) is D.Parameter:
            return self.access(e.model, node)  # a parameter already holding a model
        target = e.model
        static = self.frame_of(target.parent, node)
        return f"_ModelRef({self.node_index[target]}, {static}, {args})"

    def track(self, e: InterpolatorTrack, node: D.Node) -> tuple[str, str | None]:
        table = self.cue_table(e, node)
        if table is not None:
            if type(table) is CueTable:
                return f"{self.const(table.at)}(C.time)", "number"
            return "(" + ", ".join(f"{self.const(c.at)}(C.time)" for c in table) + ")", "point"
        fps = self.fps
        times = []
        for c in e.cues:
            s, _ = self.src(c.time, node)
            times.append(f"({s}) / {fps!r}" if c.unit == "frame" else s)
        values = []
        kinds = set()
        for c in e.cues:
            s, k = self.src(c.value, node)
            values.append(s)
            kinds.add(k)
        tuple_src = lambda xs: "(" + "".join(x + ", " for x in xs) + ")"  # noqa: E731
        t_src, v_src = tuple_src(times), tuple_src(values)
        kind = kinds.pop() if len(kinds) == 1 else None
        if self.constant_timing(e):
            # cue times and functions fixed at load: evaluated and checked once
            t_src = self.const(self.cue_times(e))
            f_src = self.const(self.cue_functions(e))
        else:
            fns = []
            for f in e.fns:
                args = "(" + "".join(self.src(a, node)[0] + ", " for a in f.args) + ")"
                fns.append(f"({self.const(f.function)}, _rt.complete({self.const(f.function)}, {args}, "
                           f"{f.start}, {f.end}))")
            f_src = tuple_src(fns)
        return f"_trk({t_src}, {v_src}, {f_src}, C.time, {e.start}, {e.end})", kind

    # ------------------------------------------------------------------ constant tracks
    def constant_timing(self, e: InterpolatorTrack) -> bool:
        """Whether a track's cue times and function arguments are all constants."""
        is_constant = self.is_constant
        return (e.plain or all(type(c.time) is Number or is_constant(c.time) for c in e.cues)) and all(
            is_constant(a) for f in e.fns for a in f.args)

    def cue_table(self, e: InterpolatorTrack, node: D.Node):
        """The `CueTable` of a track whose cues are all constants (a tuple of three for a track of
        points), cached on the track; None for a track with anything varying in it."""
        cached = self.tracks.get(id(e))
        if cached is not None and cached[0] is e:
            return cached[1]
        table = None
        if self.constant_timing(e) and (e.plain or all(type(c.value) is Number or self.is_constant(c.value)
                                                       for c in e.cues)):
            times, fns = self.cue_times(e), self.cue_functions(e)
            values = ([c.value.value for c in e.cues] if e.plain else
                      [c.value.value if type(c.value) is Number else self.constant_value(c.value, e)
                       for c in e.cues])
            kinds = {type(v) for v in values}
            if kinds == {float}:
                table = self.shared_table(times, tuple(values), fns)
            elif kinds == {tuple}:
                table = tuple(self.shared_table(times, tuple(v[k] for v in values), fns) for k in range(3))
        self.tracks[id(e)] = (e, table)
        return table

    def shared_table(self, times: tuple, values: tuple, fns: tuple) -> CueTable:
        """One table for equal cues: tracks written alike compile to one function (and are patched
        as one batch, `charli.kernel.batch`)."""
        key = (times, values, fns)
        table = self.tables.get(key)
        if table is None:
            table = self.tables[key] = CueTable(times, values, fns)
        return table

    def constant_value(self, x, e):
        """The value of a constant expression (errors placed at the track when it has none)."""
        try:
            return self.scalar(x, None)(None, None)
        except CharliEvaluationError as err:
            raise err if err.source is not None else err.located(self.rt.source, e.start, e.end) from None

    def cue_times(self, e: InterpolatorTrack) -> tuple:
        """The cue times of a track with constant timing, in seconds, checked never to decrease."""
        fps = self.fps
        cues = e.cues
        unit = cues[0].unit
        if (e.plain or all(type(c.time) is Number for c in cues)) and all(c.unit == unit for c in cues):
            # (a baked track's: in one go)
            written = np.array([c.time.value for c in cues], dtype=np.float64)
            times = (written / fps if unit == "frame" else written).tolist()
            try:
                check_times(times)
            except CharliEvaluationError as err:
                raise err.located(self.rt.source, e.start, e.end) from None
            return tuple(times)
        times = []
        for c in e.cues:
            x = c.time
            t = float(x.value) if type(x) is Number else self.constant_value(x, e)
            if c.unit == "frame":
                if type(t) is not float:
                    t = self.rt.arith("/", t, fps, e.start, e.end)
                else:
                    t = t / fps
            times.append(t)
        try:
            for t in times:
                if type(t) is not float:
                    raise CharliEvaluationError(f"a cue's time must be a number, got {kind_name(t)}")
            check_times(times)
        except CharliEvaluationError as err:
            raise err.located(self.rt.source, e.start, e.end) from None
        return tuple(times)

    def cue_functions(self, e: InterpolatorTrack) -> tuple:
        """(function, completed arguments) of each segment of a track with constant arguments."""
        fns = e.fns
        if fns and not fns[0].args and all(f is fns[0] for f in fns):
            f = fns[0]  # (one function for every segment, as a baked track has: completed once)
            return ((f.function, self.rt.complete(f.function, (), f.start, f.end)),) * len(fns)
        done: dict = {}
        out = []
        for f in e.fns:
            key = (id(f.function), len(f.args))
            pair = done.get(key) if not f.args else None
            if pair is None:
                args = tuple(self.constant_value(a, e) for a in f.args)
                pair = (f.function, self.rt.complete(f.function, args, f.start, f.end))
                if not f.args:
                    done[key] = pair
            out.append(pair)
        return tuple(out)
