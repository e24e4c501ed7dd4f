"""Batched patching: the animated primitive statements of a body, patched together (thesis §3.4.4).

In: the live entries of one body (`traverse.Entry`), the realisation's lists.
Out: a `Plan` — the entries in patch order, with the primitive statements
whose only varying records are transforms grouped into `Batch`es by the
compiled expressions that make those records.

Why it is exact: within one activation of a body, a compiled expression
gives one value (primitive statements assign no variable, and a stretch of
them holds nothing else), so the statements of a batch all get the same
evaluated parameters. A batch evaluates its expressions once, makes the
records of every statement in it at once (cached by the parameters, like a
maker's records), and computes their world matrices in a few batched products
prefix·(((C·V1)·t)·V2…), where C is the product of each statement's constant
transforms before the first varying one, made when the plan is, the Vj the
matrices of the varying ones, shared by the whole batch, the t the constant
transforms after, and the prefix the body's placement and the statement's
current matrix — multiplied in the order a statement patched by itself
multiplies them (`Traversal.place_moved`), so both give the same matrices to
the bit; the statements of a batch have the same number of transforms. Errors come from the batch's first
statement, which is the first statement a fresh traversal would fail at.

Why it is needed: entry by entry, each animated cube of a 490,000-cube field
reads its piece, modifier list, makers and caches, scattered over a gigabyte
of compiled program, and the cache misses cost microseconds a cube.
"""

from __future__ import annotations

import numpy as np

from .fragments import PLACEMENT, Site, then
from .statements import PrimPiece
from .realisation import TRANSFORM, made_record

# a batch keeps the records of at most this many parameter values (as a maker does), and at
# most this many records in all: a batch of 5,000 statements keeps a dozen frames' worth
BATCH_CACHE_VALUES = 256
BATCH_CACHE_RECORDS = 65_536
_IDENTITY = np.eye(4)


class Slot:
    """One varying transform of the statements of a batch: where it stands in each, what makes it."""

    __slots__ = ("fn", "defaults", "type", "name", "first", "items", "positions")

    def __init__(self, off: int, maker) -> None:
        self.fn = maker.fn
        self.defaults = maker.defaults
        self.type = maker.type
        self.name = maker.name
        self.first = maker        # the first statement's maker: checks the parameters, reports errors
        self.items: list = []     # the item of each statement (records say which item made them)
        self.positions: list[int] = []  # each record's index in the body's records


