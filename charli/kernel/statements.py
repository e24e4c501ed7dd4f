"""Statement pieces: the compiled items of a body, each able to realise itself and to patch itself.

In: a body's compiled items (`charli.kernel.program`) and the traversal.
Out: their records, appended to a `Builder` (`realise`), or re-evaluated in
place in the live realisation at the offsets they had last time (`patch`),
when the structure of the scene has not changed: the thesis's lazy traversal
(§3.4.4), stepping through the existing realisation in step with the
description. `patch(T, e, F, at)` gets the piece's `Entry`, the body's
activation record and the `Site` of the body; it returns False when the piece
can no longer be patched (its record count changed, or a bare transform moved
everything after it), and the traversal then rebuilds.

Model instances are in `charli.kernel.instances`, casts and model consumers in
`charli.kernel.casts`.
"""

from __future__ import annotations

import math

from ..errors import CharliBudgetError, CharliEvaluationError
from .fragments import GEOMETRY, LOOK, PLACEMENT, Builder, Entry, RunKey, Site, budget_error, then
from .realisation import ATTRIBUTE, POP, PUSH, Record, mark
from .records import Modified, RecordMaker


class Piece:
    """A compiled item (or run of items) of a body.

    `descends`: realise() is a generator (it may instance models). `entry`: the
    piece is re-evaluated when its body is patched (it varies with time, or it
    assigns a variable).
    """

    descends = False
    entry = False

    def patch(self, T, e: Entry, F: list, at: Site) -> bool:
        return False


def realise_pieces(T, pieces: list, F, b: Builder):
    for p in pieces:
        if p.descends:
            yield from p.realise(T, F, b)
        else:
            p.realise(T, F, b)


def realise_body(T, pieces: list, F, b: Builder):
    """Realise a body's pieces, noting an entry for each piece that a patch must re-evaluate."""
    entries = b.entries
    for p in pieces:
        if p.entry:
            e = Entry(p, len(b.records), len(b.prims), b.ctm)
            b.chain = b.child = b.child_key = None
            if p.descends:
                yield from p.realise(T, F, b)
            else:
                p.realise(T, F, b)
            e.rec_len = len(b.records) - e.rec_off
            e.prim_len = len(b.prims) - e.prim_off
            e.ctm_after, e.chain, e.child, e.child_key = b.ctm, b.chain, b.child, b.child_key
            entries.append(e)
        else:
            b.passed += 1
            if p.descends:
                yield from p.realise(T, F, b)
            else:
                p.realise(T, F, b)


class PrimPiece(Piece):
    """A primitive statement: `cube(1) scale(1, 2, 1) rotatez(30)`."""

    __slots__ = ("maker", "mods", "push", "pop", "entry", "cast")

    def __init__(self, maker: RecordMaker, mods: Modified | None, item, cast=None) -> None:
        self.maker = maker
        self.mods = mods
        if mods is not None:
            mods.keep = False  # (a primitive statement is patched by its records, not by its matrix)
        self.push = mark(PUSH, item)
        self.pop = mark(POP, item)
        self.entry = False
        self.cast = cast  # a `charli.kernel.casts.CastStage`, or None

    def realise(self, T, F, b: Builder) -> None:
        rec = self.maker.record(F, T)
        if len(b.records) >= b.limit:
            raise budget_error(b.limit, self.push.item, b.source)
        if self.cast is not None:
            made = self.cast.run(T, F, {rec.type.name: [(rec.geometry, None)]}, rec)
            emit_made(self, T, F, b, made)
            return
        mods = self.mods
        if mods is None:
            b.prim(rec, b.ctm)
            b.chain = None
            T.stats["records_evaluated"] += 1
            return
        recs, m = mods.evaluate(F, T)
        out = b.records
        out.append(self.push)
        out += recs
        b.prim(rec, then(b.ctm, m))
        b.chain = m
        out.append(self.pop)
        T.stats["records_evaluated"] += len(recs) + 3

    def patch(self, T, e: Entry, F: list, at: Site) -> bool:
        """Re-evaluate the varying records in place; a changed transform queues the primitive's
        world matrix, computed with the others' after the patch (`Traversal.place_moved`)."""
        if self.cast is not None:
            return False  # a cast can change how many primitives it makes: rebuild
        out = at.patch
        R = out.records
        pos = at.rbase + e.rec_off
        p = at.pbase + e.prim_off
        look = False
        mods = self.mods
        if mods is not None:
            base = pos + 1
            ntr = mods.ntr
            moved = False
            for off, maker in mods.varying:
                r = maker.record(F, T)
                if R[base + off] is not r:
                    R[base + off] = r
                    if off < ntr:  # (a changed transform shows in the world matrix)
                        moved = True
                    else:
                        look = True
            T.stats["records_evaluated"] += len(mods.varying)
            if moved:
                out.moved.append((p, then(at.placement, e.ctm), R[base:base + ntr]))
            pos = base + mods.count
        maker = self.maker
        if maker.const is None or maker.volatile:
            rec = maker.record(F, T)
            T.stats["records_evaluated"] += 1
            if R[pos] is not rec:
                R[pos] = rec
                out.prims[p] = rec
                out.mark(p, GEOMETRY)
        if look:
            out.mark(p, LOOK)
        return True


