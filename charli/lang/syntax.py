"""The syntax tree: what was written, with source spans and attached comments.

The parser builds it; the resolver reads it and builds the scene description.
Names are not yet classified here: `cube(1)` and `H` are a `Call` and a
`Name` whatever they turn out to be.

Every node has `start` and `end` character offsets into its `Source`; they are
left out of equality, so two trees compare equal when they say the same thing.
The expressions inside statements are `charli.scene.expr`'s nodes, shared with
the scene description (numbers, strings, points and operators need no
resolving); the comments are `charli.scene.description.Comments`.
"""

from __future__ import annotations

from dataclasses import dataclass, field

from ..scene.description import Comments
from ..scene.expr import Expr

# ---------------------------------------------------------------------------- statements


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
