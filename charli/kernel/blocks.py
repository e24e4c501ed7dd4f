"""Blocks: `if` and `for`, the compiled items that hold other items of their body.

In: a block's compiled condition or bounds and the pieces of its branches
or body. Out: their realisation, in line in the body's fragment, and their
patch.

A block whose condition or bounds cannot change with time is transparent:
the entries of what it realises are its body's, noted with the values of the
loop variables (`Entry.env`), so a patch re-evaluates only those, batched
across the iterations (`charli.kernel.batch`). A block whose condition or
bounds vary keeps its realisation as a fragment of its own, patched inside
while they stay, and realised again — and spliced into the live realisation
when its size changed (`Patch.splice`) — when they change. A `for` whose
bounds vary keeps each iteration as a fragment of its own (`Iteration`), so
a change of bounds realises only the iterations that came and removes only
those that went.
"""

from __future__ import annotations

import math

from ..errors import CharliBudgetError, CharliError, CharliEvaluationError
import numpy as np

from .fragments import GEOMETRY, PLACEMENT, Builder, Entry, Fragment, Live, Site, then
from .realisation import ATTRIBUTE, POP, PUSH, attributes_of
from .records import expr_span
from .statements import Piece, note_body, realise_body, realise_pieces

_NO_ROWS = np.zeros((0, 4, 4))


class BlockPiece(Piece):
    """Shared by `if` and `for`: a block of a body, realised in line (its bare transforms and
    attributes carry on after it).

    When its condition or bounds cannot change with time (`varies` False) the
    block is transparent: the entries of the pieces realised in it are noted
    among the body's own (each with the loop variables' values, `Entry.env`),
    so a patch re-evaluates only those, batched with the body's others, and
    never the condition or the bounds. When they can, the block is an entry
    of its own, kept as a fragment of its own (`Entry.child`, with `choice`):
    a patch evaluates the condition or bounds again, patches inside the kept
    fragment when they are the same, and realises the block again when not.
    """

    __slots__ = ("varies", "descends", "realise", "item", "span", "source", "entry", "env", "mark", "header")

    def setup(self, pieces: list, varies: bool, item, span, source, env: tuple) -> None:
        self.varies = varies
        self.env = env  # (f(F) -> the values of the slots, the slots) of the body's `Entry.env`
        self.descends = any(p.descends for p in pieces)
        self.realise = self.realise_nested if self.descends else self.realise_flat
        self.item = item
        self.span = span
        self.source = source
        self.entry = False
        self.mark = None  # (a `for`'s `LoopMark`, when it notes where it was realised)

    def realise_flat(self, T, F, b: Builder) -> None:
        choice = self.choose(F, T)
        if self.varies:
            sub = b.block()
            self.fill_flat(T, F, sub, choice)
            self.keep(b, sub, choice)
        else:
            if self.mark is not None and b.entries is not None:
                self.note_mark(F, b)
            self.fill_flat(T, F, b, choice)

    def realise_nested(self, T, F, b: Builder):
        choice = self.choose(F, T)
        if self.varies:
            sub = b.block()
            yield from self.fill(T, F, sub, choice)
            self.keep(b, sub, choice)
        else:
            if self.mark is not None and b.entries is not None:
                self.note_mark(F, b)
            yield from self.fill(T, F, b, choice)

    def note_mark(self, F, b: Builder) -> None:
        """Note where this block starts in its body, with the current matrix and the body's `env`
        there (`LoopMark`): an edit inside it is written into its iterations in place."""
        b.entries.append(Entry(self.mark, len(b.records), len(b.prims), b.ctm,
                               b.env(F) if b.env is not None else None))

    def keep(self, b: Builder, sub: Builder, choice) -> None:
        """Place the block's own fragment in the body, and note it for the block's entry."""
        frag = sub.finish()
        b.fragment(frag, b.ctm, self.item)
        if frag.end is not None:
            b.ctm = then(b.ctm, frag.end)
        b.child, b.choice = frag, choice

    def patch(self, T, e: Entry, F: list, at: Site) -> bool:
        choice = self.choose(F, T)
        if choice == e.choice:
            return patch_inside(T, e, F, at)
        return self.realise_again(T, e, F, at, choice)

    def realised(self, T, F, choice) -> "Fragment":
        """The block's fragment for a choice, made afresh (with its entries)."""
        b = Builder(T.settings.max_records, T.program.source, [], *self.env)
        if self.descends:
            T.drive(self.fill(T, F, b, choice))
        else:
            self.fill_flat(T, F, b, choice)
        return b.finish()

    def realise_again(self, T, e: Entry, F: list, at: Site, choice) -> bool:
        """Another branch, or other bounds: realise the block again, and write it in place (spliced
        in, when it has another size) if it leaves the same current matrix and attributes behind."""
        out = at.patch
        frag = self.realised(T, F, choice)
        if not same_matrix(frag.end, e.child.end):
            return False  # everything after it moves: rebuild
        R, P, W = out.records, out.prims, out.world
        r0, p0 = at.rbase + e.rec_off, at.pbase + e.prim_off
        if len(frag.records) != e.rec_len or len(frag.prims) != e.prim_len:
            if bare_attributes(frag.records) != bare_attributes(R[r0:r0 + e.rec_len]):
                return False  # a bare attribute in the block reaches past it: rebuild
            M = then(at.placement, e.ctm)
            out.splice(r0, e.rec_len, p0, e.prim_len, frag.records, frag.prims,
                       frag.rel if M is None else M @ frag.rel, attributes_of)
            e.rec_len, e.prim_len = len(frag.records), len(frag.prims)
            e.child, e.choice, e.live = frag, choice, None
            return True
        for i, rec in enumerate(frag.records, r0):
            if (rec.kind is ATTRIBUTE or R[i].kind is ATTRIBUTE) and R[i] is not rec:
                return False  # a bare attribute in the block reaches past it: rebuild
        R[r0:r0 + e.rec_len] = frag.records
        for i, rec in enumerate(frag.prims, p0):
            if P[i] is not rec:
                P[i] = rec
                out.mark(i, GEOMETRY)
        if e.prim_len:
            M = then(at.placement, e.ctm)
            rows = frag.rel if M is None else M @ frag.rel
            changed = (W[p0:p0 + e.prim_len] != rows).any(axis=(1, 2))
            W[p0:p0 + e.prim_len] = rows
            for i in changed.nonzero()[0]:
                out.mark(p0 + int(i), PLACEMENT)
        e.child, e.choice, e.live = frag, choice, None
        return True


