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
maker's records), and computes their world matrices in one batched product
prefix·C0·V1·C1·…, where the Cj are the products of each statement's constant
transforms, made when the plan is, and the Vj the matrices of the varying
ones, shared by the whole batch. Errors come from the batch's first
statement, which is the first statement a fresh traversal would fail at.

Why it is needed: entry by entry, each animated cube of a 490,000-cube field
reads its piece, modifier list, makers and caches, scattered over a gigabyte
of compiled program, and the cache misses cost microseconds a cube.
"""

from __future__ import annotations

import numpy as np

from .pieces import PLACEMENT, PrimPiece, then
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

    __slots__ = ("slots", "prims", "consts", "size", "cache", "current", "limit")

    def __init__(self, slots: list[Slot], prims: list[int], consts: list) -> None:
        self.slots = slots
        self.prims = np.asarray(prims, dtype=np.intp)  # each statement's primitive, in the body's prims
        self.consts = consts      # C0 .. Cn: (k, 4, 4) products of constant transforms, or None (identity)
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

    def patch(self, T, F, R, W, rbase: int, pbase: int, dirty: dict) -> None:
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
        records, matrices = hit
        for s, recs in zip(self.slots, records):
            for i, rec in zip(s.positions, recs):
                R[rbase + i] = rec
        rows = self.consts[0]
        for m, c in zip(matrices, self.consts[1:]):
            rows = np.matmul(rows, m)
            if c is not None:
                rows = np.matmul(rows, c)
        at = self.prims + pbase if pbase else self.prims
        changed = (W[at] != rows).any(axis=(1, 2))
        if not changed.all():
            at, rows = at[changed], rows[changed]
        W[at] = rows
        for i in at.tolist():
            dirty.setdefault(i, set()).add(PLACEMENT)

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
    return tuple(key)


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
    offsets = [off for off, _ in mods0.varying]
    # C0: prefix·(constant transforms before the first varying one); Cj: those after the j-th
    segments: list[list] = [[] for _ in range(len(offsets) + 1)]
    prims = []
    for e in members:
        mods = e.piece.mods
        base = e.rec_off + 1
        for s, (off, m) in zip(slots, mods.varying):
            s.items.append(m.item)
            s.positions.append(base + off)
        bounds = [0, *offsets, mods.ntr]
        for j in range(len(offsets) + 1):
            lo = bounds[j] + (1 if j else 0)
            c = then(prefix, e.ctm) if j == 0 else None
            for r in R[rbase + base + lo:rbase + base + bounds[j + 1]]:
                c = then(c, r.matrix)
            segments[j].append(c)
        prims.append(e.prim_off)
    consts = [None if all(c is None for c in seg) else
              np.array([_IDENTITY if c is None else c for c in seg]) for seg in segments]
    if consts[0] is None:
        consts[0] = np.broadcast_to(_IDENTITY, (len(members), 4, 4))
    batch = Batch(slots, prims, consts)
    batch.seed(R, rbase)
    return batch