def emit_made(piece, T, F, b: Builder, made: list[Record]) -> None:
    """push, the statement's transforms and attributes, the primitives a cast or consumer made, pop."""
    recs, m = piece.mods.evaluate(F, T) if piece.mods is not None else ([], None)
    out = b.records
    out.append(piece.push)
    out += recs
    place = then(b.ctm, m)
    for r in made:
        b.prim(r, place)
    out.append(piece.pop)
    b.chain = m
    T.stats["records_evaluated"] += len(recs) + len(made) + 2


class TransformPiece(Piece):
    """A bare transform: concatenates onto the current matrix for the rest of the body."""

    __slots__ = ("maker", "entry")

    def __init__(self, maker: RecordMaker) -> None:
        self.maker = maker
        self.entry = False

    def realise(self, T, F, b: Builder) -> None:
        rec = self.maker.record(F, T)
        b.records.append(rec)
        b.ctm = then(b.ctm, rec.matrix)
        T.stats["records_evaluated"] += 1

    def patch(self, T, e: Entry, F: list, at: Site) -> bool:
        T.stats["records_evaluated"] += 1
        # moving everything after it: rebuild
        return at.patch.records[at.rbase + e.rec_off] is self.maker.record(F, T)


class AttributePiece(Piece):
    """A bare attribute: sets the look of the rest of the body."""

    __slots__ = ("maker", "entry")

    def __init__(self, maker: RecordMaker) -> None:
        self.maker = maker
        self.entry = False

    def realise(self, T, F, b: Builder) -> None:
        b.records.append(self.maker.record(F, T))
        T.stats["records_evaluated"] += 1

    def patch(self, T, e: Entry, F: list, at: Site) -> bool:
        T.stats["records_evaluated"] += 1
        return at.patch.records[at.rbase + e.rec_off] is self.maker.record(F, T)


class AssignPiece(Piece):
    """`x = expr`: writes a slot of this activation record or of an enclosing one."""

    __slots__ = ("fn", "up", "slot", "entry")

    def __init__(self, fn, up: int, slot: int) -> None:
        self.fn = fn
        self.up = up
        self.slot = slot
        self.entry = True  # its effect must be repeated whenever the body is patched

    def realise(self, T, F, b) -> None:
        value = self.fn(F, T)
        target = F
        for _ in range(self.up):
            target = target[0]
        target[self.slot] = value

    def patch(self, T, e: Entry, F: list, at: Site) -> bool:
        self.realise(T, F, None)
        return True


