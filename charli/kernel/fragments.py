"""Fragments and the named values of a patch: what a traversal makes, and where it stands.

In: the records and world matrices a traversal makes, piece by piece. Out:
- `Fragment`: the realisation of a stretch of a body (a run of items, a model
  instance, a block) as its records, its primitives and their world matrices
  relative to the stretch's start, plus the `entries` a patch re-evaluates;
- `Builder`: collects one fragment;
- `Entry` / `Live`: where one re-evaluated piece stands in its body's
  fragment, and the live entries of one body;
- `Instant`: the instant being realised (time, frame, and the key of the
  controllers' channels), one frozen value passed down a traversal;
- `Site` and `Patch`: where a body stands in the live realisation, and the
  live realisation being patched with the change report it collects;
- `InstanceKey` / `RunKey`: the cache keys of a model instance's body and of a
  run of items, by name.

Every piece module imports this one; it imports none of them.
"""

from __future__ import annotations

import math
from typing import Any, NamedTuple

import numpy as np

from ..errors import CharliBudgetError, CharliEvaluationError
from .settings import IDENTITY  # (the one identity matrix)

GEOMETRY, PLACEMENT, LOOK = "geometry", "transform", "attributes"
"""The aspects of a primitive a change report names."""

_NO_REL = np.zeros((0, 4, 4))
_NO_REL.setflags(write=False)


def then(ctm, m):
    """The current matrix after concatenating `m` (None stands for the identity).

    (`ndarray.dot`: the same product as `@` to the bit, a quarter of its cost for 4 x 4.)
    """
    if ctm is None:
        return m
    if m is None:
        return ctm
    return ctm.dot(m)


def budget_error(limit: int, item, source) -> CharliBudgetError:
    start, end = (item.start, item.end) if item is not None else (None, None)
    return CharliBudgetError(f"the realisation would exceed max_records ({limit:,} records) here",
                             source if item is not None else None, start, end,
                             hint="raise the kernel's max_records, or lower a recursion's limit")


# ---------------------------------------------------------------------------- instants and keys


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


class Instant(NamedTuple):
    """The instant a realisation is computed for: time (seconds), frame, and which controller
    values it shows (`key`: None without controllers, else the capture's or the live values' key).

    A frozen value; a named tuple rather than a dataclass because it is part of the cache key of
    every model that reads time, compared and hashed in C.
    """

    time: float
    frame: int
    key: Any = None

    @staticmethod
    def at_time(t: float, fps: float, key: Any = None) -> "Instant":
        """The instant at time t: its frame is the one under way at t."""
        return Instant(t, math.floor(t * fps + 1e-9), key)

    @staticmethod
    def at_frame(n: int, fps: float, key: Any = None) -> "Instant":
        """The instant of frame n (time n / fps)."""
        return Instant(n / fps, int(n), key)


class InstanceKey(NamedTuple):
    """What a model instance's body depends on (a named tuple: hashed and compared in C, millions a
    run)."""

    node: int               # the compiled node's index
    args: tuple             # its evaluated arguments
    counters: tuple         # the recursion counters of every model it can enter
    free: tuple             # the values of the enclosing bindings it reads
    instant: Any = None     # the instant, when its body reads time
    valuators: tuple = ()   # the values of the valuators it reads

    def same_shape(self, other: "InstanceKey", fixed: tuple) -> bool:
        """Whether `other` is the same instance at another instant, or with other values for the
        parameters that vary (all but those at the `fixed` positions): its body's pieces that do not
        vary are then the same, and a patch re-evaluates the others."""
        # (by position: the fields' names are properties, slower on this path of every frame)
        if self[0] != other[0] or self[2] != other[2] or self[3] != other[3]:
            return False
        a, b = self[1], other[1]
        return a == b or all(a[i] == b[i] for i in fixed)


class RunKey(NamedTuple):
    """What a run of items' realisation depends on."""

    run: int                # the run's ident (`Program.run_info`)
    reads: tuple            # the values of the bindings it reads
    counters: tuple         # the recursion counters of the models it can enter


# ---------------------------------------------------------------------------- fragments


