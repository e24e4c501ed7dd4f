"""What the names of a script are: its text in, definitions, uses, outline, hover, completion and tokens out.

The resolver has already decided what every name means (the description's
items and expressions hold their bindings), so this module only pairs each
name token of the text with what it names: a definition, parameter,
variable, loop variable or controller of the script, or an entry of the
language reference (a primitive, a builtin, an interpolation function ...).
Positions are character offsets; `charli.lsp.positions` turns them into
the protocol's.
"""

from __future__ import annotations

import bisect
import re
from dataclasses import dataclass, field

from ..errors import CharliError, Source
from ..lang.lexer import KEYWORDS, NAME, NUMBER, STRING, tokenize
from ..lang.parser import parse
from ..lang.resolve import resolve, scope_for
from ..scene.expr import ControllerTrack, InterpolatorTrack, walk_expr
from ..scene import description as D
from ..scene.description import item_exprs, walk_items
from ..scene import expr as E

USER = (D.Node, D.Parameter, D.Variable, D.LoopVar, D.Control)
"""The kinds of binding a script declares (and so may rename)."""

KIND = {D.Node: "model", D.Parameter: "parameter", D.Variable: "variable", D.LoopVar: "loop variable",
        D.Control: "controller"}


@dataclass(frozen=True, slots=True)
class EntryRef:
    """A use of a name of the language reference: (category, name)."""

    category: str
    name: str


@dataclass(slots=True)
class Use:
    start: int
    end: int
    target: object          # a USER binding or an EntryRef
    declaration: bool = False


@dataclass(slots=True)
class Analysis:
    """One version of a document, analysed."""

    text: str
    description: D.Description | None
    tokens: object
    uses: dict[int, Use] = field(default_factory=dict)        # by start offset
    by_target: dict[int, list[Use]] = field(default_factory=dict)  # id(target) -> uses, in text order
    extents: dict[int, int] = field(default_factory=dict)     # a `def` token's offset -> its body's end

    # -------------------------------------------------------------------- looking up
    def use_at(self, offset: int) -> Use | None:
        """The name use covering `offset` (or ending at it: the cursor just after a name)."""
        starts = self.tokens.starts
        j = bisect.bisect_right(starts, offset) - 1
        for k in (j, j - 1):
            if 0 <= k < len(starts):
                u = self.uses.get(starts[k])
                if u is not None and u.start <= offset <= u.end:
                    return u
        return None

    def uses_of(self, target) -> list[Use]:
        return self.by_target.get(id(target), [])

    def declaration(self, target) -> Use | None:
        for u in self.uses_of(target):
            if u.declaration:
                return u
        return None

    def node_at(self, offset: int) -> D.Node | None:
        """The innermost definition whose body holds `offset` (the root when none does)."""
        if self.description is None:
            return None
        best = self.description.root
        for node in self.description.nodes():
            if node.parent is not None and node.start <= offset <= self.extents.get(node.start, node.end):
                best = node  # nodes() yields parents first, so the last match is the innermost
        return best

    def loop_vars_at(self, node: D.Node, offset: int) -> list[D.LoopVar]:
        out = []
        for item in walk_items(node.items):
            if type(item) is D.For and item.start <= offset <= item.end:
                out.append(item.var)
        return out

    # -------------------------------------------------------------------- filling
    def _add(self, start: int, end: int, target, declaration: bool = False) -> None:
        if start < 0 or start in self.uses:
            return
        u = Use(start, end, target, declaration)
        self.uses[start] = u
        self.by_target.setdefault(id(target), []).append(u)

    def _name_after(self, offset: int, skip: int = 1) -> tuple[int, int] | None:
        """The span of the `skip`-th name token at or after `offset`."""
        kinds, starts, texts = self.tokens.kinds, self.tokens.starts, self.tokens.texts
        j = bisect.bisect_left(starts, offset)
        seen = 0
        while j < len(kinds):
            if kinds[j] == NAME:
                seen += 1
                if seen == skip:
                    return starts[j], starts[j] + len(texts[j])
            j += 1
        return None


