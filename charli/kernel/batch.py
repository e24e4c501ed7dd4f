"""Batched patching: the animated primitive statements of a body, patched together (thesis §3.4.4).

In: the live entries of one body (`fragments.Entry`), the realisation's lists.
Out: a `Plan` — the entries in patch order, with the primitive statements
whose only varying records are transforms grouped into `Batch`es by the
compiled expressions that make those records; one statement in many
iterations of a loop whose expressions read the loop variables into a
`VectorBatch` (evaluated over all iterations at once); and the instances of
one model statement in many iterations, which get the same arguments for the
parameters that vary, into an `InstanceBatch`.

Why it is exact: within one activation of a body, a compiled expression
that reads no loop variable gives one value (primitive statements assign no
variable, and a stretch of them holds nothing else; the entries of a loop's
iterations differ only in the values of the body's `env` bindings, which
such an expression does not read), so the statements of a batch all get the
same evaluated parameters. A batch evaluates its expressions once, makes the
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

from ..errors import CharliError
from .fragments import PLACEMENT, Site, then
from .blocks import LoopMark
from .instances import InstancePiece
from .statements import PrimPiece
from .vector import Unvectorised
from .realisation import TRANSFORM, made_record

# a batch keeps the records of at most this many parameter values (as a maker does), and at
# most this many records in all: a batch of 5,000 statements keeps a dozen frames' worth
BATCH_CACHE_VALUES = 256
BATCH_CACHE_RECORDS = 65_536
_IDENTITY = np.eye(4)


class Slot:
    """One varying transform of the statements of a batch: where it stands in each, what makes it."""

    __slots__ = ("fn", "defaults", "type", "name", "first", "items", "positions", "distinct")

    def __init__(self, off: int, maker) -> None:
        self.fn = maker.fn
        self.defaults = maker.defaults
        self.type = maker.type
        self.name = maker.name
        self.first = maker        # the first statement's maker: checks the parameters, reports errors
        self.items: list = []     # the item of each statement (records say which item made them)
        self.positions: list[int] = []  # each record's index in the body's records
        self.distinct = True      # each statement is another item (not one item in many iterations)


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
        dirty = out.dirty
        for i in where.tolist():
            dirty.setdefault(i, set()).add(PLACEMENT)

    def make(self, values: list, T) -> tuple:
        """The records of every statement for these parameters (checked once, by the first)."""
        records, matrices = [], []
        for s, params in zip(self.slots, values):
            first = s.first.build(params, T)
            params, m, stype, name = first.params, first.matrix, s.type, s.name
            recs = [first]
            if s.distinct:
                recs += [made_record(TRANSFORM, name, params, item, stype, m) for item in s.items[1:]]
                T.stats["records_rebuilt"] += len(recs) - 1
            else:  # the statement of one item in many iterations of a loop: one record for them all
                made = {id(first.item): first}
                for item in s.items[1:]:
                    rec = made.get(id(item))
                    if rec is None:
                        rec = made[id(item)] = made_record(TRANSFORM, name, params, item, stype, m)
                    recs.append(rec)
                T.stats["records_rebuilt"] += len(made) - 1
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


def batchable(e):
    """The key of a statement's batch, or None when its entry must be patched by itself: the
    expressions of its varying transforms (a `Batch`), or, when they read a loop variable, the
    statement itself (a `VectorBatch` of its iterations)."""
    p = e.piece
    if type(p) is not PrimPiece or p.cast is not None or p.mods is None:
        return None
    maker, mods = p.maker, p.mods
    if maker.varies or maker.volatile or not mods.varying:
        return None
    key = []
    lanes = False
    for off, m in mods.varying:
        if off >= mods.ntr or m.volatile or m.fn is None:
            return None  # a varying attribute: its look changes, which a batch does not report
        key.append((off, m.fn, m.type, m.defaults))
        lanes = lanes or bool(m.lanes)
    if lanes:
        return p if e.env is not None else None
    return tuple(key), mods.ntr


def make_plan(entries, R: list, rbase: int, prefix) -> Plan:
    """Group each stretch of batchable statements by key (batches in order of their first member)."""
    steps: list = []
    stretch: dict = {}
    batched = 0

    def flush() -> None:
        nonlocal batched
        for key, members in stretch.items():
            if len(members) == 1:
                steps.append(members[0])  # alone: patched by itself, as cheaply
                continue
            if type(key) is PrimPiece:  # one statement in many iterations of its loops
                steps.append(VectorBatch(key, members, entries.slots, R, rbase))
            elif type(key) is InstancePiece:  # instances of one statement in many iterations
                batch = instance_batch(key, members, R, rbase, prefix)
                if batch is None:
                    steps.extend(members)
                    continue
                steps.append(batch)
            else:
                steps.append(_batch(members, R, rbase, prefix))
            batched += len(members)
        stretch.clear()

    for e in entries:
        if type(e.piece) is LoopMark:
            continue  # (nothing to patch: where a loop starts, for edits inside it)
        key = batchable(e)
        if key is None:
            key = instance_batchable(e)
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
    for s in slots:
        s.distinct = len(set(map(id, s.items))) == len(s.items)
    steps = [slot_at[j] if j in slot_at else np.array(consts[j]) for j in range(first, ntr)]
    batch = Batch(slots, prims, _stack(heads), steps, _stack(prefixes))
    batch.seed(R, rbase)
    return batch


def _stack(matrices: list):
    """(k, 4, 4) of the matrices (None for the identity), or None when all are the identity."""
    if all(m is None for m in matrices):
        return None
    return np.array([_IDENTITY if m is None else m for m in matrices])


class VectorBatch:
    """One primitive statement in many iterations of its loops, whose varying transforms read the
    loop variables (`rotatey(time * 90 * (i % 10 = 5))`): each transform's parameters evaluated for
    every iteration at once (`charli.kernel.vector`) or, where NumPy cannot give the scalar code's
    values to the bit, iteration by iteration; only the iterations whose parameters changed get a
    new record (shared by those that agree), and only their world matrices are computed again
    (`Traversal.place_moved`). A patch that would fail here returns False: the rebuild that
    follows reports the error a fresh traversal reports.
    """

    __slots__ = ("piece", "members", "size", "slots", "current", "ntr")

    def __init__(self, piece, members: list, env_slots: tuple, R: list, rbase: int) -> None:
        self.piece = piece
        self.members = members
        self.size = len(members)
        self.ntr = piece.mods.ntr
        self.slots = []     # (offset among the modifiers, maker, lane arrays or lane positions)
        self.current = []   # for each slot: the parameters standing in the realisation
        for off, m in piece.mods.varying:
            where = tuple(env_slots.index(s) for s in m.lanes)
            params = [R[rbase + e.rec_off + 1 + off].params for e in members]
            n = len(m.defaults)
            given = [p[:len(p) - n] if n else p for p in params]
            columns = _columns(given) if m.vector is not None else None
            if columns is not None:
                lanes = tuple(np.array([e.env[k] for e in members]) for k in where)
                self.slots.append((off, m, lanes))
                self.current.append(columns)
            else:
                self.slots.append((off, m, where))
                self.current.append(given)

    def patch(self, T, F: list, at: Site) -> bool:
        out = at.patch
        R = out.records
        rbase = at.rbase
        members = self.members
        moved: set = set()
        try:
            for j, (off, maker, lanes) in enumerate(self.slots):
                if type(lanes[0] if lanes else None) is np.ndarray:
                    changed, params_of = self.vector(j, maker, lanes, F, T)
                else:
                    changed, params_of = self.scalar(j, maker, lanes, F, T)
                if not changed:
                    continue
                for i in changed:
                    rec = maker.cached(params_of(i), T, share=True)
                    pos = rbase + members[i].rec_off + 1 + off
                    if R[pos] is not rec:
                        R[pos] = rec
                        moved.add(i)
        except (CharliError, Unvectorised):
            return False
        T.stats["records_evaluated"] += self.size * len(self.slots)
        ntr, M, pbase = self.ntr, at.placement, at.pbase
        for i in sorted(moved):
            e = members[i]
            base = rbase + e.rec_off + 1
            out.moved.append((pbase + e.prim_off, then(M, e.ctm), R[base:base + ntr]))
        return True

    def vector(self, j: int, maker, lanes: tuple, F, T):
        """(iterations whose parameters changed, their parameters by iteration) from one evaluation."""
        with np.errstate(all="ignore"):
            values = maker.vector(F, T, *lanes)
        old = self.current[j]
        mask = None
        for v, o in zip(values, old):
            if type(v) is np.ndarray or type(o) is np.ndarray:
                d = v != o
            elif type(v) is not type(o) or v != o:
                d = True
            else:
                continue
            mask = d if mask is None else mask | d
        if mask is None:
            return (), None
        self.current[j] = [v if type(v) is not np.float64 else float(v) for v in values]
        changed = range(self.size) if mask is True else np.flatnonzero(mask).tolist()
        defaults = maker.defaults

        def params_of(i: int) -> tuple:
            return tuple(float(v[i]) if type(v) is np.ndarray else v for v in values) + defaults
        return changed, params_of

    def scalar(self, j: int, maker, where: tuple, F, T):
        """(iterations whose parameters changed, their parameters by iteration), one after another."""
        fn, old = maker.fn, self.current[j]
        slots = [maker.lanes[k] for k in range(len(where))]
        if not where:  # reads no loop variable: one value for every iteration
            value = fn(F, T)
            changed = [i for i, o in enumerate(old) if o != value]
            self.current[j] = [value] * self.size
            defaults = maker.defaults
            return changed, lambda i: value + defaults
        new = []
        for e in self.members:
            env = e.env
            for s, k in zip(slots, where):
                F[s] = env[k]
            new.append(fn(F, T))
        changed = [i for i, (v, o) in enumerate(zip(new, old)) if v != o]
        self.current[j] = new
        defaults = maker.defaults
        return changed, lambda i: new[i] + defaults


def _columns(params: list) -> list | None:
    """The parameters of many iterations as columns: an array where they are numbers, the value
    where all iterations agree on one; None when a column is neither."""
    out = []
    for k in range(len(params[0])):
        col = [p[k] for p in params]
        if all(type(x) is float for x in col):
            out.append(np.array(col))
        elif all(x == col[0] for x in col):
            out.append(col[0])
        else:
            return None
    return out


class InstanceBatch:
    """Instances of one model statement in many iterations of its loops (`tile(i, j, {...})`) that
    get the same arguments for the model's parameters that vary: those arguments are evaluated
    once, and the animated primitive statements of every instance's body are patched as `Batch`es
    (evaluated once, in one activation record made with them: the statements read no other slot).
    Nothing is done in a frame that gives the same arguments again.
    """

    __slots__ = ("piece", "members", "size", "vals", "args", "batches", "passed")

    def __init__(self, piece, members: list, batches: list, vals: tuple, args: tuple, passed: int) -> None:
        self.piece = piece
        self.members = members
        self.size = sum(b.size for b in batches)
        self.vals = vals          # the varying arguments the realisation shows
        self.args = args          # the first instance's arguments (its others are for its own slots)
        self.batches = batches
        self.passed = passed      # the pieces of the bodies a patch passes over

    def patch(self, T, F: list, at: Site) -> None:
        piece = self.piece
        positions, fn, _ = piece.vary
        vals = fn(F, T)
        T.stats["records_evaluated"] += 2 * len(self.members)
        T.stats["subtrees_skipped"] += self.passed
        if vals == self.vals:
            return
        self.vals = vals
        args = list(self.args)
        for i, v in zip(positions, vals):
            args[i] = v
        cn = piece.cnode
        Fc = cn.activation(piece.static(F), tuple(args), T)
        counters = T.counters
        counters[cn.index] -= 1
        try:
            for b in self.batches:
                b.patch(T, Fc, at)
        finally:
            counters[cn.index] += 1
        for e in self.members:
            e.patched = True  # the live realisation is no longer the cached child's


def instance_batchable(e):
    """The key of an instance's batch (its statement), or None when it is patched by itself."""
    p = e.piece
    if type(p) is not InstancePiece or p.vary is None or p.vary[2] or p.cast is not None:
        return None
    if p.mods is not None and p.mods.varying:
        return None  # it moves as a whole
    if not p.cnode.memo or e.child is None or e.child.entries is None or e.child_key is None:
        return None
    return p


