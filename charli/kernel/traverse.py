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
  change report. The entries of a `for` are the body's own, one for each
  iteration of each animated piece, noted with the loop variables' values of
  their iteration (`Entry.env`, written back before the piece is patched);
  a block whose condition or bounds vary is an entry with a fragment of its
  own, and one that changes size is spliced into the live realisation
  (`Patch.splice`, `patch_after_splice`). What a patch cannot express (a bare
  transform that moves the rest of its body, a bare attribute a splice would
  carry past its block) falls back to a rebuild. A body's animated primitive
  statements turned by the same compiled expression are patched together,
  across the iterations of its loops too, and a statement whose expression
  reads the loop variables is evaluated over all its iterations at once
  (`charli.kernel.batch`); the world matrices of those patched one by one are
  computed together after the patch (`place_moved`): a million-record field
  updates in milliseconds, written out or as a loop.

The instant is an argument: `run(instant, channels)` realises the `Instant`
it is given (the kernel's, or one a controller reads), and nothing is
restored afterwards. A patch writes through a `Patch` (the live arrays and
the change report) at each body's `Site` (`charli.kernel.fragments`).

Nesting is driven by an explicit stack of generators, never by the Python
call stack, so `max_depth` is a budget and never a RecursionError.
"""

from __future__ import annotations

import numpy as np

from ..errors import CharliBudgetError, CharliError
from .batch import Batch, InstanceBatch, VectorBatch, make_plan
from .collector import paused_collector
from .fragments import PLACEMENT, Fragment, Instant, Live, Patch, RunKey, Site, first_not_finite
from .loopedit import apply_swaps
from .realisation import Changes


class Traversal:
    """The state of one kernel's traversals: context, caches across frames, the live realisation."""

    def __init__(self, program, settings) -> None:
        self.program = program
        self.settings = settings
        self.cnodes = program.cnodes
        # the instant being realised, as compiled code reads it (`C.time`, `C.frame`, `C.channels`):
        # set from the `Instant` a run is given, for that run
        self.instant = Instant(0.0, 0)
        self.time = 0.0
        self.frame = 0.0
        self.channels: dict = {}    # controller name -> channel -> value, for the instant realised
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
        self.live: list | None = None         # entries of the root body, as realised now
        self.live_counters: list[int] | None = None
        self.arrays = None                    # (records, prims, world) of the live realisation
        self.dirty: dict | None = None        # what the last update changed, when it was a patch
        self.spliced = None                   # its change report, when that patch spliced blocks
        self.patch_failed = False             # the last run began a patch that failed, then rebuilt
        self.frames: dict = {}                # instant -> realised arrays, for replay
        self.kept = 0                         # records held by `cache`
        self.largest = 0                      # records of the largest fragment made
        self.frames_held = 0                  # records held by `frames`
        # statements swapped inside loops since the last update, to write into the live realisation
        # before it is patched (`charli.kernel.loopedit`)
        self.swaps: list = []

    # -------------------------------------------------------------------- caches
    def invalidate(self, nodes: set[int], keep_live: bool = False) -> None:
        """Drop what may depend on these nodes: their cached bodies, and runs that reach or hold them.
        `keep_live`: the shape of the live realisation stands (only statements inside loops were
        swapped, `swaps`): the next update patches it."""
        info = self.program.run_info
        kept = self.program.kept_runs  # (runs of untouched items a recompile kept: their fragments stand)

        def stale(key) -> bool:
            if type(key) is RunKey:
                where, reach = info.get(key.run, (None, ()))
                return where is None or (where in nodes and key.run not in kept) or any(i in nodes for i in reach)
            return key.node in nodes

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
        if not keep_live:
            self.live = None  # the shape may have changed: the next update rebuilds
            self.swaps = []

    FRAMES_BUDGET = 4_000_000
    """How many records the replay memo may hold (references to shared records, plus world matrices)."""

    def remember(self, instant: Instant, records: list, prims: list, world) -> None:
        """Keep a frame realised from a capture, so showing it again replays it without a traversal.

        The realisation of a captured frame depends only on the description,
        the settings and the capture (which the instant's key names), and an
        edit or a new capture drops the memo (`invalidate`, a new `Traversal`).
        Oldest frames go first beyond `FRAMES_BUDGET` records.
        """
        if instant in self.frames or len(records) > self.FRAMES_BUDGET:
            return
        while self.frames and self.frames_held + len(records) > self.FRAMES_BUDGET:
            old = self.frames.pop(next(iter(self.frames)))
            self.frames_held -= len(old[0])
        self.frames[instant] = (list(records), list(prims), np.array(world))  # copies: patches write in place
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
    def run(self, instant: Instant, channels: dict | None = None):
        """Bring the realisation to an instant: patch it in place if possible, else rebuild it.

        `channels`: the controllers' values for the instant (controller name ->
        channel -> value), which `instant.key` names. Returns (records, prims,
        world, patched). The cyclic garbage collector is paused meanwhile
        (`paused_collector`), and NumPy's warnings of overflow are silenced: a
        matrix that overflows is found where it is made and is an error of the
        statement (DESIGN.md §8), not a warning.
        """
        with paused_collector(), np.errstate(over="ignore", invalid="ignore"):
            return self._run(instant, channels if channels is not None else {})

    def _run(self, instant: Instant, channels: dict):
        self.instant = instant
        self.patch_failed = False
        self.time, self.frame, self.channels = instant.time, float(instant.frame), channels
        self.stats = {"records_evaluated": 0, "records_rebuilt": 0, "subtrees_skipped": 0,
                      "instances": 0, "casts_performed": 0, "patched": 0,
                      "statements_batched": 0, "spliced": 0, "swapped": 0}
        counters = self.counters
        try:
            for cn in self.program.cnodes:
                counters[cn.index] = cn.initial_counter(self)
            if self.live is not None and counters == self.live_counters:
                records, prims, world = self.arrays
                out = Patch(records, prims, world)
                self.stats["subtrees_skipped"] += self.live_passed
                # (statements swapped inside loops are written first; when they cannot be, nothing was)
                swapped = bool(self.swaps)
                untouched = swapped and not apply_swaps(self, out)
                try:
                    ok = (not untouched and self.patch_body(self.live, self.root_activation(), Site(out, 0, 0))
                          and len(out.records) <= self.settings.max_records  # (a splice may have grown it)
                          # (what the swaps reported stands where they wrote it, which a splice after moves)
                          and not (swapped and out.added is not None))
                except CharliError as err:
                    if err.source is not None:
                        raise
                    ok = False  # (an error without a position: the rebuild below meets it where it is placed)
                if ok:
                    self.place_moved(out)
                    dirty = out.dirty
                    # a placement the patch made that is not finite: the rebuild finds where
                    ok = not dirty or first_not_finite(out.world[np.fromiter(dirty, np.intp, len(dirty))]) < 0
                if ok:
                    self.dirty = out.dirty
                    self.spliced = None
                    if out.added is not None:  # blocks were spliced in and out: indices moved
                        records, prims, world = out.records, out.prims, out.world
                        self.arrays = (records, prims, world)
                        added = set(out.added)
                        self.spliced = Changes(True, {i: frozenset(a) for i, a in out.dirty.items()
                                                      if i not in added}, tuple(out.added), tuple(out.removed))
                        self.stats["spliced"] = 1
                    self.stats["patched"] = 1
                    if len(self.cache) > 4 * self.cache_floor:
                        self.rotate()
                    return records, prims, world, True
                for cn in self.program.cnodes:  # a failed patch may have left counters mid-way
                    counters[cn.index] = cn.initial_counter(self)
                # ... and the live realisation's lists and world array written in part: a diff against
                # the previous realisation would compare with what the patch wrote
                self.patch_failed = not untouched
            self.live = None
            self.swaps = []
            frag = self.drive(self.program.root.body_generator(self, self.root_activation()))
        except CharliError as err:
            self.live = None  # a patch that failed half way leaves nothing to patch from
            if err.frame is None:
                err.frame = instant.frame
            raise
        self.rotate()
        world = np.array(frag.rel)  # owned and writable: patches write into it
        self.arrays = (frag.records, frag.prims, world)
        self.live = Live((e.copy() for e in frag.entries), frag.env_slots)
        self.live_passed = frag.passed
        self.live_counters = list(counters)
        self.dirty = self.spliced = None
        return frag.records, frag.prims, world, False

    def rotate(self) -> None:
        self.previous = self.cache
        self.cache = {}
        self.kept = 0
        self.cache_floor = max(1000, len(self.previous))

    cache_floor = 1000

    def root_activation(self) -> list:
        return self.program.root.activation(None, (), self)

    def patch_body(self, entries: Live, F: list, at: Site) -> bool:
        """Re-evaluate a body's entries in place, following its plan (the animated primitive
        statements in batches); False when the body has to be rebuilt."""
        plan = entries.plan
        if plan is None or not plan.fits(entries, at.placement):
            plan = entries.plan = make_plan(entries, at.patch.records, at.rbase, at.placement)
        slots = entries.slots
        for step in plan.steps:
            t = type(step)
            if t is Batch or t is InstanceBatch:
                step.patch(self, F, at)
                self.stats["statements_batched"] += step.size
                continue
            if t is VectorBatch:
                if not step.patch(self, F, at):
                    return False
                self.stats["statements_batched"] += step.size
                continue
            env = step.env
            if env is not None:  # the loop variables' values (and ...) when it was realised
                for s, v in zip(slots, env):
                    F[s] = v
            if not step.piece.patch(self, step, F, at):
                return False
            if at.patch.resized is not None:
                return self.patch_after_splice(entries, entries.index(step), F, at)
        return True

    def patch_after_splice(self, entries: Live, k: int, F: list, at: Site) -> bool:
        """Entry k of a body was spliced to another size: move the entries after it, and patch them
        one by one (the plan's batches hold their old positions; the next patch makes a new plan).
        The body's change of size is left in `Patch.resized` for the entry that holds it."""
        entries.plan = None
        out = at.patch
        dr, dp = out.resized
        out.resized = None
        slots = entries.slots
        for j in range(k + 1, len(entries)):
            e = entries[j]
            e.rec_off += dr
            e.prim_off += dp
            env = e.env
            if env is not None:
                for s, v in zip(slots, env):
                    F[s] = v
            if not e.piece.patch(self, e, F, at):
                return False
            if out.resized is not None:
                dr, dp = dr + out.resized[0], dp + out.resized[1]
                out.resized = None
        out.resized = (dr, dp)
        return True

    def place_moved(self, out: Patch) -> None:
        """The world matrices of the primitives a patch moved, in a few batched products.

        Each queued primitive is (index, prefix, transform records in emission
        order): its world matrix is prefix·t1·t2·…, as a fresh traversal
        composes it. Only rows that differ are written and reported.
        """
        moved, out.moved = out.moved, []
        if not moved:
            return
        W = out.world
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
            dirty = out.dirty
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