class Fragment:
    __slots__ = ("records", "prims", "rel", "end", "entries", "passed", "env_slots")

    def __init__(self, records: list, prims: list, rel: np.ndarray, end, entries, passed: int = 0,
                 env_slots: tuple = ()) -> None:
        self.records = records
        self.prims = prims
        self.rel = rel          # (len(prims), 4, 4): world matrices relative to the fragment's start
        self.end = end          # the current matrix it leaves behind (None: identity)
        self.entries = entries  # the pieces to re-evaluate when patching (bodies only), or None
        self.passed = passed    # pieces of the body that a patch passes over (they cannot change)
        self.env_slots = env_slots  # the activation's slots each entry's `env` holds the values of


class Entry:
    """Where one re-evaluated piece of a body stands in the body's fragment, and what it made.

    `env`: the values the body's loop variables (and the variables it assigns
    constant values) had when the piece was realised, in the order of the
    fragment's `env_slots`; a patch writes them back before it patches the
    piece, so that the piece of every iteration of a `for` is patched with its
    own. `choice`: the branch an `if` whose condition varies took, or the
    bounds a `for` whose bounds vary ran over; `child` is then what it made.
    """

    __slots__ = ("piece", "rec_off", "rec_len", "prim_off", "prim_len", "ctm", "ctm_after", "chain",
                 "child", "child_key", "patched", "live", "env", "choice")

    def __init__(self, piece, rec_off: int, prim_off: int, ctm, env: tuple | None = None) -> None:
        self.piece = piece
        self.rec_off = rec_off
        self.prim_off = prim_off
        self.ctm = ctm
        self.env = env
        self.rec_len = self.prim_len = 0
        self.ctm_after = self.chain = self.child = self.child_key = self.live = self.choice = None
        self.patched = False

    def copy(self) -> "Entry":
        e = Entry(self.piece, self.rec_off, self.prim_off, self.ctm, self.env)
        e.rec_len, e.prim_len, e.ctm_after = self.rec_len, self.prim_len, self.ctm_after
        e.chain, e.child, e.child_key, e.choice = self.chain, self.child, self.child_key, self.choice
        return e

    def child_live(self) -> "Live":
        """The live copy of the child's entries (patching changes the copy, never the cached child)."""
        if self.live is None:
            child = self.child
            self.live = Live((e.copy() for e in child.entries), child.env_slots)
        return self.live


class Live(list):
    """The live entries of one body, with the plan a patch follows (`charli.kernel.batch`) and the
    slots of the activation record their `env` values go to."""

    __slots__ = ("plan", "slots")

    def __init__(self, entries=(), slots: tuple = ()) -> None:
        super().__init__(entries)
        self.plan = None
        self.slots = slots


class Builder:
    """Collects one fragment: records, primitives and their relative world matrices."""

    __slots__ = ("records", "prims", "parts", "singles", "ctm", "limit", "source", "entries", "chain",
                 "child", "child_key", "choice", "passed", "placed", "env", "env_slots")

    def __init__(self, limit: int, source, entries: list | None = None, env=None, env_slots: tuple = ()) -> None:
        self.records: list = []
        self.prims: list = []
        self.parts: list = []       # arrays of relative matrices, in order
        self.singles: list = []     # pending single matrices (flushed into parts)
        self.ctm = None             # current matrix relative to the fragment's start (None: identity)
        self.limit = limit
        self.source = source
        self.entries = entries      # recording the entries of a body, or None
        self.chain = self.child = self.child_key = self.choice = None  # what the last piece made (its entry's)
        self.env = env              # f(F) -> the values of `env_slots`, noted in each entry (None: no slots)
        self.env_slots = env_slots
        self.passed = 0
        self.placed: list = []      # (part index, fragment) of the fragments placed as they are

    def prim(self, rec, m) -> None:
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
        return Fragment(self.records, self.prims, rel, self.ctm, self.entries, self.passed, self.env_slots)

    def block(self) -> "Builder":
        """A builder for a block of this body kept as a fragment of its own (an `if` or `for` whose
        condition or bounds vary): the same activation record, its own entries."""
        return Builder(self.limit - len(self.records), self.source, [] if self.entries is not None else None,
                       self.env, self.env_slots)


# ---------------------------------------------------------------------------- patching