@dataclass(frozen=True, slots=True)
class Elsewhere:
    """A declaration in a file the document includes: that file's name and text, and the span of
    the declared name in it (offsets into that text)."""

    filename: str
    text: str
    start: int
    end: int


_NAME = re.compile(r"[A-Za-z_][A-Za-z0-9_]*")
_DECLARING = frozenset({"def", "var", "control"})


def declaration_elsewhere(a: Analysis, target) -> Elsewhere | None:
    """Where a binding read from an included file is declared (None for one of the document's own,
    or one that has no place in a file: a name of the registry, an edit's)."""
    start = getattr(target, "start", None)
    if a.description is None or a.description.source is None or start is None or D.file_index(start) == 0:
        return None
    src = a.description.source.at(start)
    if src is a.description.source:
        return None
    local = start - src.base
    if type(target) is D.Parameter:
        return Elsewhere(src.filename, src.text, local, target.end - src.base)
    for m in _NAME.finditer(src.text, local):  # the first name after `def`, `var` or `control`
        if m.group() not in _DECLARING:
            return Elsewhere(src.filename, src.text, m.start(), m.end())
    return None


def _entry(stype) -> EntryRef:
    return EntryRef(stype.category, stype.name)


def _exprs(a: Analysis, exprs) -> None:
    for top in exprs:
        if top is None:
            continue
        for e in walk_expr(top):
            t = type(e)
            if t is E.VarRef:
                a._add(e.start, e.start + len(e.name), e.binding)
            elif t is E.ModelValue:
                a._add(e.start, e.start + len(e.name), e.model)
            elif t is E.BuiltinCall:
                a._add(e.start, e.start + len(e.name), EntryRef("builtin", e.name))
            elif t is ControllerTrack:
                a._add(e.start, e.start + len(e.controller), e.control)
            elif t is InterpolatorTrack:
                for f in e.fns:
                    if f.function is not None and f.start >= 0:
                        a._add(f.start, f.start + len(f.name), EntryRef("interpolation", f.name))


def _item(a: Analysis, item) -> None:
    t = type(item)
    if t is D.Instance:
        a._add(item.start, item.start + len(item.name), item.model)
    elif t in (D.PrimitiveItem, D.TransformItem, D.AttributeItem):
        a._add(item.start, item.start + len(item.name), _entry(item.type))
    elif t is D.Assign:
        a._add(item.start, item.start + len(item.name), item.target)
    elif t is D.For:
        a._add(item.var.end - len(item.name), item.var.end, item.var, declaration=True)
    if t in (D.Instance, D.PrimitiveItem):
        for m in item.modifiers:
            a._add(m.start, m.start + len(m.name), _entry(m.type))
        c = item.cast
        while c is not None:
            span = a._name_after(c.start, 1)
            if span is not None:
                a._add(*span, EntryRef("primitive", c.target))
            for m in c.modifiers:
                a._add(m.start, m.start + len(m.name), _entry(m.type))
            c = c.next
    _exprs(a, item_exprs(item))


def _extents(a: Analysis) -> None:
    """Where each definition's body ends: its `end` token, found by matching def/if/for with end."""
    stack: list[tuple[str, int]] = []
    for kind, start in zip(a.tokens.kinds, a.tokens.starts):
        if kind in ("def", "if", "for"):
            stack.append((kind, start))
        elif kind == "end" and stack:
            opened, at = stack.pop()
            if opened == "def":
                a.extents[at] = start + 3