def patch_inside(T, e: Entry, F: list, at: Site) -> bool:
    """Patch the entries of a block's (or an iteration's) own fragment, at its place in the body."""
    live = e.child_live()
    if not live_work(live):
        T.stats["subtrees_skipped"] += 1
        return True
    T.stats["subtrees_skipped"] += e.child.passed
    out = at.patch
    if not T.patch_body(live, F, at.inside(e.rec_off, e.prim_off, then(at.placement, e.ctm))):
        return False
    if out.resized is not None:  # a block inside was spliced: this one is another size too
        e.rec_len += out.resized[0]
        e.prim_len += out.resized[1]
    return True


def bare_attributes(records: list) -> list:
    """The attribute records of a block that are not inside a push and pop of its own: they set the
    look of what follows the block in its body."""
    out, depth = [], 0
    for r in records:
        k = r.kind
        if k is PUSH:
            depth += 1
        elif k is POP:
            depth -= 1
        elif k is ATTRIBUTE and depth == 0:
            out.append(r)
    return out


def same_matrix(a, b) -> bool:
    """Whether two current matrices (None: the identity) are the same."""
    if a is b:
        return True
    if a is None or b is None:
        return False
    return bool((a == b).all())


class IfPiece(BlockPiece):
    """`if`: the chosen branch is realised in line."""

    __slots__ = ("cond", "then", "orelse")

    def __init__(self, cond, then: list, orelse: list, span, source, varies: bool, item, env: tuple) -> None:
        self.cond = cond
        self.then = then
        self.orelse = orelse
        self.setup([*then, *orelse], varies, item, span, source, env)
        self.header = (item.condition,)  # (what it was compiled from: an edit of it is not one inside)

    def choose(self, F, T) -> bool:
        try:
            v = self.cond(F, T)
        except CharliError as err:
            raise err.placed(self.source, *expr_span(self.item.condition, self.span)) from None
        if type(v) is not float:
            raise CharliEvaluationError("an `if` condition must be a number", self.source, *self.span)
        return v != 0.0

    def fill(self, T, F, b: Builder, choice: bool):
        branch = self.then if choice else self.orelse
        if b.entries is not None:
            yield from realise_body(T, branch, F, b)
        else:
            yield from realise_pieces(T, branch, F, b)

    def fill_flat(self, T, F, b: Builder, choice: bool) -> None:
        branch = self.then if choice else self.orelse
        if b.entries is not None:
            note_body(T, branch, F, b)
        else:
            for p in branch:
                p.realise(T, F, b)