class Patch:
    """The live realisation being patched in place, and what the patch changed.

    records, prims, world: the realisation's lists and world array, written in
    place (a splice gives another world array). dirty: primitive index -> the
    aspects that changed. moved: the primitives whose transforms changed,
    queued as (index, prefix, transform records) so that their world matrices
    are computed together at the end (`Traversal.place_moved`). After a
    splice (`splice`), `added` and `removed` say which primitives came and
    went (new and old indices), `resized` the change of size the body being
    patched has to pass on, and the report is one of a realisation whose
    indices moved (`Changes.rebuilt`).
    """

    __slots__ = ("records", "prims", "world", "dirty", "moved", "added", "removed", "shift", "resized")

    def __init__(self, records: list, prims: list, world: np.ndarray) -> None:
        self.records = records
        self.prims = prims
        self.world = world
        self.dirty: dict[int, set] = {}
        self.moved: list = []
        self.added: list[int] | None = None   # set by the first splice
        self.removed: list[int] = []
        self.shift = 0            # primitives added less removed by the splices so far
        self.resized: tuple[int, int] | None = None  # (records, primitives) a splice added, to pass on

    def mark(self, i: int, aspect: str) -> None:
        """Report that primitive i changed in this aspect."""
        self.dirty.setdefault(i, set()).add(aspect)

    def splice(self, r0: int, n_rec: int, p0: int, n_prim: int, records: list, prims: list, rows: np.ndarray,
               attributes) -> None:
        """Put a block's new realisation (`records`, `prims` with their world matrices `rows`) in place
        of the `n_rec` records from `r0` and the `n_prim` primitives from `p0`, and report it.

        The primitives the old and new blocks begin and end with (the same records) are matched, and
        reported only where their world matrix or their attributes (`attributes(records)`, within the
        block) changed; the others are removed and added. A patch goes from first primitive to last,
        so what it reported before is at indices a splice does not move.
        """
        if self.added is None:  # the first splice: lists of the patch's own from here on, so that the
            # previous realisation keeps its own (a patch that fails later is rebuilt and diffed against it)
            self.records, self.prims = list(self.records), list(self.prims)
        R, P, W = self.records, self.prims, self.world
        old_prims, old_rows, old_records = P[p0:p0 + n_prim], W[p0:p0 + n_prim], R[r0:r0 + n_rec]
        R[r0:r0 + n_rec] = records
        P[p0:p0 + n_prim] = prims
        self.world = np.concatenate((W[:p0], rows, W[p0 + n_prim:]))
        n, m = len(old_prims), len(prims)
        head = 0
        while head < min(n, m) and old_prims[head] is prims[head]:
            head += 1
        tail = 0
        while tail < min(n, m) - head and old_prims[n - 1 - tail] is prims[m - 1 - tail]:
            tail += 1
        pairs = [*((k, k) for k in range(head)), *((n - tail + k, m - tail + k) for k in range(tail))]
        if pairs:
            old_look, new_look = attributes(old_records), attributes(records)
            for i, j in pairs:
                if (old_rows[i] != rows[j]).any():
                    self.mark(p0 + j, PLACEMENT)
                if old_look[i] != new_look[j]:
                    self.mark(p0 + j, LOOK)
        if self.added is None:
            self.added = []
        self.removed += [p0 + i - self.shift for i in range(head, n - tail)]
        self.added += [p0 + j for j in range(head, m - tail)]
        self.shift += m - n
        self.resized = (len(records) - n_rec, m - n)


class Site:
    """Where one body's fragment stands in the live realisation being patched: a value (a slotted
    class rather than a frozen dataclass, whose construction costs three times as much: a patch
    makes one for every body it goes into)."""

    __slots__ = ("patch", "rbase", "pbase", "placement")

    def __init__(self, patch: Patch, rbase: int, pbase: int, placement: np.ndarray | None = None) -> None:
        self.patch = patch          # the live realisation and the change report
        self.rbase = rbase          # the index of its first record in `patch.records`
        self.pbase = pbase          # the index of its first primitive in `patch.prims`
        self.placement = placement  # its world matrix (None: the identity)

    def inside(self, rec_off: int, prim_off: int, placement) -> "Site":
        """The site of a child body that starts at these offsets of this one, placed there."""
        return Site(self.patch, self.rbase + rec_off, self.pbase + prim_off, placement)
