"""Re-parsing an edited script: the old text, its scene description and the new text in; which
statements of which body to replace, with their new syntax, out (or None: read the whole text).

The changed characters are what lies between the longest common prefix and
the longest common suffix of the two texts. They are covered by a run of
whole statements of one body (a definition's, or the script's), found by the
statements' spans, widened by one statement on each side, and that run alone
is parsed again from the new text, with spans in the new text's offsets. The
widening makes both ends of the run fall where nothing changed: the run
starts at the first token of an unchanged statement (whose leading comments,
before it, stay as they were), and ends at the first token of an unchanged
statement after an unchanged one (whose comments, before it, are its own), so
the comments at the edges attach exactly as a parse of the whole text would
attach them, and what follows the run reads as it did. Inside, a statement
list is parsed the same whatever surrounds it; the run must parse into
statements alone (no declaration, no stray `end`) without an error.

Everything else — a change among declarations, at the first statement of a
body, at the end of a definition, in a text with errors — returns None, and
the caller reads the whole text (which reports the errors exactly as loading
does). `shift` moves the spans that lie after the run by the change in length,
and `moved_source` makes the new text's line table from the old one.
"""

from __future__ import annotations

from array import array
from bisect import bisect_left, bisect_right
from dataclasses import dataclass

import numpy as np

from ..errors import CharliError, Source
from ..scene.expr import ControllerTrack, InterpolatorTrack, ValuatorTrack
from ..scene import description as D
from ..scene import expr as E
from .lexer import EOF, tokenize
from .parser import Parser, Bail

_DECLARATIONS = frozenset({"def", "var", "control", "end", "else", "limit"})


@dataclass(frozen=True, slots=True)
class Region:
    """The changed characters: [start, old_end) of the old text became [start, new_end) of the new."""

    start: int
    old_end: int
    new_end: int

    @property
    def delta(self) -> int:
        return self.new_end - self.old_end


def changed(old: str, new: str) -> Region | None:
    """Where two texts differ (None when they are equal), found by halving: a few comparisons of
    slices, each done in C."""
    if old == new:
        return None
    n = min(len(old), len(new))
    lo, hi = 0, n  # the common prefix is at least lo long and at most hi long
    while lo < hi:
        mid = (lo + hi + 1) // 2
        if old[lo:mid] == new[lo:mid]:
            lo = mid
        else:
            hi = mid - 1
    prefix = lo
    lo, hi = 0, n - prefix  # likewise the common suffix, not overlapping the prefix
    lo_old, lo_new = len(old), len(new)
    while lo < hi:
        mid = (lo + hi + 1) // 2
        if old[lo_old - mid:lo_old - lo] == new[lo_new - mid:lo_new - lo]:
            lo = mid
        else:
            hi = mid - 1
    return Region(prefix, len(old) - lo, len(new) - lo)


@dataclass(slots=True)
class Splice:
    """Statements `node.items[first:last]` to be replaced by `stmts` (syntax, spans in the new text).

    `boundary` is the old offset from which every span moves by `region.delta`;
    `end_comments` (the script's own, when the run reaches the end of the file)
    replace the root's, else None.
    """

    node: D.Node
    first: int
    last: int
    stmts: list
    region: Region
    boundary: int
    end_comments: list[str] | None