class ForPiece(BlockPiece):
    """`for i = a to b ... end`: the body once for each whole number from a to b.

    `separable`: its bounds vary, and no iteration leaves anything behind for
    the next (no assignment, bare transform or bare attribute in its body):
    each iteration is kept as a fragment of its own with an `Iteration`
    entry, so that a change of bounds splices in the iterations that came and
    out those that went, and patches the others inside.
    """

    __slots__ = ("first", "last", "slot", "body", "separable", "iteration")

    def __init__(self, first, last, slot: int, body: list, span, source, varies: bool, item, env: tuple,
                 separable: bool = False, outermost: bool = False) -> None:
        self.first = first
        self.last = last
        self.slot = slot
        self.body = body
        self.setup(body, varies, item, span, source, env)
        self.header = (item.first, item.last)
        self.separable = varies and separable
        self.iteration = Iteration()
        if outermost and separable and not varies and not self.descends:
            self.mark = LoopMark(self)

    def choose(self, F, T) -> tuple[int, int]:
        """The whole numbers the loop runs over, (first, last)."""
        try:
            a = self.first(F, T)
        except CharliError as err:
            raise err.placed(self.source, *expr_span(self.item.first, self.span)) from None
        try:
            z = self.last(F, T)
        except CharliError as err:
            raise err.placed(self.source, *expr_span(self.item.last, self.span)) from None
        if type(a) is not float or type(z) is not float or not (math.isfinite(a) and math.isfinite(z)):
            raise CharliEvaluationError("the bounds of a `for` must be finite numbers", self.source, *self.span)
        lo, hi = math.ceil(a - 1e-9), math.floor(z + 1e-9)
        if hi - lo + 1 > T.settings.max_records:
            raise CharliBudgetError(f"this loop would run {hi - lo + 1:,} times, more than max_records "
                                    f"({T.settings.max_records:,})", self.source, *self.span)
        return lo, hi

    def fill(self, T, F, b: Builder, choice: tuple[int, int]):
        body, slot = self.body, self.slot
        lo, hi = choice
        if b.entries is None:
            for i in range(lo, hi + 1):
                F[slot] = float(i)
                yield from realise_pieces(T, body, F, b)
        elif self.separable:
            for i in range(lo, hi + 1):
                F[slot] = float(i)
                it = b.block()
                yield from realise_body(T, body, F, it)
                self.keep_iteration(b, it, i, F)
        else:
            for i in range(lo, hi + 1):
                F[slot] = float(i)
                yield from realise_body(T, body, F, b)

    def fill_flat(self, T, F, b: Builder, choice: tuple[int, int]) -> None:
        body, slot = self.body, self.slot
        lo, hi = choice
        if b.entries is None:
            for i in range(lo, hi + 1):
                F[slot] = float(i)
                for p in body:
                    p.realise(T, F, b)
        elif self.separable:
            for i in range(lo, hi + 1):
                F[slot] = float(i)
                it = b.block()
                note_body(T, body, F, it)
                self.keep_iteration(b, it, i, F)
        else:
            for i in range(lo, hi + 1):
                F[slot] = float(i)
                note_body(T, body, F, b)

    def keep_iteration(self, b: Builder, it: Builder, i: int, F) -> None:
        frag = it.finish()
        e = Entry(self.iteration, len(b.records), len(b.prims), b.ctm, b.env(F) if b.env is not None else None)
        b.fragment(frag, b.ctm, self.item)
        e.rec_len, e.prim_len = len(frag.records), len(frag.prims)
        e.child, e.choice, e.ctm_after = frag, i, b.ctm
        b.entries.append(e)

    def patch(self, T, e: Entry, F: list, at: Site) -> bool:
        choice = self.choose(F, T)
        if choice == e.choice:
            return patch_inside(T, e, F, at)
        (lo, hi), (lo2, hi2) = e.choice, choice
        if not self.separable or max(lo, lo2) > min(hi, hi2) or e.child.entries is None:
            return self.realise_again(T, e, F, at, choice)
        return self.resplice(T, e, F, at, choice)

    def resplice(self, T, e: Entry, F: list, at: Site, choice: tuple[int, int]) -> bool:
        """New bounds that overlap the old: splice out the iterations that went and in those that came
        (realised now), at the start and at the end, and patch the others inside, in that order (a
        patch reports from first primitive to last)."""
        out = at.patch
        live = e.child_live()
        live.plan = None
        (lo, hi), (lo2, hi2) = e.choice, choice
        M = then(at.placement, e.ctm)
        r0, p0 = at.rbase + e.rec_off, at.pbase + e.prim_off
        before = (e.rec_len, e.prim_len)
        if lo2 > lo:  # the first iterations went
            n = lo2 - lo
            cut_r, cut_p = live[n].rec_off, live[n].prim_off
            out.splice(r0, cut_r, p0, cut_p, [], [], _NO_ROWS, attributes_of)
            del live[:n]
            for x in live:
                x.rec_off -= cut_r
                x.prim_off -= cut_p
            e.rec_len -= cut_r
            e.prim_len -= cut_p
        elif lo2 < lo:  # iterations came before the first
            frag = self.realised(T, F, (lo2, lo - 1))
            n_r, n_p = len(frag.records), len(frag.prims)
            out.splice(r0, 0, p0, 0, frag.records, frag.prims, frag.rel if M is None else M @ frag.rel,
                       attributes_of)
            for x in live:
                x.rec_off += n_r
                x.prim_off += n_p
            live[0:0] = [x.copy() for x in frag.entries]
            e.rec_len += n_r
            e.prim_len += n_p
        out.resized = None
        keep = len(live) - max(0, hi - hi2)  # the iterations that stay, patched at this instant
        kept = Live(live[:keep], live.slots)
        T.stats["subtrees_skipped"] += 1
        if not T.patch_body(kept, F, at.inside(e.rec_off, e.prim_off, M)):
            return False
        if out.resized is not None:
            e.rec_len += out.resized[0]
            e.prim_len += out.resized[1]
            out.resized = None
        if hi2 < hi:  # the last iterations went
            last = live[keep - 1]
            cut_r, cut_p = last.rec_off + last.rec_len, last.prim_off + last.prim_len
            out.splice(r0 + cut_r, e.rec_len - cut_r, p0 + cut_p, e.prim_len - cut_p, [], [], _NO_ROWS,
                       attributes_of)
            del live[keep:]
            e.rec_len, e.prim_len = cut_r, cut_p
        elif hi2 > hi:  # iterations came after the last
            frag = self.realised(T, F, (hi + 1, hi2))
            out.splice(r0 + e.rec_len, 0, p0 + e.prim_len, 0, frag.records, frag.prims,
                       frag.rel if M is None else M @ frag.rel, attributes_of)
            for x in frag.entries:
                c = x.copy()
                c.rec_off += e.rec_len
                c.prim_off += e.prim_len
                live.append(c)
            e.rec_len += len(frag.records)
            e.prim_len += len(frag.prims)
        e.choice = choice
        dr, dp = e.rec_len - before[0], e.prim_len - before[1]
        out.resized = (dr, dp) if dr or dp else None
        return True


class LoopMark(Piece):
    """The entry a `for` whose bounds cannot change with time notes where it starts in its body
    (`Entry.ctm`, `Entry.env` there): what an edit of a statement in its body finds its iterations
    by (`charli.kernel.loopedit`). A patch passes over it (`live_work`).

    Noted by the outermost `for` of a body that leaves nothing behind (no assignment, bare
    transform or bare attribute in it) and instances no model that descends."""

    __slots__ = ("loop",)

    def __init__(self, loop: "ForPiece") -> None:
        self.loop = loop

    def patch(self, T, e: Entry, F: list, at: Site) -> bool:
        return True


def live_work(live) -> bool:
    """Whether a body's live entries hold anything a patch re-evaluates (not only `LoopMark`s)."""
    if not live:
        return False
    return len(live) > 1 or type(live[0].piece) is not LoopMark


class Iteration(Piece):
    """The entry of one iteration of a `for` whose bounds vary (`ForPiece.separable`): its own
    fragment, patched inside with the loop variables' values of the iteration (`Entry.env`)."""

    __slots__ = ()

    def patch(self, T, e: Entry, F: list, at: Site) -> bool:
        return patch_inside(T, e, F, at)
