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

    __slots__ = ("varies", "descends", "realise", "item", "span", "source", "entry", "env")

    def setup(self, pieces: list, varies: bool, item, span, source, env: tuple) -> None:
        self.varies = varies
        self.env = env  # (f(F) -> the values of the slots, the slots) of the body's `Entry.env`
        self.descends = any(p.descends for p in pieces)
        self.realise = self.realise_nested if self.descends else self.realise_flat
        self.item = item
        self.span = span
        self.source = source
        self.entry = False

    def realise_flat(self, T, F, b: Builder) -> None:
        choice = self.choose(F, T)
        if self.varies:
            sub = b.block()
            self.fill_flat(T, F, sub, choice)
            self.keep(b, sub, choice)
        else:
            self.fill_flat(T, F, b, choice)

    def realise_nested(self, T, F, b: Builder):
        choice = self.choose(F, T)
        if self.varies:
            sub = b.block()
            yield from self.fill(T, F, sub, choice)
            self.keep(b, sub, choice)
        else:
            yield from self.fill(T, F, b, choice)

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
            frag = e.child
            if not frag.entries:
                T.stats["subtrees_skipped"] += 1
                return True
            T.stats["subtrees_skipped"] += frag.passed
            return T.patch_body(e.child_live(), F, at.inside(e.rec_off, e.prim_off, then(at.placement, e.ctm)))
        # another branch, or other bounds: realise the block again, and write it in place when it
        # has the same shape and leaves the same current matrix and attributes behind
        b = Builder(T.settings.max_records, T.program.source, [], *self.env)
        if self.descends:
            T.drive(self.fill(T, F, b, choice))
        else:
            self.fill_flat(T, F, b, choice)
        frag = b.finish()
        if len(frag.records) != e.rec_len or len(frag.prims) != e.prim_len or not same_matrix(frag.end, e.child.end):
            return False
        out = at.patch
        R, P, W = out.records, out.prims, out.world
        r0, p0 = at.rbase + e.rec_off, at.pbase + e.prim_off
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

    def choose(self, F, T) -> bool:
        v = self.cond(F, T)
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
    """`for i = a to b ... end`: the body once for each whole number from a to b."""

    __slots__ = ("first", "last", "slot", "body")

    def __init__(self, first, last, slot: int, body: list, span, source, varies: bool, item, env: tuple) -> None:
        self.first = first
        self.last = last
        self.slot = slot
        self.body = body
        self.setup(body, varies, item, span, source, env)

    def choose(self, F, T) -> tuple[int, int]:
        """The whole numbers the loop runs over, (first, last)."""
        a, z = self.first(F, T), self.last(F, T)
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
        if b.entries is not None:
            for i in range(lo, hi + 1):
                F[slot] = float(i)
                yield from realise_body(T, body, F, b)
        else:
            for i in range(lo, hi + 1):
                F[slot] = float(i)
                yield from realise_pieces(T, body, F, b)

    def fill_flat(self, T, F, b: Builder, choice: tuple[int, int]) -> None:
        body, slot = self.body, self.slot
        lo, hi = choice
        if b.entries is not None:
            for i in range(lo, hi + 1):
                F[slot] = float(i)
                note_body(T, body, F, b)
        else:
            for i in range(lo, hi + 1):
                F[slot] = float(i)
                for p in body:
                    p.realise(T, F, b)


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
        return RunKey(self.ident, self.reads(F) if self.reads is not None else (),
                      tuple([counters[i] for i in self.reach]))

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