def instance_batch(piece, members: list, R: list, rbase: int, prefix) -> InstanceBatch | None:
    """The batch of instances of `piece`, or None when a statement of their bodies that a patch
    evaluates is not one a `Batch` can take with the arguments they share."""
    shared = {i + 1 for i in piece.vary[0]}  # the slots of the parameters that vary
    nrec = piece.mods.count if piece.mods is not None else 0
    inside: dict = {}
    passed = 0
    for e in members:
        passed += e.child.passed
        lead = then(e.ctm, e.chain)
        for c in e.child_live():
            if type(c.piece) is LoopMark:
                continue
            key = batchable(c)
            if type(key) is not tuple:
                return None
            mods = c.piece.mods
            if any(not (m.reads <= shared) for _, m in mods.varying):
                return None  # it reads a slot of its own instance
            v = c.copy()  # the statement where it stands in this body
            v.rec_off = e.rec_off + 1 + nrec + c.rec_off
            v.prim_off = e.prim_off + c.prim_off
            v.ctm = then(lead, c.ctm)
            inside.setdefault(key, []).append(v)
    if not inside:
        return None
    batches = [_batch(vs, R, rbase, prefix) for vs in inside.values()]
    args = members[0].child_key.args
    vals = tuple(args[i] for i in piece.vary[0])
    return InstanceBatch(piece, members, batches, vals, args, passed)