class BlockPiece(Piece):
    """Shared by `if` and `for`: patching realises the block again and writes it in place."""

    descends = True

    def patch(self, T, e: Entry, F: list, at: Site) -> bool:
        b = Builder(T.settings.max_records, T.program.source)
        b.ctm = e.ctm
        T.drive(self.realise(T, F, b))
        frag = b.finish()
        if len(frag.records) != e.rec_len or len(frag.prims) != e.prim_len or frag.end is not e.ctm_after:
            return False
        out = at.patch
        R, P, W = out.records, out.prims, out.world
        r0, p0 = at.rbase + e.rec_off, at.pbase + e.prim_off
        for i, rec in enumerate(frag.records, r0):
            if rec.kind is ATTRIBUTE and R[i] is not rec:
                return False  # a bare attribute in the block reaches past it: rebuild
        R[r0:r0 + e.rec_len] = frag.records
        for i, rec in enumerate(frag.prims):
            if P[p0 + i] is not rec:
                P[p0 + i] = rec
                out.mark(p0 + i, GEOMETRY)
        if e.prim_len:
            M = at.placement
            rows = frag.rel if M is None else M @ frag.rel
            changed = (W[p0:p0 + e.prim_len] != rows).any(axis=(1, 2))
            W[p0:p0 + e.prim_len] = rows
            for i in changed.nonzero()[0]:
                out.mark(p0 + int(i), PLACEMENT)
        return True


class IfPiece(BlockPiece):
    """`if`: the chosen branch is realised in line (its bare transforms carry on after the `if`)."""

    __slots__ = ("cond", "then", "orelse", "span", "source", "entry")

    def __init__(self, cond, then: list, orelse: list, span, source) -> None:
        self.cond = cond
        self.then = then
        self.orelse = orelse
        self.span = span
        self.source = source
        self.entry = False

    def realise(self, T, F, b: Builder):
        v = self.cond(F, T)
        if type(v) is not float:
            raise CharliEvaluationError("an `if` condition must be a number", self.source, *self.span)
        branch = self.then if v != 0.0 else self.orelse
        if branch:
            yield from realise_pieces(T, branch, F, b)


class ForPiece(BlockPiece):
    """`for i = a to b ... end`: the body once for each whole number from a to b."""

    __slots__ = ("first", "last", "slot", "body", "span", "source", "entry")

    def __init__(self, first, last, slot: int, body: list, span, source) -> None:
        self.first = first
        self.last = last
        self.slot = slot
        self.body = body
        self.span = span
        self.source = source
        self.entry = False

    def realise(self, T, F, b: Builder):
        a, z = self.first(F, T), self.last(F, T)
        if type(a) is not float or type(z) is not float or not (math.isfinite(a) and math.isfinite(z)):
            raise CharliEvaluationError("the bounds of a `for` must be finite numbers", self.source, *self.span)
        lo, hi = math.ceil(a - 1e-9), math.floor(z + 1e-9)
        if hi - lo + 1 > T.settings.max_records:
            raise CharliBudgetError(f"this loop would run {hi - lo + 1:,} times, more than max_records "
                                    f"({T.settings.max_records:,})", self.source, *self.span)
        body, slot = self.body, self.slot
        for i in range(lo, hi + 1):
            F[slot] = float(i)
            yield from realise_pieces(T, body, F, b)


class RunPiece(Piece):
    """A run of items whose realisation cannot change with time: realised once per distinct input."""

    descends = True
    __slots__ = ("pieces", "reads", "reach", "ident")

    def __init__(self, pieces: list, reads, reach: tuple, ident: int) -> None:
        self.pieces = pieces
        self.reads = reads      # f(F) -> tuple of the values the run reads, or None
        self.reach = reach      # node indices whose counters the run depends on
        self.ident = ident

    def realise(self, T, F, b: Builder):
        counters = T.counters
        key = RunKey(self.ident, self.reads(F) if self.reads is not None else (),
                     tuple([counters[i] for i in self.reach]))
        frag = T.cached(key)
        if frag is None:
            sub = Builder(b.limit, b.source)
            yield from realise_pieces(T, self.pieces, F, sub)
            frag = sub.finish()
            T.keep(key, frag)
        else:
            T.stats["subtrees_skipped"] += 1
        b.fragment(frag, b.ctm, None)
        if frag.end is not None:
            b.ctm = then(b.ctm, frag.end)