def analyse(text: str, filename: str, registry) -> Analysis:
    """Parse and resolve `text` (errors are the checker's business) and pair its names with meanings."""
    source = Source.of(text, filename)
    errors: list[CharliError] = []
    tokens = tokenize(source, errors, plain=False)  # (every token: each is highlighted and hovered)
    try:
        tree = parse(source, errors)
        description = resolve(tree, source, registry, errors)
    except CharliError:  # the parser gave up: only the tokens are known
        description = None
    a = Analysis(text, description, tokens)
    _extents(a)
    if description is None:
        return a
    for node in description.nodes():
        if node.parent is not None:
            span = a._name_after(node.start, 1)
            if span is not None:
                a._add(*span, node, declaration=True)
        for p in node.params:
            a._add(p.start, p.end, p, declaration=True)
        for v in node.variables:
            span = a._name_after(v.start, 1)
            if span is not None:
                a._add(*span, v, declaration=True)
            _exprs(a, (v.init,))
        for c in node.controls:
            span = a._name_after(c.start, 1)
            if span is not None:
                a._add(*span, c, declaration=True)
            kind = a._name_after(c.start, 2)
            if kind is not None:
                a._add(*kind, EntryRef("controller", c.kind_name))
            _exprs(a, c.args)
        _exprs(a, (node.limit,))
        for item in walk_items(node.items):
            _item(a, item)
    for uses in a.by_target.values():
        uses.sort(key=lambda u: u.start)
    return a


# -------------------------------------------------------------------------- semantic tokens
TOKEN_TYPES = ("keyword", "comment", "string", "number", "operator", "class", "parameter", "variable", "event",
               "type", "function", "property", "method", "enumMember")
TOKEN_MODIFIERS = ("declaration", "defaultLibrary", "readonly")

_BINDING_TYPE = {D.Node: "class", D.Parameter: "parameter", D.Variable: "variable", D.LoopVar: "variable",
                 D.Control: "event"}
_ENTRY_TYPE = {"primitive": "type", "transform": "function", "attribute": "property", "operation": "method",
               "interpolation": "enumMember", "builtin": "function", "controller": "class"}


def semantic_tokens(a: Analysis) -> list[tuple[int, int, str, tuple[str, ...]]]:
    """(start, end, type, modifiers) of every token and comment, in text order."""
    out = []
    tokens = a.tokens
    for kind, text, start in zip(tokens.kinds, tokens.texts, tokens.starts):
        if kind == "EOF":
            break
        end = start + len(text)
        if kind == NAME:
            u = a.uses.get(start)
            if u is None:
                continue
            target = u.target
            if isinstance(target, EntryRef):
                out.append((start, end, _ENTRY_TYPE.get(target.category, "variable"), ("defaultLibrary",)))
            else:
                out.append((start, end, _BINDING_TYPE[type(target)], ("declaration",) if u.declaration else ()))
        elif kind in KEYWORDS:
            pseudo = kind in ("time", "frame", "limit") and not _keyword_use(tokens, start)
            out.append((start, end, "variable" if pseudo else "keyword", ("readonly", "defaultLibrary")
                        if pseudo else ()))
        elif kind == NUMBER:
            out.append((start, end, "number", ()))
        elif kind == STRING:
            out.append((start, end, "string", ()))
        elif kind not in "(){}<>,;[].":
            out.append((start, end, "operator", ()))
    for c in tokens.comments:
        out.append((c.start, c.end, "comment", ()))
    out.sort()
    return out


def _keyword_use(tokens, start: int) -> bool:
    """Whether `frame`/`limit` at `start` is the keyword (`at frame 12`, `limit 5;`), not the value."""
    j = bisect.bisect_left(tokens.starts, start)
    before = tokens.kinds[j - 1] if j > 0 else ";"
    if tokens.kinds[j] == "frame":
        return before == "at"
    if tokens.kinds[j] == "limit":
        return before in (";", "end") and tokens.kinds[j + 1] not in (")", ";", "=", "eq", "neq")
    return False


def visible_names(a: Analysis, offset: int) -> list[tuple[str, object]]:
    """The script's names visible at `offset`, innermost first: (name, binding)."""
    node = a.node_at(offset)
    if node is None:
        return []
    scope = scope_for(node, a.loop_vars_at(node, offset))
    out, seen = [], set()
    while scope is not None:
        for name, binding in scope.names.items():
            if name not in seen:
                seen.add(name)
                out.append((name, binding))
        scope = scope.parent
    return out
