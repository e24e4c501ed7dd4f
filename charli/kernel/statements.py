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

Blocks (`if`, `for`) are in `charli.kernel.blocks`, model instances in
`charli.kernel.instances`, casts and model consumers in `charli.kernel.casts`.
"""

from __future__ import annotations

from ..errors import CharliError
from .fragments import GEOMETRY, LOOK, Builder, Entry, RunKey, Site, budget_error, then
from .realisation import POP, PUSH, Record, mark
from .records import Modified, RecordMaker, expr_span


_new_tuple = tuple.__new__  # (a named tuple made as the tuple it is: its constructor is Python code)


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
    """Realise a body's pieces, noting an entry for each piece that a patch must re-evaluate
    (with the values of the body's loop variables then: `Entry.env`)."""
    entries, env = b.entries, b.env
    for p in pieces:
        if p.entry:
            e = Entry(p, len(b.records), len(b.prims), b.ctm, env(F) if env is not None else None)
            b.chain = b.child = b.child_key = b.choice = None
            if p.descends:
                yield from p.realise(T, F, b)
            else:
                p.realise(T, F, b)
            e.rec_len = len(b.records) - e.rec_off
            e.prim_len = len(b.prims) - e.prim_off
            e.ctm_after, e.chain, e.child, e.child_key, e.choice = b.ctm, b.chain, b.child, b.child_key, b.choice
            entries.append(e)
        else:
            b.passed += 1
            if p.descends:
                yield from p.realise(T, F, b)
            else:
                p.realise(T, F, b)


def note_body(T, pieces: list, F, b: Builder) -> None:
    """`realise_body` for pieces none of which descends: a plain call, not a generator (a `for` of
    ten thousand iterations calls it ten thousand times)."""
    entries, env = b.entries, b.env
    for p in pieces:
        if p.entry:
            e = Entry(p, len(b.records), len(b.prims), b.ctm, env(F) if env is not None else None)
            b.chain = b.child = b.child_key = b.choice = None
            p.realise(T, F, b)
            e.rec_len = len(b.records) - e.rec_off
            e.prim_len = len(b.prims) - e.prim_off
            e.ctm_after, e.chain, e.child, e.child_key, e.choice = b.ctm, b.chain, b.child, b.child_key, b.choice
            entries.append(e)
        else:
            b.passed += 1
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
        if maker.varies or maker.volatile:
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

    __slots__ = ("fn", "up", "slot", "entry", "item", "source")

    def __init__(self, fn, up: int, slot: int, item, source) -> None:
        self.fn = fn
        self.up = up
        self.slot = slot
        self.entry = True  # its effect must be repeated whenever the body is patched
        self.item = item      # the `Assign`, and the source, to place an error of its value
        self.source = source

    def realise(self, T, F, b) -> None:
        try:
            value = self.fn(F, T)
        except CharliError as err:
            raise err.placed(self.source, *expr_span(self.item.value, (self.item.start, self.item.end))) from None
        target = F
        for _ in range(self.up):
            target = target[0]
        target[self.slot] = value

    def patch(self, T, e: Entry, F: list, at: Site) -> bool:
        self.realise(T, F, None)
        return True


class RunPiece(Piece):
    """A run of items whose realisation cannot change with time: realised once per distinct input."""

    __slots__ = ("pieces", "reads", "reach", "ident", "descends", "realise")

    def __init__(self, pieces: list, reads, reach: tuple, ident: int) -> None:
        self.pieces = pieces
        self.reads = reads      # f(F) -> tuple of the values the run reads, or None
        self.reach = reach      # node indices whose counters the run depends on
        self.ident = ident
        self.descends = any(p.descends for p in pieces)
        self.realise = self.realise_nested if self.descends else self.realise_flat

    def key(self, T, F) -> RunKey:
        counters = T.counters
        return _new_tuple(RunKey, (self.ident, self.reads(F) if self.reads is not None else (),
                                   tuple([counters[i] for i in self.reach])))

    def realise_nested(self, T, F, b: Builder):
        key = self.key(T, F)
        frag = T.cached(key)
        if frag is None:
            sub = Builder(b.limit, b.source)
            yield from realise_pieces(T, self.pieces, F, sub)
            frag = sub.finish()
            T.keep(key, frag)
        else:
            T.stats["subtrees_skipped"] += 1
        self.place(b, frag)

    def realise_flat(self, T, F, b: Builder) -> None:
        key = self.key(T, F)
        frag = T.cached(key)
        if frag is None:
            sub = Builder(b.limit, b.source)
            for p in self.pieces:
                p.realise(T, F, sub)
            frag = sub.finish()
            T.keep(key, frag)
        else:
            T.stats["subtrees_skipped"] += 1
        self.place(b, frag)

    @staticmethod
    def place(b: Builder, frag) -> None:
        b.fragment(frag, b.ctm, None)
        if frag.end is not None:
            b.ctm = then(b.ctm, frag.end)
