"""Traversal (thesis §4.5.1, §3.4.4): compiled pieces in, the realisation of an instant out.

A *fragment* is the realisation of a stretch of a body — a run of items, or
a whole model instance — as its records, its primitives, and their world
matrices relative to the stretch's start (`rel`, (n, 4, 4)), plus the change
of the current matrix it leaves behind (bare transforms). Fragments compose:
a body's fragment places each child fragment under the current matrix with
one batched matrix product. Records are values, so a fragment does not depend
on where it is placed, and it is cached under the inputs it was computed from:
the model, its arguments, the recursion counters of every model it can enter,
the enclosing variables it reads, and the time when it reads time.

Two ways to update:
- *rebuild*: traverse the description, taking every fragment whose inputs did
  not change from the cache (a subtree with no varying input is not visited);
- *patch*: when the shape of the scene is unchanged, step through the live
  realisation in step with the description and re-evaluate, in place, only the
  pieces that vary (each body fragment lists them as `entries`, with their
  offsets). This is the thesis's lazy traversal; it also yields an exact
  change report. Anything a patch cannot express (a record count that changes,
  a bare transform that moves the rest of its body) falls back to a rebuild.
  A body's animated primitive statements turned by the same compiled
  expression are patched together (`charli.kernel.batch`), and the world
  matrices of those patched one by one are computed together after the patch
  (`place_moved`): a million-record field updates in milliseconds.

Nesting is driven by an explicit stack of generators, never by the Python
call stack, so `max_depth` is a budget and never a RecursionError.
"""

from __future__ import annotations

import math

import numpy as np

from ..errors import CharliBudgetError, CharliError, CharliEvaluationError
from .batch import Batch, make_plan
from .collector import paused_collector
from .pieces import IDENTITY, PLACEMENT, budget_error
from .realisation import Record

_NO_REL = np.zeros((0, 4, 4))
_NO_REL.setflags(write=False)


class Fragment:
    __slots__ = ("records", "prims", "rel", "end", "entries", "passed")

    def __init__(self, records: list, prims: list, rel: np.ndarray, end, entries, passed: int = 0) -> None:
        self.records = records
        self.prims = prims
        self.rel = rel          # (len(prims), 4, 4): world matrices relative to the fragment's start
        self.end = end          # the current matrix it leaves behind (None: identity)
        self.entries = entries  # the pieces to re-evaluate when patching (bodies only), or None
        self.passed = passed    # pieces of the body that a patch passes over (they cannot change)


class Entry:
    """Where one re-evaluated piece of a body stands in the body's fragment, and what it made."""

    __slots__ = ("piece", "rec_off", "rec_len", "prim_off", "prim_len", "ctm", "ctm_after", "chain",
                 "child", "child_key", "patched", "live")

    def __init__(self, piece, rec_off: int, prim_off: int, ctm) -> None:
        self.piece = piece
        self.rec_off = rec_off
        self.prim_off = prim_off
        self.ctm = ctm
        self.rec_len = self.prim_len = 0
        self.ctm_after = self.chain = self.child = self.child_key = self.live = None
        self.patched = False

    def copy(self) -> "Entry":
        e = Entry(self.piece, self.rec_off, self.prim_off, self.ctm)
        e.rec_len, e.prim_len, e.ctm_after = self.rec_len, self.prim_len, self.ctm_after
        e.chain, e.child, e.child_key = self.chain, self.child, self.child_key
        return e

    def child_live(self) -> "Live":
        """The live copy of the child's entries (patching changes the copy, never the cached child)."""
        if self.live is None:
            self.live = Live(e.copy() for e in self.child.entries)
        return self.live


class Live(list):
    """The live entries of one body, with the plan a patch follows (`charli.kernel.batch`)."""

    __slots__ = ("plan",)

    def __init__(self, entries=()) -> None:
        super().__init__(entries)
        self.plan = None


def first_not_finite(rows: np.ndarray) -> int:
    """The index of the first matrix in `rows` (n, 4, 4) with a NaN or infinite entry, or -1.

    One sum over the rows first (a NaN or an infinity makes it one; without a temporary array):
    only when it is not finite are the rows looked at one by one (finite rows may overflow it).
    """
    if math.isfinite(rows.sum()):
        return -1
    bad = ~np.isfinite(rows).all(axis=(1, 2))
    return int(bad.argmax()) if bad.any() else -1