class Batch:
    """Primitive statements of one body whose varying transforms are made by the same expressions."""

    __slots__ = ("slots", "prims", "head", "steps", "prefix", "size", "cache", "current", "limit")

    def __init__(self, slots: list[Slot], prims: list[int], head, steps: list, prefix) -> None:
        self.slots = slots
        self.prims = np.asarray(prims, dtype=np.intp)  # each statement's primitive, in the body's prims
        self.head = head          # (k, 4, 4): the constant transforms before the first varying one, or None
        self.steps = steps        # after it, in order: a slot's index (varying) or a (k, 4, 4) constant
        self.prefix = prefix      # (k, 4, 4): placement·current matrix of each statement, or None
        self.size = len(prims)
        self.cache: dict = {}     # parameters -> (records by slot, varying matrices)
        self.current = None       # what stands in the realisation now
        self.limit = max(1, min(BATCH_CACHE_VALUES, BATCH_CACHE_RECORDS // (self.size * len(slots))))

    def seed(self, R: list, rbase: int) -> None:
        """Take what stands in the realisation as the records of their parameters (the statements
        were evaluated at one instant, so each slot's records have the same parameters)."""
        records = [[R[rbase + i] for i in s.positions] for s in self.slots]
        key = tuple(recs[0].params for recs in records)
        self.current = self.cache[key] = (records, [recs[0].matrix for recs in records])

    def patch(self, T, F: list, at: Site) -> None:
        values = []
        for s in self.slots:
            params = s.fn(F, T)
            values.append(params + s.defaults if s.defaults else params)
        key = tuple(values)
        hit = self.cache.get(key)
        if hit is None:
            hit = self.make(values, T)
            if len(self.cache) >= self.limit:
                self.cache.clear()
            self.cache[key] = hit
        T.stats["records_evaluated"] += self.size * len(self.slots)
        if hit is self.current:
            return
        self.current = hit
        out, rbase, pbase = at.patch, at.rbase, at.pbase
        R, W = out.records, out.world
        records, matrices = hit
        for s, recs in zip(self.slots, records):
            for i, rec in zip(s.positions, recs):
                R[rbase + i] = rec
        rows = self.head
        for step in self.steps:
            m = matrices[step] if type(step) is int else step
            rows = np.matmul(rows, m) if rows is not None else np.broadcast_to(m, (self.size, 4, 4))
        if self.prefix is not None:
            rows = np.matmul(self.prefix, rows)
        where = self.prims + pbase if pbase else self.prims
        changed = (W[where] != rows).any(axis=(1, 2))
        if not changed.all():
            where, rows = where[changed], rows[changed]
        W[where] = rows
        for i in where.tolist():
            out.mark(i, PLACEMENT)

    def make(self, values: list, T) -> tuple:
        """The records of every statement for these parameters (checked once, by the first)."""
        records, matrices = [], []
        for s, params in zip(self.slots, values):
            first = s.first.build(params, T)
            params, m, stype, name = first.params, first.matrix, s.type, s.name
            recs = [first]
            recs += [made_record(TRANSFORM, name, params, item, stype, m) for item in s.items[1:]]
            T.stats["records_rebuilt"] += len(recs) - 1
            records.append(recs)
            matrices.append(m)
        return records, matrices


class Plan:
    """How to patch one body: its entries in order, some of them grouped into batches."""

    __slots__ = ("entries", "steps", "prefix", "batched")

    def __init__(self, entries: list, steps: list, prefix, batched: int) -> None:
        self.entries = entries    # the live entries it was made for
        self.steps = steps        # Entry (patched by its piece) or Batch, in order
        self.prefix = prefix      # the body's placement when it was made (folded into the batches)
        self.batched = batched    # how many statements are in batches

    def fits(self, entries: list, prefix) -> bool:
        if entries is not self.entries:
            return False
        if not self.batched or prefix is self.prefix:
            return True
        if prefix is None or self.prefix is None:
            return False
        return bool((prefix == self.prefix).all())


def batchable(e) -> tuple | None:
    """The key of a statement's batch, or None when its entry must be patched by itself."""
    p = e.piece
    if type(p) is not PrimPiece or p.cast is not None or p.mods is None:
        return None
    maker, mods = p.maker, p.mods
    if maker.const is None or maker.volatile or not mods.varying:
        return None
    key = []
    for off, m in mods.varying:
        if off >= mods.ntr or m.volatile or m.fn is None:
            return None  # a varying attribute: its look changes, which a batch does not report
        key.append((off, m.fn, m.type, m.defaults))
    return tuple(key), mods.ntr


def make_plan(entries: list, R: list, rbase: int, prefix) -> Plan:
    """Group each stretch of batchable statements by key (batches in order of their first member)."""
    steps: list = []
    stretch: dict = {}
    batched = 0

    def flush() -> None:
        nonlocal batched
        for members in stretch.values():
            if len(members) == 1:
                steps.append(members[0])  # alone: patched by itself, as cheaply
                continue
            steps.append(_batch(members, R, rbase, prefix))
            batched += len(members)
        stretch.clear()

    for e in entries:
        key = batchable(e)
        if key is None:
            flush()
            steps.append(e)
        else:
            stretch.setdefault(key, []).append(e)
    flush()
    return Plan(entries, steps, prefix, batched)


def _batch(members: list, R: list, rbase: int, prefix) -> Batch:
    mods0 = members[0].piece.mods
    slots = [Slot(off, m) for off, m in mods0.varying]
    slot_at = {off: j for j, (off, _) in enumerate(mods0.varying)}
    first, ntr = mods0.varying[0][0], mods0.ntr
    heads, consts = [], {j: [] for j in range(first + 1, ntr) if j not in slot_at}
    prims, prefixes = [], []
    for e in members:
        mods = e.piece.mods
        base = e.rec_off + 1
        for s, (off, m) in zip(slots, mods.varying):
            s.items.append(m.item)
            s.positions.append(base + off)
        trs = R[rbase + base:rbase + base + ntr]
        c = None
        for r in trs[:first]:  # (left to right, as `chain` multiplies them)
            c = then(c, r.matrix)
        heads.append(c)
        for j, stack in consts.items():
            stack.append(trs[j].matrix)
        prims.append(e.prim_off)
        prefixes.append(then(prefix, e.ctm))
    steps = [slot_at[j] if j in slot_at else np.array(consts[j]) for j in range(first, ntr)]
    batch = Batch(slots, prims, _stack(heads), steps, _stack(prefixes))
    batch.seed(R, rbase)
    return batch


def _stack(matrices: list):
    """(k, 4, 4) of the matrices (None for the identity), or None when all are the identity."""
    if all(m is None for m in matrices):
        return None
    return np.array([_IDENTITY if m is None else m for m in matrices])
