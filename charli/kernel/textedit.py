"""Edits as text (`Kernel.update_source`): a kernel and the new text of its script in; the kernel's
description made that text's, by re-reading only the statements that changed.

The new text is compared with the text the description was read from
(`charli.lang.reparse`): the run of statements around the change is parsed
and resolved again, in the scope of its body; the statements of the run that
read as they did stay the old objects (with their compiled pieces and
records), and the others are put in place of the old ones, as one edit of
that body, so that the kernel's change report names only what changed (the
studio follows it); the spans after it move by the change in
length, and the description's `Source` moves on to the new text in place, so
that what stays compiled reports its errors in the new text. The next update
then recompiles the new statements alone (`Program.recompile`), with the
statements after the change whose compiled code holds their spans (those with
expressions to evaluate; plain numbers and tracks of constant cues hold none),
without analysing the description again when the new statements differ from
the old in their numbers' digits alone.

A change inside one primitive statement that differs from the old in its
numbers' digits alone — in a body, or inside an `if`'s or a `for`'s body at
any depth — is *grafted* (`_graft`): the old statement takes the new one's
arguments, modifiers and spans (its loop variables bound to the old blocks'),
and it and the blocks around it stay the objects they were, so that the kernel
compiles it again in place and writes only its changed records into the live
realisation, in every iteration of its loops (`charli.kernel.loopedit`).

Whatever the run cannot cover — declarations, a definition's end, a text with
errors, edits made through the API since the text was last given that the
text cannot place — is read whole, as a fresh load reads it (`read_description`),
which also raises exactly the errors loading raises. Either way a refused text
changes nothing, and the kernel then equals `charli.loads(text)`.

The API's edits and undo are edits of the description: after one, the text is
no longer what the description says, and the statements it touched are read
again from the next text given here (the studio writes a released valuator's
number into its text, which comes back here). A text edit is undone in the
text: `update_source` clears the kernel's undo and redo.
"""

from __future__ import annotations

import re
from dataclasses import dataclass

from ..errors import CharliError, Source
from ..lang import reparse
from ..scene import expr as E
from ..lang.spans import SpanIndex
from ..lang.load import read_description
from ..lang.resolve import Resolver, scope_for, walk_expr
from ..scene import description as D
from ..lang.changes import Delete, Insert, SetField, apply_changes
from .analysis import plain_statement
from .codegen import holds_spans
from .collector import paused_collector

UNPLACED = "unplaced"
"""The marker of edits since the last text that the text cannot place (a statement or a declaration
the API inserted): the next text is read whole."""


@dataclass(frozen=True, slots=True)
class SourceUpdate:
    """What `update_source` did: `statements` parsed again (all of them when `whole`)."""

    whole: bool
    statements: int


def unsynced(changes, spans):
    """`spans` (the old spans of what the API's edits touched since the last text) with `changes`
    added; UNPLACED when one of them has no place in the text."""
    if spans is UNPLACED:
        return spans
    for c in changes:
        items = c.items
        if not items or any(it.start < 0 for it in items):
            return UNPLACED
        spans.append((min(it.start for it in items), max(it.end for it in items)))
    return spans