def plan(description: D.Description, old: str, new: str, region: Region, cover=()) -> Splice | None:
    """The run of statements to parse again for the change `region` (and the old spans `cover`,
    statements that must be read again too), or None when the whole text must be read."""
    lo, hi = region.start, region.old_end
    for start, end in cover:
        lo, hi = min(lo, start), max(hi, end)
    node = _innermost(description.root, lo, hi)
    items = node.items
    first = bisect_left(items, lo, key=_start) - 1    # the last statement that starts before the change
    after = bisect_right(items, hi, key=_start)        # the first that starts after it: kept whole (the margin)
    if first < 0:
        return None  # among the declarations
    trailing = False  # whether the run ends at a `;` whose statement keeps its trailing comment
    if after + 1 < len(items):
        last, end = after + 1, items[after + 1].start
    elif node.parent is None:
        last, end = len(items), len(old)
    else:  # the end of a definition (its limit, its `end`): the run ends at its last statement's `;`
        semi = _semicolon(old, items[-1])
        if semi is None or hi > semi[0]:
            return None
        last, end, trailing = len(items), semi[0] + 1, True
    around = items[max(0, first - 1):last + 1]
    if any(it.start < 0 for it in around) or any(b.start < a.start for a, b in zip(around, around[1:])):
        return None  # (an item the editing API made, which has no place in the text)
    semi = _semicolon(old, items[first])
    if semi is None:
        return None
    source = Source(new, description.source.filename if description.source else "<string>")
    stmts = _statements(source, start=items[first].start, end=end + region.delta, depth=_depth(node))
    if stmts is None:
        return None
    parsed, end_comments = stmts
    if not parsed:
        return None
    # the comments before the run's first statement were left out of the text parsed again: they are
    # the old statement's leading ones but those after its start (before its `;`), and stay
    leading = items[first].comments.leading
    kept = leading[:len(leading) - semi[1]]
    if kept:
        parsed[0].comments.leading[:0] = kept
    if trailing:  # (the comment after the last `;`, if any, is the old last statement's)
        parsed[-1].comments.trailing = items[-1].comments.trailing
    return Splice(node, first, last, parsed, region, end, end_comments if end == len(old) else None)


def _semicolon(text: str, item) -> tuple[int, int] | None:
    """(where a statement's `;` stands, how many comments stand between its last token and the `;`)."""
    at = text.find(";", item.end)
    for _ in range(16):
        if at < 0:
            return None
        errors: list = []
        tokens = tokenize(Source(text), errors, item.end, at + 1)
        if not errors and tokens.kinds == [";", EOF]:
            return at, len(tokens.comments)
        at = text.find(";", at + 1)  # (that one stood in a comment)
    return None


def _start(item) -> int:
    return item.start


def _innermost(root: D.Node, lo: int, hi: int) -> D.Node:
    """The definition (or the script) whose statements span [lo, hi] (the script when none does: the
    run is then looked for among its statements, which follow every definition)."""
    node = root
    while True:
        for d in node.definitions:
            if d.items and d.items[0].start <= lo and hi <= d.items[-1].end:
                node = d
                break
        else:
            return node


def _depth(node: D.Node) -> int:
    depth = 0
    while node.parent is not None:
        depth += 1
        node = node.parent
    return depth


def _statements(source: Source, start: int, end: int, depth: int):
    """The statements of `source.text[start:end]` and the comments after the last, or None when that
    text is anything but whole statements without an error."""
    errors: list = []
    tokens = tokenize(source, errors, start, end)
    if errors:
        return None
    p = Parser(tokens, errors)
    p.depth = depth
    out = []
    kinds = p.kinds
    try:
        while kinds[p.i] != EOF:
            if kinds[p.i] in _DECLARATIONS:
                return None
            out.append(p.statement_semi())
            if errors:
                return None
    except (Bail, CharliError):
        return None
    if errors:
        return None
    return out, p.leading(end + 1)


def moved_source(source: Source, new: str, region: Region) -> array:
    """The line table of the new text, from the old one: lines before the change kept, lines after it
    moved by the change in length, lines inside found again."""
    starts = np.frombuffer(source.line_starts, dtype=np.int64)
    keep = bisect_right(starts, region.start)   # lines that start at or before the change
    moved = bisect_right(starts, region.old_end)  # lines whose start follows an unchanged newline
    inside = []
    i = new.find("\n", region.start, region.new_end)
    while i >= 0:
        inside.append(i + 1)
        i = new.find("\n", i + 1, region.new_end)
    out = np.concatenate([starts[:keep], np.asarray(inside, dtype=np.int64), starts[moved:] + region.delta])
    table = array("q")
    table.frombytes(out.astype(np.int64).tobytes())
    return table