def not_finite(item, source) -> CharliEvaluationError:
    """DESIGN.md §8: a world matrix that is not finite is an error at the statement that made it."""
    span = (item.start, item.end) if item is not None else (None, None)
    return CharliEvaluationError("the transforms here make a world matrix that is not finite: its "
                                 "numbers overflow", source if item is not None else None, *span,
                                 hint="scale and translate by less (a coordinate beyond about 1e300 "
                                      "cannot be computed with)")


class Builder:
    """Collects one fragment: records, primitives and their relative world matrices."""

    __slots__ = ("records", "prims", "parts", "singles", "ctm", "limit", "source", "entries", "chain",
                 "child", "child_key", "passed", "placed")

    def __init__(self, limit: int, source, entries: list | None = None) -> None:
        self.records: list = []
        self.prims: list = []
        self.parts: list = []       # arrays of relative matrices, in order
        self.singles: list = []     # pending single matrices (flushed into parts)
        self.ctm = None             # current matrix relative to the fragment's start (None: identity)
        self.limit = limit
        self.source = source
        self.entries = entries      # recording the entries of a body, or None
        self.chain = self.child = self.child_key = None  # what the last piece made (for its entry)
        self.passed = 0
        self.placed: list = []      # (part index, fragment) of the fragments placed as they are

    def prim(self, rec: Record, m) -> None:
        self.records.append(rec)
        self.prims.append(rec)
        self.singles.append(IDENTITY if m is None else m)

    def flush(self) -> None:
        """The pending single matrices as one array of the fragment's, checked to be finite (they are
        the primitives' placements: a statement's transforms multiplied, or the current matrix)."""
        rows = np.array(self.singles)
        bad = first_not_finite(rows)
        if bad >= 0:
            raise not_finite(self.prims[len(self.prims) - len(rows) + bad].item, self.source)
        self.parts.append(rows)
        self.singles = []

    def fragment(self, frag: Fragment, m, item) -> None:
        if len(self.records) + len(frag.records) > self.limit:
            if item is None:  # (a run of statements: the one that made the record beyond the budget)
                item = frag.records[max(0, self.limit - len(self.records))].item
            raise budget_error(self.limit, item, self.source)
        if frag.prims:
            if self.singles:
                self.flush()
            if m is None:
                self.placed.append((len(self.parts), frag))
                self.parts.append(frag.rel)
            else:
                rows = np.matmul(m, frag.rel)
                bad = first_not_finite(rows)
                if bad >= 0:  # the placement of a model's instance (or of a run) overflowed
                    raise not_finite(item if item is not None else frag.prims[bad].item, self.source)
                self.parts.append(rows)
            self.prims += frag.prims
        self.records += frag.records

    def finish(self) -> Fragment:
        parts = self.parts
        if self.singles:
            self.flush()
        if not parts:
            rel = _NO_REL
        elif len(parts) == 1:
            rel = parts[0]
        else:
            rel = np.concatenate(parts)
            if self.placed:
                # the fragments placed as they are read their matrices from this one's from now on
                # (the same rows; every fragment's `rel` is only read): one copy of them, not two
                offsets = np.cumsum([0] + [len(p) for p in parts])
                for i, frag in self.placed:
                    frag.rel = rel[offsets[i]:offsets[i + 1]]
        return Fragment(self.records, self.prims, rel, self.ctm, self.entries, self.passed)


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