def update_source(kernel, text: str) -> SourceUpdate:
    if not isinstance(text, str):
        raise CharliError(f"a script's text is a string, not {type(text).__name__}")
    kernel._release_valuators()
    description = kernel.description
    source = description.source
    spans = list(kernel.__dict__.get("_unsynced", []))
    if source is None or kernel.__dict__.get("_unsynced") is UNPLACED:
        return _whole(kernel, text)
    old = source.text
    region = reparse.changed(old, text)
    if region is None:
        if not spans:
            return SourceUpdate(False, 0)
        region = reparse.Region(spans[0][0], spans[0][0], spans[0][0])
    splice = reparse.plan(description, old, text, region, spans)
    if splice is None:
        return _whole(kernel, text)
    node = splice.node
    moved = Source(text, source.filename, reparse.moved_source(source, text, region))
    items = _resolved(kernel, splice, moved)
    if items is None:
        return _whole(kernel, text)
    old_items = node.items[splice.first:splice.last]
    head, tail = _unchanged(old, text, region.delta, old_items, items, spans)
    first, last = splice.first + head, splice.last - tail
    gone, made = old_items[head:len(old_items) - tail], items[head:len(items) - tail]
    # the old offset from which every span moves: the first kept statement after the change (kept
    # statements after it are the old objects, moved), else the end of the run
    boundary = old_items[len(old_items) - tail].start if tail else splice.boundary
    lo = gone[0].start if gone else boundary
    index = _index(kernel)
    stale = index.held_after(boundary)
    grafted = _graft(old, text, region, node, gone, made) if len(gone) == len(made) == 1 else None
    # everything is checked: make the edit
    if grafted is not None:  # a statement inside a block retyped: the block stays, the statement changes
        changes, shifted = grafted
        apply_changes(changes)
        for it in shifted:
            reparse.shift_item(it, region.delta)
        made = gone
        changes_applied = True
    else:
        shifted = ()
        changes_applied = False
        changes = [Delete(node=node, items=(it,), container=node.items, index=first, element=it)
                   for it in gone]
        changes += [Insert(node=node, items=(it,), container=node.items, index=first + k, element=it)
                    for k, it in enumerate(made)]
    index.splice(lo, boundary, region.delta, node, made)
    if splice.end_comments is not None:
        changes.append(SetField(node=node, items=tuple(made[-1:] or old_items[-1:]), obj=node, attr="end_comments",
                                     old=node.end_comments, new=list(splice.end_comments)))
    if changes_applied:
        apply_changes(changes[len(changes) - (splice.end_comments is not None):])
    else:
        apply_changes(changes)
    old_lines = source.line_starts
    source.move_to(text, moved.line_starts)
    kept = kernel.__dict__.get("_facts_kept", not kernel._edited)
    kernel._mark(changes)
    for it in shifted:  # (moved inside the blocks kept: compiled again where their code holds spans)
        if _holds(it):
            kernel._edited_items.add(id(it))
    if kept and (grafted is not None or (len(gone) == len(made)
                                         and all(_numbers_apart(old, text, a, b) for a, b in zip(gone, made)))):
        kernel.__dict__["_facts_kept"] = True   # (the analysis stands: see _numbers_apart)
    for owner, item in stale:
        kernel._edited.add(owner)
        if item is not None:
            kernel._edited_items.add(id(item))
        else:  # (its limit or initialisers hold their spans)
            kernel.__dict__.setdefault("_edited_whole", set()).add(owner)
    try:  # compiled now, as loading compiles: an error of evaluation at load is raised here too
        kernel._recompile()
    except CharliError:
        # put everything back (the spans first, while the new statements stand where they moved to),
        # then let a whole reading of the text raise what loading raises
        reparse.shift(description, boundary + region.delta, -region.delta)
        for it in shifted:
            reparse.shift_item(it, -region.delta)
        kernel.__dict__.pop("_spans", None)
        for c in reversed(changes):
            c.revert()
        source.move_to(old, old_lines)
        kernel._invalidate()
        kernel._edited.clear()
        kernel._edited_items.clear()
        kernel.__dict__["_unsynced"] = spans
        return _whole(kernel, text)
    _text_given(kernel)
    return SourceUpdate(False, len(made))


def _unchanged(old: str, new: str, delta: int, old_items: list, items: list, cover=()) -> tuple[int, int]:
    """How many statements at the head and at the tail of a re-parsed run read as they did (the same
    text and comments, at the same place or moved by the change in length): those stay the old objects,
    with their compiled pieces and records, so that the edit (and its change report) names only the
    statements that changed. A statement's resolution depends only on its text and its body's scope,
    which a run of statements cannot change (`_resolved` refuses a run that would). A statement the
    API edited since the last text (its old span in `cover`) says what the text does not: never kept."""
    n = min(len(old_items), len(items))

    def same(a, b, shift: int) -> bool:
        return (a.start + shift == b.start and a.end + shift == b.end and old[a.start:a.end] == new[b.start:b.end]
                and a.comments == b.comments and not any(s <= a.end and a.start <= e for s, e in cover))

    head = 0
    while head < n and same(old_items[head], items[head], 0):
        head += 1
    tail = 0
    while tail < n - head and same(old_items[-1 - tail], items[-1 - tail], delta):
        tail += 1
    return head, tail


