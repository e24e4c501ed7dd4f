"""The syntax tree: what was written, with source spans and attached comments.

The parser builds it; the resolver reads it and builds the scene description.
Names are not yet classified here: `cube(1)` and `H` are a `Call` and a
`Name` whatever they turn out to be.

Every node has `start` and `end` character offsets into its `Source`; they are
left out of equality, so two trees compare equal when they say the same thing.
Expression nodes are shared with the scene description (numbers, strings,
points and operators need no resolving) and are treated as immutable: an edit
replaces a node, it never changes one. They are plain slotted dataclasses
rather than frozen ones because a frozen dataclass costs three times as much
to build, and a 5 MB script has a million of them.
"""

from __future__ import annotations

from dataclasses import dataclass, field

# ---------------------------------------------------------------------------- expressions


@dataclass(slots=True, repr=False)
class Expr:
    """Base of expression nodes."""

    def __repr__(self) -> str:
        from .writer import write_expr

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
    interpolator track (`charli.motion.track.InterpolatorTrack`).
    """

    cues: list[Cue]
    fns: list
    start: int = field(default=-1, compare=False)
    end: int = field(default=-1, compare=False)


# ---------------------------------------------------------------------------- statements


@dataclass(slots=True)
class Comments:
    """Comments attached to a statement: whole lines before it, and one after it on its line."""

    leading: list[str] = field(default_factory=list)
    trailing: str | None = None


@dataclass(slots=True)
class Call:
    """`name` or `name(args)` heading a statement or following it as a modifier."""

    name: str
    args: list[Expr] | None  # None when written without parentheses
    start: int = field(default=-1, compare=False)
    end: int = field(default=-1, compare=False)


@dataclass(slots=True)
class CastSpec:
    """`cast to target modifier...`, possibly followed by another cast."""

    target: str
    modifiers: list[Call]
    next: "CastSpec | None" = None
    start: int = field(default=-1, compare=False)
    end: int = field(default=-1, compare=False)


@dataclass(slots=True)
class Stmt:
    """Base of statements; `comments` are those attached to it."""


@dataclass(slots=True)
class CallStmt(Stmt):
    """A reference, primitive, transform or attribute statement (the resolver decides which)."""

    head: Call
    modifiers: list[Call]
    cast: CastSpec | None
    comments: Comments = field(default_factory=Comments)
    start: int = field(default=-1, compare=False)
    end: int = field(default=-1, compare=False)


@dataclass(slots=True)
class AssignStmt(Stmt):
    name: str
    value: Expr
    comments: Comments = field(default_factory=Comments)
    start: int = field(default=-1, compare=False)
    end: int = field(default=-1, compare=False)
    name_end: int = field(default=-1, compare=False)


@dataclass(slots=True)
class IfStmt(Stmt):
    condition: Expr
    then: list[Stmt]
    orelse: list[Stmt] | None
    comments: Comments = field(default_factory=Comments)
    end_comments: list[str] = field(default_factory=list)
    start: int = field(default=-1, compare=False)
    end: int = field(default=-1, compare=False)


@dataclass(slots=True)
class ForStmt(Stmt):
    var: str
    first: Expr
    last: Expr
    body: list[Stmt]
    comments: Comments = field(default_factory=Comments)
    end_comments: list[str] = field(default_factory=list)
    start: int = field(default=-1, compare=False)
    end: int = field(default=-1, compare=False)
    var_end: int = field(default=-1, compare=False)


@dataclass(slots=True)
class PrototypeStmt(Stmt):
    stmt: CallStmt
    comments: Comments = field(default_factory=Comments)
    start: int = field(default=-1, compare=False)
    end: int = field(default=-1, compare=False)


@dataclass(slots=True)
class VarDecl:
    name: str
    init: Expr | None
    comments: Comments = field(default_factory=Comments)
    start: int = field(default=-1, compare=False)
    end: int = field(default=-1, compare=False)


@dataclass(slots=True)
class ControlDecl:
    """`control name = kind(args);`: a high-level motion controller, declared at the top of a script."""

    name: str
    kind: str
    args: list[Expr]
    comments: Comments = field(default_factory=Comments)
    start: int = field(default=-1, compare=False)
    end: int = field(default=-1, compare=False)
    kind_start: int = field(default=-1, compare=False)


@dataclass(slots=True)
class IncludeStmt:
    """`include "path";`: another file's definitions and statements, placed where it stands.

    section and position say where it stands among the body's own declarations
    and statements: "head" (before any definition or statement: after
    `position` variables), "defs" (after `position` definitions) or "stmts"
    (after `position` statements).
    """

    path: str
    section: str
    position: int
    comments: Comments = field(default_factory=Comments)
    start: int = field(default=-1, compare=False)
    end: int = field(default=-1, compare=False)


@dataclass(slots=True)
class Body:
    """`script` of the grammar: variables (and, in the script, controllers), then definitions, then
    statements; the `include`s among them, each knowing where it stands."""

    vars: list[VarDecl] = field(default_factory=list)
    controls: list[ControlDecl] = field(default_factory=list)
    defs: list["Definition"] = field(default_factory=list)
    stmts: list[Stmt] = field(default_factory=list)
    end_comments: list[str] = field(default_factory=list)
    includes: list[IncludeStmt] = field(default_factory=list)


@dataclass(slots=True)
class Definition:
    name: str
    params: list[str]
    body: Body
    limit: Expr | None
    comments: Comments = field(default_factory=Comments)
    start: int = field(default=-1, compare=False)
    end: int = field(default=-1, compare=False)
    name_start: int = field(default=-1, compare=False)
    param_starts: list[int] = field(default_factory=list, compare=False)


@dataclass(slots=True)
class Script:
    body: Body
