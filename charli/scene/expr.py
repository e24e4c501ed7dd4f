"""Expressions: the nodes of the trees that a script's values are, tracks among them; the walks
over them; their Charli text.

In: what the parser reads and the resolver resolves (numbers, strings, names, points, operators,
calls, interpolations, a controller's channels); out: the trees the scene description holds, whose
leaves are numbers, strings, variables, pseudo-variables and tracks (thesis §4.2: any number may be
replaced by a track, a leaf whose value depends on the instant). `walk_expr` visits a tree,
`is_literal` and `kind_of` say what it evidently is, `write_expr` writes it as Charli (an
expression's repr is its text, so the writing lives here with the nodes; `charli.lang.writer`
writes the statements around them).

Every node has `start` and `end` character offsets into its `Source`; they are left out of
equality, so two trees compare equal when they say the same thing. Nodes are treated as immutable:
an edit replaces a node, it never changes one. They are plain slotted dataclasses rather than
frozen ones because a frozen dataclass costs three times as much to build, and a 5 MB script has
a million of them.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any

# ---------------------------------------------------------------------------- expressions


@dataclass(slots=True, repr=False)
class Expr:
    """Base of expression nodes."""

    def __repr__(self) -> str:
        return f"<{type(self).__name__} {write_expr(self)}>"


class Number(Expr):
    """A number, the commonest node (a 700 x 700 field holds two million): its span is kept as the
    start and the length of its text, a small int shared by every node of that length, so the end
    costs no int object of its own. Otherwise as the dataclasses here: equal by value, not hashable."""

    __slots__ = ("value", "start", "_length")
    __match_args__ = ("value",)
    __hash__ = None

    def __init__(self, value: float, start: int = -1, end: int = -1) -> None:
        self.value = value
        self.start = start
        self._length = end - start

    @property
    def end(self) -> int:
        return self.start + self._length

    @end.setter
    def end(self, end: int) -> None:
        self._length = end - self.start

    def __eq__(self, other: object):
        if other.__class__ is self.__class__:
            return self.value == other.value
        return NotImplemented


@dataclass(slots=True, repr=False)
class String(Expr):
    value: str
    start: int = field(default=-1, compare=False)
    end: int = field(default=-1, compare=False)


@dataclass(slots=True, repr=False)
class Name(Expr):
    """A name not yet resolved (the resolver replaces it)."""

    id: str
    start: int = field(default=-1, compare=False)
    end: int = field(default=-1, compare=False)


@dataclass(slots=True, repr=False)
class Pseudo(Expr):
    """A pseudo-variable: `time` (seconds), `frame` (integer) or `limit` (recursion counter)."""

    id: str
    start: int = field(default=-1, compare=False)
    end: int = field(default=-1, compare=False)


@dataclass(slots=True, repr=False)
class Point(Expr):
    """`<x, y, z>`; each part is an expression."""

    x: Expr
    y: Expr
    z: Expr
    start: int = field(default=-1, compare=False)
    end: int = field(default=-1, compare=False)


@dataclass(slots=True, repr=False)
class Unary(Expr):
    op: str  # "-" or "!"
    operand: Expr
    start: int = field(default=-1, compare=False)
    end: int = field(default=-1, compare=False)


@dataclass(slots=True, repr=False)
class Binary(Expr):
    """`left op right`; op is one of | & = neq < > leq geq + - * / % ^ (`eq` is stored as `=`)."""

    op: str
    left: Expr
    right: Expr
    start: int = field(default=-1, compare=False)
    end: int = field(default=-1, compare=False)


@dataclass(slots=True, repr=False)
class CallExpr(Expr):
    """`name(args)` in an expression: a builtin call, or a model passed as a value."""

    name: str
    args: list[Expr]
    start: int = field(default=-1, compare=False)
    end: int = field(default=-1, compare=False)


@dataclass(slots=True, repr=False)
class ChannelRef(Expr):
    """`name.channel` or `name.channel[index]`: a value a controller writes (resolved to a track)."""

    controller: str
    channel: str
    index: Expr | None
    start: int = field(default=-1, compare=False)
    end: int = field(default=-1, compare=False)


@dataclass(slots=True, repr=False)
class Cue(Expr):
    """`value at time sec` or `value at frame n`: one key of an interpolation."""

    value: Expr
    time: Expr
    unit: str  # "sec" or "frame"
    start: int = field(default=-1, compare=False)
    end: int = field(default=-1, compare=False)


@dataclass(slots=True, repr=False)
class FnSpec:
    """The interpolation function named between two cues, with its arguments."""

    name: str
    args: list[Expr]
    start: int = field(default=-1, compare=False)
    end: int = field(default=-1, compare=False)


@dataclass(slots=True, repr=False)
class Interp(Expr):
    """`{ v0 at t0 fn1 v1 at t1 ... }`: `fns[i]` governs the segment ending at `cues[i+1]`.

    In the syntax tree `fns` hold `FnSpec`s; the resolver turns the node into an
    interpolator track (`InterpolatorTrack`).
    """

    cues: list[Cue]
    fns: list
    start: int = field(default=-1, compare=False)
    end: int = field(default=-1, compare=False)


# ---------------------------------------------------------------------------- resolved expressions


@dataclass(slots=True, repr=False)
class VarRef(Expr):
    """A use of a variable, parameter or loop variable (`binding` is what the name means)."""

    name: str
    binding: Any = field(compare=False)  # Variable | Parameter | LoopVar
    start: int = field(default=-1, compare=False)
    end: int = field(default=-1, compare=False)


@dataclass(slots=True, repr=False)
class BuiltinCall(Expr):
    name: str
    builtin: Any = field(compare=False)
    args: list[Expr] = field(default_factory=list)
    start: int = field(default=-1, compare=False)
    end: int = field(default=-1, compare=False)


@dataclass(slots=True, repr=False)
class ModelValue(Expr):
    """A model passed as an argument: the model (a `Node`, or a parameter holding a model) and its arguments."""

    name: str
    model: Any = field(compare=False)  # Node | Parameter
    args: list[Expr] | None = None
    start: int = field(default=-1, compare=False)
    end: int = field(default=-1, compare=False)


# ---------------------------------------------------------------------------- tracks


@dataclass(slots=True, repr=False)
class Track(Expr):
    """Base of tracks: an expression leaf whose value varies with time."""


@dataclass(slots=True, repr=False)
class InterpFn:
    """The interpolation function governing one segment, resolved, with its argument expressions."""

    name: str
    function: Any = field(compare=False)  # charli.motion.interpolation.Interpolation
    args: tuple[Expr, ...] = ()
    start: int = field(default=-1, compare=False)
    end: int = field(default=-1, compare=False)


@dataclass(slots=True, repr=False)
class InterpolatorTrack(Track):
    """An interpolation specification: cues (time and value expressions) and the functions between them.

    `fns[i]` governs the segment that ends at `cues[i + 1]`.
    """

    cues: list[Cue]
    fns: list[InterpFn]
    start: int = field(default=-1, compare=False)
    end: int = field(default=-1, compare=False)
    # every cue's time and value a plain number (set by whoever makes the track knowing it, as the
    # resolver does; a copy made with `dataclasses.replace` starts again from False, which is safe):
    # what walks and compiles a baked track's thousands of cues skips looking at each
    plain: bool = field(default=False, init=False, compare=False, repr=False)


@dataclass(slots=True, repr=False)
class ControllerTrack(Track):
    """`name.channel` or `name.channel[index]`: a value written by a high-level controller.

    `control` is the declaration (`charli.scene.description.Control`); the
    kernel supplies, at each instant, the value the controller captured for
    that frame (or its live value while the controller runs). `index` is an
    expression counted from 1, present exactly when the channel is indexed.
    """

    control: Any = field(compare=False)
    name: str
    channel: str
    index: Expr | None = None
    start: int = field(default=-1, compare=False)
    end: int = field(default=-1, compare=False)


@dataclass(slots=True, repr=False, eq=False)
class ValuatorTrack(Track):
    """A number an interactive user is controlling (thesis §3.4.2 "User Interaction").

    Its value changes in real time, not in animation time: a UI sets `value`
    while the animation's instant stands still, and the kernel re-realises that
    instant. It stands where a number stood in the description; the writer
    writes its current value, and releasing it puts that value back as a number
    (`charli.kernel.editing`). Compared by identity: two valuators are never
    the same one.
    """

    value: float
    start: int = field(default=-1, compare=False)
    end: int = field(default=-1, compare=False)

    def __eq__(self, other: object) -> bool:
        return self is other

    __hash__ = object.__hash__

    def as_charli(self) -> Expr:
        """The number it stands for now, as written in a script."""
        return Number(self.value, self.start, self.end)


# ---------------------------------------------------------------------------- walks


def is_literal(e) -> bool:
    """A number, a string, or a point of numbers: an expression with nothing inside to resolve or vary."""
    t = type(e)
    return t is Number or t is String or (
        t is Point and type(e.x) is Number and type(e.y) is Number and type(e.z) is Number)


def walk_expr(e):
    """Every expression node in `e`, depth first (tracks' cues and function arguments included, but
    the plain numbers of their cues: nothing walks for those, and a baked track has thousands)."""
    if type(e) is Number or type(e) is String:
        return (e,)
    return _walk(e)


def _walk(e):
    stack = [e]
    while stack:
        x = stack.pop()
        yield x
        t = type(x)
        if t is Binary:
            stack += (x.left, x.right)
        elif t is Unary:
            stack.append(x.operand)
        elif t is Point:
            stack += (x.x, x.y, x.z)
        elif t is BuiltinCall or t is CallExpr:
            stack += x.args
        elif t is ModelValue:
            stack += x.args or ()
        elif t is ControllerTrack or t is ChannelRef:
            if x.index is not None:
                stack.append(x.index)
        elif t is InterpolatorTrack or t is Interp:
            number = Number
            for c in () if t is InterpolatorTrack and x.plain else x.cues:
                if type(c.value) is not number:
                    stack.append(c.value)
                if type(c.time) is not number:
                    stack.append(c.time)
            for f in x.fns:
                if f.args:
                    stack += f.args


def kind_of(expr: Expr) -> str | None:
    """The kind of value an expression evidently has ("number", "point", "string", "model"), or None."""
    t = type(expr)
    if t is Number or t is Pseudo or t is BuiltinCall or t is Unary:
        return "number"
    if t is Point:
        return "point"
    if t is String:
        return "string"
    if t is ModelValue:
        return "model"
    if t is Binary:
        # arithmetic: the kinds of the operands, from the innermost left one out (no recursion
        # down a 100,000-term sum)
        spine = []
        while type(expr) is Binary and expr.op in ("+", "-", "*", "/"):
            spine.append(expr)
            expr = expr.left
        if not spine:
            return "number"
        kind = kind_of(expr)
        for b in reversed(spine):
            kinds = {kind, kind_of(b.right)}
            kind = "point" if "point" in kinds else "number" if kinds == {"number"} else None
        return kind
    if t is InterpolatorTrack:
        for c in expr.cues:
            if type(c.value) is not Number:
                break
        else:
            return "number"
        kinds = {kind_of(c.value) for c in expr.cues}
        return kinds.pop() if len(kinds) == 1 else None
    return None


# ---------------------------------------------------------------------------- Charli text


def quote(value: str) -> str:
    """A string literal for `value` (the inverse of `unquote`)."""
    return '"' + value.replace("\\", "\\\\").replace('"', '\\"') + '"'


WIDTH = 100
INDENT = "    "

_PREC = {"|": 1, "&": 2, "=": 3, "neq": 3, "<": 4, ">": 4, "leq": 4, "geq": 4,
         "+": 5, "-": 5, "*": 6, "/": 6, "%": 6, "^": 8}
_UNARY = 7
_ATOM = 9


def fmt_number(v: float) -> str:
    """Shortest form: 12, 0.5, -0.25, 1e-07, -0."""
    if not math.isfinite(v):
        raise ValueError(f"cannot write the non-finite number {v!r} as Charli")
    if v == int(v) and abs(v) < 1e16:
        return "-0" if v == 0 and math.copysign(1.0, v) < 0 else str(int(v))  # (-0 keeps its sign)
    text = repr(v)
    return text.replace("e+", "e")


def _prec(e: Expr) -> int:
    if hasattr(e, "as_charli"):  # a track written as what it stands for (a valuator: its number)
        e = e.as_charli()
    t = type(e)
    if t is Binary:
        return _PREC[e.op]
    if t is Unary:
        return _UNARY
    if t is Number and (e.value < 0 or (e.value == 0 and math.copysign(1, e.value) < 0)):
        return _UNARY
    return _ATOM


def write_expr(e: Expr, indent: str = "") -> str:
    """One expression as Charli source (long interpolations break over lines at `indent`)."""
    t = type(e)
    if t is Number:
        return fmt_number(e.value)
    if t is String:
        return quote(e.value)
    if t is VarRef or t is Name:
        return e.name if t is VarRef else e.id
    if t is Pseudo:
        return e.id
    if t is Point:
        return f"<{_part(e.x, 5, indent)}, {_part(e.y, 5, indent)}, {_part(e.z, 5, indent)}>"
    if t is Binary:
        return _binary(e, indent)
    if t is Unary:
        operand = e.operand
        if e.op == "-" and type(operand) is Number:
            return f"-({write_expr(operand, indent)})"  # keep it distinct from the number -n
        inner = _part(operand, _UNARY, indent)
        sep = " " if e.op == "-" and inner.startswith("-") else ""
        return f"{e.op}{sep}{inner}"
    if t is BuiltinCall or t is CallExpr:
        return f"{e.name}({write_args(e.args, indent)})"
    if t is ModelValue:
        return e.name if e.args is None else f"{e.name}({write_args(e.args, indent)})"
    if t is InterpolatorTrack or t is Interp:
        return _interp(e, indent)
    if t is ControllerTrack or t is ChannelRef:
        name = e.name if t is ControllerTrack else e.controller
        index = "" if e.index is None else f"[{write_expr(e.index, indent)}]"
        return f"{name}.{e.channel}{index}"
    if hasattr(e, "as_charli"):  # a track written as what it stands for (a valuator: its number)
        return write_expr(e.as_charli(), indent)
    raise TypeError(f"cannot write {type(e).__name__}")


def _binary(e: Binary, indent: str) -> str:
    """`left op right`; a left-deep chain that needs no parentheses (`1 + 2 + ... + n`) written
    from its innermost left operand out, without recursion down it."""
    chain = [e]
    while e.op != "^" and type(e.left) is Binary and _PREC[e.left.op] >= _PREC[e.op]:
        e = e.left
        chain.append(e)
    p = _PREC[e.op]
    parts = [_part(e.left, p + 1 if e.op == "^" else p, indent)]  # (`^` is right-associative)
    for b in reversed(chain):
        p = _PREC[b.op]
        parts.append(f" {b.op} {_part(b.right, p if b.op == '^' else p + 1, indent)}")
    return "".join(parts)


def _part(e: Expr, min_prec: int, indent: str) -> str:
    text = write_expr(e, indent)
    return f"({text})" if _prec(e) < min_prec else text


def write_args(args: list[Expr] | None, indent: str) -> str:
    return ", ".join(write_expr(a, indent) for a in args or ())


def _cue(c: Cue, indent: str) -> str:
    value = write_expr(c.value, indent)
    time = write_expr(c.time, indent)
    if c.unit == "frame":
        return f"{value} at frame {time}"
    if time.startswith("frame"):  # `at frame - 1 sec` would read as a frame cue
        time = f"({time})"
    return f"{value} at {time} sec"


def _fn(f: InterpFn | FnSpec, indent: str) -> str:
    return f.name if not f.args else f"{f.name}({write_args(f.args, indent)})"


def _interp(e, indent: str) -> str:
    inner = indent + INDENT
    parts = [_cue(e.cues[0], inner)]
    for f, c in zip(e.fns, e.cues[1:]):
        cue = _cue(c, inner)
        fn = _fn(f, inner)
        if not f.args and cue.startswith("("):  # `ease (a + b) - 1` would read as arguments
            fn += "()"
        parts.append(f"{fn} {cue}")
    one_line = "{ " + " ".join(parts) + " }"
    if len(one_line) + len(indent) <= WIDTH and "\n" not in one_line:
        return one_line
    return "{\n" + "".join(f"{inner}{p}\n" for p in parts) + indent + "}"