_NUMBER = re.compile(r"(?<![\w.])(\d+\.?\d*|\.\d+)([eE][-+]?\d+)?")


def _numbers_apart(old: str, new: str, a, b) -> bool:
    """Whether two statements (primitives, transforms, attributes or references) differ in the digits
    of their numbers alone (a spin's `360` retyped): the load-time analysis, of what reads, writes and
    varies by what, is the same for both, so it need not run again over the whole description."""
    if type(a) not in _FLAT or type(b) is not type(a):
        return False  # (a `for` declares its variable, an assignment is noted by the analysis: new objects)
    x, y = old[a.start:a.end], new[b.start:b.end]
    return x == y or _NUMBER.sub("0", x) == _NUMBER.sub("0", y)


_FLAT = frozenset({D.PrimitiveItem, D.TransformItem, D.AttributeItem, D.Instance})
_COPIED = {D.PrimitiveItem: ("args", "modifiers", "cast", "start", "end"),
           D.Instance: ("args", "modifiers", "cast", "start", "end"),
           D.TransformItem: ("args", "start", "end"), D.AttributeItem: ("args", "start", "end")}


def _graft(old: str, new: str, region: reparse.Region, node: D.Node, gone: list, made: list):
    """A change inside one statement of an `if`'s or a `for`'s body (at any depth) that differs from
    the old in its numbers' digits alone: (the changes that give the old statement the new one's
    arguments, modifiers and spans, with its block's end moved; the statements after it in the
    blocks, whose spans are to move by the change in length), or None. The blocks and the statement
    stay the objects they were, so that the kernel compiles the statement again in place
    (`charli.kernel.loopedit`) and the live realisation's iterations follow it."""
    g, m = gone[0], made[0]
    delta = region.delta
    if g.start != m.start or g.end + delta != m.end:
        return None
    if type(g) is D.PrimitiveItem:  # a statement of the body itself: it stays the object it was
        if type(m) is not D.PrimitiveItem or g.comments != m.comments or not _numbers_apart(old, new, g, m):
            return None
        return [SetField(node=node, items=(g,), obj=g, attr=f, old=getattr(g, f), new=getattr(m, f))
                for f in _COPIED[D.PrimitiveItem]], []
    if type(g) not in (D.If, D.For):
        return None
    rebind: dict = {}
    ends: list = []
    shifted: list = []
    while True:  # down the blocks that hold the change, in step in both
        t = type(g)
        if t is not type(m) or g.comments != m.comments or g.end_comments != m.end_comments:
            return None
        if t is D.For:
            if g.name != m.name or g.first != m.first or g.last != m.last:
                return None
            rebind[id(m.var)] = g.var
            bodies = [(g.body, m.body)]
        else:
            if g.condition != m.condition or (g.orelse is None) != (m.orelse is None):
                return None
            bodies = [(g.then, m.then), (g.orelse or [], m.orelse or [])]
        ends.append(g)
        inner = None
        for a_list, b_list in bodies:
            if len(a_list) != len(b_list):
                return None
            for a, b in zip(a_list, b_list):
                if a.end < region.start:  # before the change: the same
                    if a != b or a.start != b.start:
                        return None
                elif a.start > region.old_end:  # after it: the same, moved
                    if a != b or a.start + delta != b.start:
                        return None
                    shifted.append(a)
                elif inner is None and a.start <= region.start and region.old_end <= a.end:
                    inner = (a, b)
                else:
                    return None
        if inner is None:
            return None
        a, b = inner
        if type(a) in (D.If, D.For):
            if a.start != b.start or a.end + delta != b.end:
                return None
            g, m = a, b
            continue
        if a.start != b.start or a.end + delta != b.end or a.comments != b.comments \
                or not _numbers_apart(old, new, a, b) or any(_holds(x) for x in shifted if type(x) not in _FLAT):
            return None
        break
    for e in D.item_exprs(b):   # (its cast's modifiers too: every loop variable is bound to the old loop's)
        for sub in walk_expr(e):
            if type(sub) is E.VarRef and id(sub.binding) in rebind:
                sub.binding = rebind[id(sub.binding)]
    around = (*ends, a)
    changes = [SetField(node=node, items=around, obj=a, attr=f, old=getattr(a, f), new=getattr(b, f))
               for f in _COPIED[type(a)]]
    changes += [SetField(node=node, items=around, obj=blk, attr="end", old=blk.end, new=blk.end + delta)
                for blk in ends]
    return changes, shifted