# ---------------------------------------------------------------------------- moving spans


def shift(description: D.Description, boundary: int, delta: int) -> None:
    """Every span of the description at or after `boundary` (an old offset) moved by `delta`; the
    spans that enclose it (the script's) stretched."""
    if not delta:
        return
    root = description.root
    root.end += delta
    _shift_node(root, boundary, delta)


def _shift_node(node: D.Node, boundary: int, delta: int) -> None:
    whole = node.parent is not None and node.start >= boundary
    if whole:
        node.start += delta
        node.end += delta
        for p in node.params:
            p.start += delta
            p.end += delta
    for v in node.variables:
        if v.start >= boundary:
            v.start += delta
            v.end += delta
            if v.init is not None:
                shift_expr(v.init, delta)
    for c in node.controls:
        if c.start >= boundary:
            c.start += delta
            c.end += delta
            for a in c.args:
                shift_expr(a, delta)
    for d in node.definitions:
        if d.start >= boundary or (d.items and d.items[-1].end >= boundary) or d.limit is not None:
            _shift_node(d, boundary, delta)
    items = node.items
    k = len(items)
    while k > 0 and items[k - 1].start >= boundary:
        k -= 1
    for it in items[k:]:
        shift_item(it, delta)
    if node.limit is not None and node.limit.start >= boundary:
        shift_expr(node.limit, delta)


def shift_item(it, delta: int) -> None:
    """An item's spans, and those of everything in it, moved by `delta`."""
    it.start += delta
    it.end += delta
    t = type(it)
    if t is D.PrimitiveItem or t is D.Instance:
        for a in it.args or ():
            shift_expr(a, delta)
        for m in it.modifiers:
            _shift_modifier(m, delta)
        c = it.cast
        while c is not None:
            c.start += delta
            c.end += delta
            for m in c.modifiers:
                _shift_modifier(m, delta)
            c = c.next
    elif t is D.TransformItem or t is D.AttributeItem:
        for a in it.args or ():
            shift_expr(a, delta)
    elif t is D.Assign:
        shift_expr(it.value, delta)
    elif t is D.If:
        shift_expr(it.condition, delta)
        for x in it.then:
            shift_item(x, delta)
        for x in it.orelse or ():
            shift_item(x, delta)
    elif t is D.For:
        it.var.start += delta
        it.var.end += delta
        shift_expr(it.first, delta)
        shift_expr(it.last, delta)
        for x in it.body:
            shift_item(x, delta)
    elif t is D.Prototype:
        shift_item(it.item, delta)


def _shift_modifier(m: D.Modifier, delta: int) -> None:
    m.start += delta
    m.end += delta
    for a in m.args or ():
        shift_expr(a, delta)


def shift_expr(e, delta: int) -> None:
    """The spans of an expression and of every node in it moved by `delta` (a number's length is
    its own: moving its start moves it)."""
    stack = [e]
    while stack:
        x = stack.pop()
        t = type(x)
        x.start += delta
        if t is E.Number:
            continue
        x.end += delta
        if t is E.Binary:
            stack += (x.left, x.right)
        elif t is E.Unary:
            stack.append(x.operand)
        elif t is E.Point:
            stack += (x.x, x.y, x.z)
        elif t is E.BuiltinCall:
            stack += x.args
        elif t is E.ModelValue:
            stack += x.args or ()
        elif t is ControllerTrack:
            if x.index is not None:
                stack.append(x.index)
        elif t is InterpolatorTrack:
            for c in x.cues:
                c.start += delta
                c.end += delta
                stack += (c.value, c.time)
            for f in x.fns:  # (a function's own span is its first use's: not moved, see the resolver)
                stack += f.args
        elif t is ValuatorTrack or t is E.String or t is E.Pseudo or t is E.VarRef:
            pass