class Traversal:
    """The state of one kernel's traversals: context, caches across frames, the live realisation."""

    def __init__(self, program, settings) -> None:
        self.program = program
        self.settings = settings
        self.cnodes = program.cnodes
        self.time = 0.0
        self.frame = 0.0
        self.channels: dict = {}    # controller name -> channel -> value, for the instant realised
        self.channel_gen = 0        # changes whenever `channels` hold other values (part of time keys)
        self.counters: list[int] = [0] * len(program.cnodes)
        self.cache: dict = {}       # fragments used since the last rebuild
        self.previous: dict = {}    # fragments of the rebuild before: reused, or dropped after this one
        self.record_caches: dict[int, dict] = {}  # maker index -> records by parameters (varying makers)
        self.const_records: list = [None] * program.makers
        self.chain_caches: dict[int, dict] = {}   # modifier list index -> products by records
        self.const_mods: list = [None] * program.modifieds
        self.cast_caches = [{} for _ in range(program.casts)]
        self.stats: dict[str, int] = {}
        self.patch_depth = 0
        self.live: list[Entry] | None = None  # entries of the root body, as realised now
        self.live_counters: list[int] | None = None
        self.arrays = None                    # (records, prims, world) of the live realisation
        self.dirty: dict | None = None        # what the last update changed, when it was a patch
        self.frames: dict = {}                # (capture key, time) -> realised arrays, for replay
        self.kept = 0                         # records held by `cache`
        self.largest = 0                      # records of the largest fragment made
        self.frames_held = 0                  # records held by `frames`
        self.moved: list = []                 # primitives a patch moved: (index, prefix, transforms)

    # -------------------------------------------------------------------- caches
    def invalidate(self, nodes: set[int]) -> None:
        """Drop what may depend on these nodes: their cached bodies, and runs that reach or hold them."""
        info = self.program.run_info

        def stale(key) -> bool:
            if key[0] == "run":
                where, reach = info.get(key[1], (None, ()))
                return where is None or where in nodes or any(i in nodes for i in reach)
            return key[0] in nodes

        for table in (self.cache, self.previous):
            for key in [k for k in table if stale(k)]:
                del table[key]
        self.frames.clear()
        self.frames_held = 0
        self.kept = sum(len(f.records) for f in self.cache.values())
        program = self.program
        self.const_records += [None] * (program.makers - len(self.const_records))
        self.const_mods += [None] * (program.modifieds - len(self.const_mods))
        self.cast_caches += [{} for _ in range(program.casts - len(self.cast_caches))]
        self.live = None  # the shape may have changed: the next update rebuilds

    FRAMES_BUDGET = 4_000_000
    """How many records the replay memo may hold (references to shared records, plus world matrices)."""

    def remember(self, capture_key, time: float, records: list, prims: list, world) -> None:
        """Keep a frame realised from a capture, so showing it again replays it without a traversal.

        The realisation of a captured frame depends only on the description,
        the settings and the capture, and an edit or a new capture drops the
        memo (`invalidate`, a new `Traversal`). Oldest frames go first beyond
        `FRAMES_BUDGET` records.
        """
        key = (capture_key, time)
        if key in self.frames or len(records) > self.FRAMES_BUDGET:
            return
        while self.frames and self.frames_held + len(records) > self.FRAMES_BUDGET:
            old = self.frames.pop(next(iter(self.frames)))
            self.frames_held -= len(old[0])
        self.frames[key] = (list(records), list(prims), np.array(world))  # copies: patches write in place
        self.frames_held += len(records)

    KEEP_SLACK = 100_000
    """Records the fragment cache may hold beyond `KEEP_FACTOR` times the largest fragment seen."""

    KEEP_FACTOR = 4

    def keep(self, key, frag: Fragment) -> None:
        """Cache a fragment, within a budget of records proportional to the largest fragment made.

        A scene reuses what it caches at most a few times over (the H fractal's
        levels add up to twice its whole), but a chain nested 10,000 deep would
        cache every suffix of itself — quadratic memory. Beyond the budget the
        fragments cached first go first: those are the inner ones, which the
        outer ones made since contain (an evicted fragment is rebuilt if it is
        needed again: correct, only slower).
        """
        n = len(frag.records)
        if n > self.largest:
            self.largest = n
        budget = self.KEEP_FACTOR * self.largest + self.KEEP_SLACK
        cache = self.cache
        while cache and self.kept + n > budget:
            old = cache.pop(next(iter(cache)))
            self.kept -= len(old.records)
        cache[key] = frag
        self.kept += n

    def cached(self, key):
        frag = self.cache.get(key)
        if frag is None:
            frag = self.previous.pop(key, None)
            if frag is not None:
                self.cache[key] = frag
                self.kept += len(frag.records)
        return frag

    # -------------------------------------------------------------------- updates
    def run(self, time: float, frame: float):
        """Bring the realisation to an instant: patch it in place if possible, else rebuild it.

        Returns (records, prims, world, patched). The cyclic garbage collector is paused meanwhile
        (`paused_collector`), and NumPy's warnings of overflow are silenced: a matrix that overflows
        is found where it is made and is an error of the statement (DESIGN.md §8), not a warning.
        """
        with paused_collector(), np.errstate(over="ignore", invalid="ignore"):
            return self._run(time, frame)

    def _run(self, time: float, frame: float):
        self.time = time
        self.frame = frame
        self.stats = {"records_evaluated": 0, "records_rebuilt": 0, "subtrees_skipped": 0,
                      "instances": 0, "casts_performed": 0, "patched": 0,
                      "statements_batched": 0}
        counters = self.counters
        try:
            for cn in self.program.cnodes:
                counters[cn.index] = cn.initial_counter(self)
            if self.live is not None and counters == self.live_counters:
                records, prims, world = self.arrays
                dirty: dict = {}
                self.stats["subtrees_skipped"] += self.live_passed
                self.moved = []
                ok = self.patch_body(self.live, self.root_activation(), records, prims, world, 0, 0, None, dirty)
                if ok:
                    self.place_moved(world, dirty)
                    # a placement the patch made that is not finite: the rebuild finds where
                    ok = not dirty or first_not_finite(world[np.fromiter(dirty, np.intp, len(dirty))]) < 0
                if ok:
                    self.dirty = dirty
                    self.stats["patched"] = 1
                    if len(self.cache) > 4 * self.cache_floor:
                        self.rotate()
                    return records, prims, world, True
                for cn in self.program.cnodes:  # a failed patch may have left counters mid-way
                    counters[cn.index] = cn.initial_counter(self)
            self.live = None
            frag = self.drive(self.program.root.body_generator(self, self.root_activation()))
        except CharliError as err:
            self.live = None  # a patch that failed half way leaves nothing to patch from
            if err.frame is None:
                err.frame = int(frame)
            raise
        self.rotate()
        world = np.array(frag.rel)  # owned and writable: patches write into it
        self.arrays = (frag.records, frag.prims, world)
        self.live = Live(e.copy() for e in frag.entries)
        self.live_passed = frag.passed
        self.live_counters = list(counters)
        self.dirty = None
        return frag.records, frag.prims, world, False

    def rotate(self) -> None:
        self.previous = self.cache
        self.cache = {}
        self.kept = 0
        self.cache_floor = max(1000, len(self.previous))

    cache_floor = 1000

    def root_activation(self) -> list:
        root = self.program.root
        F = [None] + [0.0] * (root.nslots - 1)
        for slot, fn in root.var_inits:
            F[slot] = fn(F, self)
        return F

    def patch_body(self, entries: "Live", F, R, P, W, rbase: int, pbase: int, M, dirty: dict) -> bool:
        """Re-evaluate a body's entries in place, following its plan (the animated primitive
        statements in batches); False when the body has to be rebuilt."""
        plan = entries.plan
        if plan is None or not plan.fits(entries, M):
            plan = entries.plan = make_plan(entries, R, rbase, M)
        for step in plan.steps:
            if type(step) is Batch:
                step.patch(self, F, R, W, rbase, pbase, dirty)
                self.stats["statements_batched"] += step.size
            elif not step.piece.patch(self, step, F, R, P, W, rbase, pbase, M, dirty):
                return False
        return True

    def place_moved(self, W: np.ndarray, dirty: dict) -> None:
        """The world matrices of the primitives a patch moved, in a few batched products.

        Each queued primitive is (index, prefix, transform records in emission
        order): its world matrix is prefix·t1·t2·…, as a fresh traversal
        composes it. Only rows that differ are written and reported.
        """
        moved, self.moved = self.moved, []
        if not moved:
            return
        groups: dict = {}
        for q in moved:
            groups.setdefault((len(q[2]), q[1] is None), []).append(q)
        for (n, bare), group in groups.items():
            rows = np.array([q[2][0].matrix for q in group])
            for j in range(1, n):
                rows = np.matmul(rows, np.array([q[2][j].matrix for q in group]))
            if not bare:
                rows = np.matmul(np.array([q[1] for q in group]), rows)
            at = np.fromiter([q[0] for q in group], dtype=np.intp, count=len(group))
            changed = (W[at] != rows).any(axis=(1, 2))
            if changed.all():
                W[at] = rows
            else:
                at, rows = at[changed], rows[changed]
                W[at] = rows
            for i in at.tolist():
                dirty.setdefault(i, set()).add(PLACEMENT)

    def drive(self, gen) -> Fragment:
        """Run body generators on an explicit stack; each yield asks for a model instance's body."""
        stack = [gen]
        send = None
        max_depth = self.settings.max_depth
        while True:
            try:
                request = stack[-1].send(send)
            except StopIteration as stop:
                stack.pop()
                if not stack:
                    return stop.value
                send = stop.value
                continue
            cnode, frame_record, item = request
            if len(stack) > max_depth:
                raise CharliBudgetError(
                    f"models nest more than max_depth ({max_depth:,}) levels deep here",
                    self.program.source, item.start, item.end,
                    hint="a recursion's limit may be too high; raise the kernel's max_depth if it is meant")
            stack.append(cnode.body_generator(self, frame_record))
            send = None