def _index(kernel) -> SpanIndex:
    """The kernel's index of its description's spans (made when first needed)."""
    index = kernel.__dict__.get("_spans")
    if index is None or index.description is not kernel.description:
        index = kernel.__dict__["_spans"] = SpanIndex(kernel.description, _holds)
    return index


def _holds(x) -> bool:
    """Whether the compiled code of a statement (or an expression) holds its spans."""
    return holds_spans(x) if isinstance(x, E.Expr) else not _span_free(x)


def _read(kernel, text: str):
    """The description and compiled program of the whole text, as loading makes them (its errors raised)."""
    from .program import Program

    source = kernel.description.source
    filename = source.filename if source is not None else "<string>"
    with paused_collector():  # (as `charli.loads`: see charli.kernel.collector)
        description = read_description(text, filename, kernel.registry)
        return description, Program(description, kernel.registry, kernel.settings)


def _whole(kernel, text: str) -> SourceUpdate:
    """Read the whole text, as loading does (its errors raised, and nothing changed)."""
    description, program = _read(kernel, text)
    kernel._replace_description(description, program)
    _text_given(kernel)
    return SourceUpdate(True, sum(1 for _ in _all_items(description)))


def _text_given(kernel) -> None:
    """The description says what the text says: no undo across it, no capture made before it."""
    kernel.__dict__["_unsynced"] = []
    kernel._forget_history()
    if kernel.description.root.controls:
        kernel._restart_controllers()


def _resolved(kernel, splice: reparse.Splice, source: Source):
    """The new statements resolved in their body's scope, or None when a fresh load must judge them
    (a name error, a prototype, a parameter that would be instanced as a model or stop being one)."""
    node = splice.node
    old_items = node.items[splice.first:splice.last]
    if any(type(it) is D.Prototype for it in old_items):
        return None
    params = [p for n in _chain(node) for p in n.params]
    before = [p.as_model for p in params]
    errors: list = []
    r = Resolver(source, kernel.registry, errors)
    items = r.stmts(splice.stmts, scope_for(node))
    r.check_model_arguments()
    after = [p.as_model for p in params]
    if errors or after != before or any(type(it) is D.Prototype for it in items) \
            or any(p.as_model and _instances(old_items, p) and not _used_elsewhere(node, old_items, p)
                   for p in params):
        for p, was in zip(params, before):
            p.as_model = was
        return None
    return items


def _chain(node: D.Node):
    while node is not None:
        yield node
        node = node.parent


def _instances(items, param) -> bool:
    """Whether any of `items` (nested bodies included) instances the parameter as a model."""
    return any(type(it) is D.Instance and it.model is param for it in D.walk_items(items))


def _used_elsewhere(node: D.Node, old_items, param) -> bool:
    """Whether the parameter is instanced outside `old_items` where it is visible."""
    gone = {id(it) for it in D.walk_items(old_items)}
    owner = param.node
    for n in owner.walk():
        for it in D.walk_items(n.items):
            if id(it) not in gone and type(it) is D.Instance and it.model is param:
                return True
    return False


def _all_items(description: D.Description):
    for n in description.nodes():
        yield from D.walk_items(n.items)


def _span_free(item) -> bool:
    """A statement of plain values and constant tracks, without a cast: its compiled form reads its
    spans from it when it needs them (a constant track is a cue table, which has none), so moving
    them needs no recompiling."""
    if plain_statement(item):
        return not any(m.category == "operation" for m in getattr(item, "modifiers", ()))
    t = type(item)
    if t is D.PrimitiveItem:
        if item.cast is not None or any(m.category == "operation" for m in item.modifiers):
            return False
    elif t is D.Instance:  # (an instance's piece reads its span from it)
        if item.cast is not None:
            return False
    elif t is not D.TransformItem and t is not D.AttributeItem:
        return False
    for a in item.args or ():
        if holds_spans(a):
            return False
    for m in getattr(item, "modifiers", ()):
        for a in m.args or ():
            if holds_spans(a):
                return False
    return True
