"""Edits in place: a statement of a `for` body (or of a body itself) compiled again where it stands,
and its records rewritten in the live realisation, in every iteration, instead of realising it again.

In: the edited items of a definition whose analysis stands (`Program.recompile` with its facts
kept), and, at the next update, the live realisation. Out:
- `plan_nested`: the new pieces put in place of the old inside the bodies of the `if`s and `for`s
  that hold the edited statements (the blocks stay the same pieces, so the live realisation's
  entries of everything else stay valid), as `Swap`s; None when the edit is not one of those (the
  body is then compiled as any edited body is, and the next update rebuilds it);
- `apply_swaps`: each swapped statement's records written where its old ones stand — found by
  identity in the realisation's lists, the iterations they belong to enumerated from the loop's
  `LoopMark` (loop variables as arrays, `if` conditions evaluated over them with
  `charli.kernel.vector` where NumPy computes what the scalar code does), only the records whose
  expressions changed made again (a constant one once for every iteration), the others left
  standing; False when the occurrences found and enumerated differ in number, or anything fails
  (the update then rebuilds, which reports errors as a fresh traversal does).

A swap is made only for a primitive statement with the same record layout as before (no cast, the
same number of transforms and attributes), in a definition that neither recurses nor feeds a cast
or a model consumer (their outputs would not follow a record written in place), and either inside
a `for` that notes a `LoopMark` (the outermost of its body, bounds not varying, leaving nothing
behind, descending into no model), through blocks whose conditions and bounds do not vary, or in
the body itself when the records it changes need no place: constants other than transforms (a
cube's size, a colour: the same record wherever it stands), or the varying records of its entries,
which the patch that follows evaluates anyway (a spin's cue retyped), unless an instance of the
model stands where no patch comes (a still statement of a `for` body). A swap whose update also
splices a block rebuilds (what it reported would have moved).
"""

from __future__ import annotations

from bisect import bisect_right
from itertools import compress, count, repeat
from operator import attrgetter, is_

import numpy as np

from ..errors import CharliError
from ..scene.expr import walk_expr
from ..scene import description as D
from ..scene import expr as E
from ..scene.description import walk_items
from .blocks import ForPiece, IfPiece, Iteration, LoopMark
from .fragments import GEOMETRY, LOOK, then
from .instances import InstancePiece
from .statements import PrimPiece, RunPiece
from .vector import Unvectorised, vectorise

_item = attrgetter("item")


class Swap:
    """One statement's piece put in place of another: `path` is the chain of (block piece, branch)
    from the `for` that notes the `LoopMark` to the body holding it (None for a statement of the
    body itself, whose changed records need no place)."""

    __slots__ = ("old", "new", "path", "node")

    def __init__(self, old, new, path: list, node) -> None:
        self.old = old      # the piece whose records stand in the live realisation
        self.new = new
        self.path = path
        self.node = node    # the definition (its `CNode`)


# ---------------------------------------------------------------------------- planning


def plan_nested(program, cn, edited_items: set) -> list[Swap] | None:
    """Compile again the edited statements of a body in place (see the module): inside its blocks,
    or a primitive statement of the body itself whose changed records are constants that no other
    record depends on (its geometry or an attribute: written wherever they stand, whatever their
    place) or that a patch evaluates anyway (its entry's varying records); None when that cannot be
    done (nothing is changed then)."""
    node = cn.node
    layout = program.layouts.get(node)
    compiled = program.compiled.get(node)
    if layout is None or compiled is None or cn.proto is not None:
        return None
    old, out, bounds = layout
    items = node.items
    if len(old) != len(items) or not all(map(is_, old, items)):
        return None
    ids = list(map(id, items))
    tops = []
    for i in edited_items:  # (a few: the statements edited and the blocks around them)
        try:
            tops.append(ids.index(i))
        except ValueError:
            pass  # (inside a block)
    tops.sort()
    if not tops or any(type(items[k]) not in _TOPS for k in tops):
        return None
    facts = program.analysis.facts
    if node in facts[node].reach or node in _consumed(program):
        return None
    starts = [b[0] for b in bounds]
    work = _Work(program, node, edited_items, compiled)
    touched_runs = set()
    for k in tops:
        j = bisect_right(starts, k) - 1
        if j < 0:
            return None
        item, piece = items[k], out[j]
        if type(item) is D.PrimitiveItem:
            if bounds[j] == (k, k + 1) and type(piece) is PrimPiece:
                container, at = out, j
            elif type(piece) is RunPiece and bounds[j][0] <= k < bounds[j][1]:
                container, at = piece.pieces, k - bounds[j][0]
                touched_runs.add(piece.ident)
            else:
                return None
            if not work.flat(container, at, item):
                return None
        elif bounds[j] != (k, k + 1) or not work.block(piece, item, frozenset(), []):
            return None  # (a block inside a run, or one that cannot be followed in place)
    # everything checked: the new pieces in place, and in the node's table of what was compiled
    for container, at, piece in work.replace:
        container[at] = piece
    where = {id(it): i for i, it in enumerate(compiled[0])} if len(work.made) > 8 else None
    for it, piece in work.made:
        i = where.get(id(it)) if where is not None else _index_of(compiled[0], it)
        if i is not None:
            compiled[1][i] = piece
    for _, run in program.runs_of.get(node, {}).values():
        if run.ident not in touched_runs:  # (a run holding a new piece: its cached fragments go)
            program.kept_runs.add(run.ident)
    return work.swaps


_TOPS = (D.If, D.For, D.PrimitiveItem)


def _index_of(items: list, item) -> int | None:
    try:
        return list(map(id, items)).index(id(item))
    except ValueError:
        return None


class _Work:
    """What `plan_nested` collects before it changes anything."""

    def __init__(self, program, node, edited: set, compiled: tuple) -> None:
        self.program = program
        self.node = node
        self.edited = edited
        self.compiled = compiled
        self._pieces = None
        self.replace: list = []   # (piece list, index, new piece)
        self.made: list = []      # (item, new piece) for the node's table
        self.swaps: list[Swap] = []
        self._still = None

    @property
    def pieces(self) -> dict:
        """id(item) -> its piece, of every item compiled in the node (made when first needed)."""
        if self._pieces is None:
            self._pieces = dict(zip(map(id, self.compiled[0]), self.compiled[1]))
        return self._pieces

    def flat(self, container: list, at: int, item) -> bool:
        """A primitive statement of the body itself: its new piece, when the records it changes need
        no place (constants other than transforms) or are its entry's, which a patch evaluates."""
        a = container[at]
        b = self.program.compile_item(item, self.node)
        b.entry = a.entry
        if not _compatible(a, b):
            return False
        for _, maker, kind in _changed(a, b):
            if maker.const is not None and kind != "transform":
                continue
            if not _patched(b, maker) or self.realised_still():
                return False
        b.push, b.pop = a.push, a.pop
        self.replace.append((container, at, b))
        self.made.append((item, b))
        self.swaps.append(Swap(a, b, None, self.program.by_node[self.node]))
        return True

    def realised_still(self) -> bool:
        """Whether an instance of the node (or of a model reaching it) stands where no patch comes:
        a statement of a `for` body that does not vary, realised once with its iteration (its records
        are no entry's, so a record that varies elsewhere is not evaluated again there)."""
        if self._still is None:
            index = self.program.by_node[self.node].index
            bodies = [ps for _, ps in self.program.compiled.values()]
            still = {id(p) for ps in bodies for p in ps if type(p) is InstancePiece and not p.entry
                     and (p.cnode is None or index in p.cnode.reach_idx)}
            if still:  # (a run's statements are no entries either; a run is realised again instead)
                still -= {id(q) for ps in bodies for p in ps if type(p) is RunPiece for q in p.pieces}
            self._still = bool(still)
        return self._still

    def block(self, piece, item, loops: frozenset, chain: list) -> bool:
        t = type(item)
        if t is D.For:
            if type(piece) is not ForPiece or piece.header[0] is not item.first or piece.header[1] is not item.last:
                return False
            bodies = [(item.body, piece.body, loops | {item.var}, None)]
        elif t is D.If:
            if type(piece) is not IfPiece or piece.header[0] is not item.condition:
                return False
            bodies = [(item.then, piece.then, loops, True), (item.orelse or [], piece.orelse, loops, False)]
        else:
            return False
        in_loop = any(type(p) is ForPiece and p.mark is not None for p, _ in chain) or piece.mark is not None
        if in_loop and piece.varies:
            return False  # (its iterations or branches are kept apart: not enumerated from the mark)
        program, node = self.program, self.node
        for its, ps, lp, branch in bodies:
            here = [*chain, (piece, branch)]
            reuse = {}
            for it in its:
                if id(it) not in self.edited:
                    p = self.pieces.get(id(it))
                    if p is None:
                        return False
                    reuse[id(it)] = p
                elif type(it) in (D.If, D.For):
                    p = self.pieces.get(id(it))
                    if p is None or not self.block(p, it, lp, here):
                        return False
                    reuse[id(it)] = p
            saved = program.compiled.get(node)
            program.compiled[node] = ([], [])
            program.reusable, program.reusable_runs = reuse, program.runs_of.get(node, {})
            try:
                new = program.compile_body(its, node, loops=lp)
                made = program.compiled[node]
            finally:
                program.compiled[node] = saved
                program.reusable, program.reusable_runs = {}, {}
            if len(new) != len(ps):
                return False
            path = _from_mark(here)
            for k, (a, b) in enumerate(zip(ps, new)):
                if a is b:
                    continue
                if path is None or not _compatible(a, b) or any(p.varies for p, _ in path[1:]):
                    return False
                b.push, b.pop = a.push, a.pop  # (the same statement: its marks stay where they stand)
                self.replace.append((ps, k, b))
                self.swaps.append(Swap(a, b, path, program.by_node[node]))
            self.made += [(it, p) for it, p in zip(*made) if reuse.get(id(it)) is not p]
        return True


def _from_mark(chain: list) -> list | None:
    """The chain from the `for` that notes the `LoopMark` (None when no block of it does)."""
    for k, (p, _) in enumerate(chain):
        if type(p) is ForPiece and p.mark is not None:
            return chain[k:]
    return None


def _compatible(a, b) -> bool:
    """Whether piece b makes its records where piece a made its own (the same layout)."""
    if type(a) is not PrimPiece or type(b) is not PrimPiece or a.cast is not None or b.cast is not None:
        return False
    if a.entry != b.entry or a.push.item is not b.push.item or a.maker.type is not b.maker.type:
        return False
    if (a.mods is None) != (b.mods is None):
        return False
    return a.mods is None or (a.mods.count == b.mods.count and a.mods.ntr == b.mods.ntr)


def _consumed(program) -> set:
    """The definitions whose realisation feeds a cast or a model consumer (kept with the analysis)."""
    cached = program.__dict__.get("_consumed")
    if cached is not None and cached[0] is program.analysis:
        return cached[1]
    facts = program.analysis.facts
    out: set = set()

    def add(model) -> None:
        if type(model) is D.Node:
            out.add(model)
            out.update(facts[model].reach)
        else:  # (a model through a parameter: any)
            out.update(facts)

    for node in facts:
        for it in walk_items(node.items):
            t = type(it)
            if t is D.Instance and it.cast is not None:
                add(it.model)
            elif t is D.PrimitiveItem and getattr(it.type, "consumes_models", False):
                for a in it.args or ():
                    for sub in walk_expr(a):
                        if type(sub) is E.ModelValue:
                            add(sub.model)
    program.__dict__["_consumed"] = (program.analysis, out)
    return out


# ---------------------------------------------------------------------------- applying


def add_swaps(pending: list, swaps: list) -> None:
    """Pending swaps with new ones after them (a statement swapped twice before an update is one swap
    from the pieces whose records stand)."""
    for s in swaps:
        for p in pending:
            if p.new is s.old:
                p.new, p.path = s.new, s.path
                break
        else:
            pending.append(s)


def apply_swaps(T, out) -> bool:
    """Write the pending swaps into the live realisation being patched (`out`); see the module."""
    swaps, T.swaps = T.swaps, []
    by_loop: dict = {}
    olds: dict = {}
    for s in swaps:
        if s.path is not None:
            by_loop.setdefault(id(s.path[0][0]), []).append(s)
        olds[id(s.old)] = s
    targets = {s.node.index for s in swaps}
    found: dict = {id(s): [] for s in swaps}
    try:
        with np.errstate(all="ignore"):
            _walk(T, T.live, T.root_activation(), None, by_loop, olds, targets, found)
            staged = [_stage(T, s, found[id(s)], out) for s in swaps]
    except (CharliError, Unvectorised):
        return False
    if any(x is None for x in staged):
        return False
    for write in staged:
        write()
    return True


def _walk(T, live, F, placement, by_loop, olds, targets, found) -> None:
    """Through the live entries (and those of the instances and blocks that can hold a swapped
    statement): the swapped pieces put in their entries, and each `LoopMark` of a loop holding a
    swap enumerated."""
    live.plan = None  # (made again: a batch holds pieces and makers)
    slots = live.slots
    for e in live:
        env = e.env
        if env is not None:
            for s, v in zip(slots, env):
                F[s] = v
        p = e.piece
        t = type(p)
        if t is LoopMark:
            for s in by_loop.get(id(p.loop), ()):
                G = list(F)
                found[id(s)].append((G, then(placement, e.ctm), _rows(T, s, G)))
            continue
        swap = olds.get(id(p))
        if swap is not None:
            e.piece = swap.new
            continue
        child = e.child
        if child is None or child.entries is None:
            continue
        if t is InstancePiece:
            if p.cast is not None:
                continue
            cn, args, static = p.target(F, T)
            if not any(i in targets for i in cn.reach_idx):
                continue
            counters = T.counters
            if counters[cn.index] <= 0:
                continue
            counters[cn.index] -= 1
            try:
                _walk(T, e.child_live(), cn.activation(static, args, T), then(then(placement, e.ctm), e.chain),
                      by_loop, olds, targets, found)
            finally:
                counters[cn.index] += 1
            e.patched = True  # (its live realisation is no longer its cached child's)
        elif t is IfPiece or t is ForPiece or t is Iteration:
            _walk(T, e.child_live(), F, then(placement, e.ctm), by_loop, olds, targets, found)


def _path_lanes(program, exprs, node, slots: list) -> tuple:
    """The slots among `slots` (the enumerated loop variables) that expressions read."""
    wanted = set(slots)
    return tuple(s for s in program.lanes(list(exprs), node) if s in wanted)


def _rows(T, swap: Swap, F: list) -> tuple[list, list, int]:
    """The iterations of the swapped statement under one `LoopMark`, in the order they were realised:
    (the loop variables' slots, an array of each one's values, how many)."""
    program, node = T.program, swap.node.node
    slots: list[int] = []
    cols: list = []
    n = 1
    for piece, branch in swap.path:
        if type(piece) is ForPiece:
            item = piece.item
            if not _path_lanes(program, (item.first, item.last), node, slots):
                lo, hi = piece.choose(F, T)
                m = hi - lo + 1 if hi >= lo else 0
                cols = [np.repeat(c, m) for c in cols]
                cols.append(np.tile(np.arange(lo, hi + 1, dtype=float), n))
                n *= m
            else:  # bounds that read an outer loop's variable: iteration by iteration
                new: list = [[] for _ in range(len(cols) + 1)]
                for r in range(n):
                    for s, c in zip(slots, cols):
                        F[s] = float(c[r])
                    lo, hi = piece.choose(F, T)
                    for i in range(lo, hi + 1):
                        for k, c in enumerate(cols):
                            new[k].append(c[r])
                        new[-1].append(float(i))
                cols = [np.array(c, dtype=float) for c in new]
                n = len(cols[-1])
            slots.append(piece.slot)
            continue
        cond = piece.item.condition
        lanes = _path_lanes(program, (cond,), node, slots)
        if not lanes:
            keep = np.full(n, piece.choose(F, T) == branch)
        else:
            fn = vectorise(program.ec, [cond], node, lanes)
            if fn is not None:
                v = fn(F, T, *[cols[slots.index(s)] for s in lanes])[0]
                if type(v) is not np.ndarray:
                    raise Unvectorised  # (not a number: the scalar code reports it)
                keep = (v != 0.0) == branch
            else:
                keep = np.empty(n, dtype=bool)
                for r in range(n):
                    for s, c in zip(slots, cols):
                        F[s] = float(c[r])
                    keep[r] = piece.choose(F, T) == branch
        cols = [c[keep] for c in cols]
        n = int(keep.sum())
    return slots, cols, n


def _changed(a, b) -> list:
    """(offset among the statement's records, maker, kind) of each record of piece b whose maker
    differs from piece a's (its type, or its arguments: constant values or expressions)."""
    out = []
    if b.mods is None:
        if _differs(a.maker, b.maker):
            out.append((0, b.maker, GEOMETRY))
        return out
    mods_a, mods_b = a.mods, b.mods
    for off, (x, y) in enumerate(zip((*mods_a.transforms, *mods_a.attributes),
                                     (*mods_b.transforms, *mods_b.attributes))):
        if _differs(x, y):
            out.append((1 + off, y, "transform" if off < mods_b.ntr else LOOK))
    if _differs(a.maker, b.maker):
        out.append((1 + mods_b.count, b.maker, GEOMETRY))
    return out


_FEW = 64


def _positions(L: list, x) -> list:
    """The positions of an object in L: by `list.index` when it stands in a few places, else by one
    comparison of identity per element (both in C)."""
    n = L.count(x)  # (by identity: records define no equality)
    if n <= _FEW:
        return _following(L, repeat(x, n)) or []
    return list(compress(count(), map(is_, L, repeat(x))))


def _following(L: list, objects) -> list | None:
    """The positions in L of the objects, each found after the one before (`list.index`: compared by
    identity in C, records defining no equality); None when one is not there."""
    out = []
    at = 0
    index = L.index
    try:
        for x in objects:
            at = index(x, at)
            out.append(at)
            at += 1
    except ValueError:
        return None
    return out


def _one(recs: list) -> bool:
    """Whether every record of the list is one object (a constant's)."""
    first = recs[0]
    return all(map(is_, recs, repeat(first)))


def _says_same(was, rec) -> bool:
    return was is rec or (was.params == rec.params and was.type is rec.type)


def _replace_all(R: list, positions: list, rec) -> list:
    """`rec` written at the positions where what stands says something else; the indices (into
    `positions`) of those written. The records standing there are few distinct objects (a
    constant's): each is compared once."""
    olds = [R[p] for p in positions]
    distinct = {id(x): x for x in olds}
    stale = {i for i, x in distinct.items() if not _says_same(x, rec)}
    if not stale:
        return []
    if len(stale) == len(distinct):
        changed = range(len(positions))
    else:
        changed = [k for k, i in enumerate(map(id, olds)) if i in stale]
    for k in changed:
        R[positions[k]] = rec
    return list(changed)


def _replace(R: list, anchors: list, off: int, recs: list) -> list:
    """Each record written where what stands says something else; the indices of those written."""
    same: dict = {}  # (id(old), id(new)) -> whether they say the same (few distinct pairs)
    changed = []
    for k, (a, rec) in enumerate(zip(anchors, recs)):
        pos = a + off
        was = R[pos]
        if was is rec:
            continue
        key = (id(was), id(rec))
        hit = same.get(key)
        if hit is None:
            hit = same[key] = _says_same(was, rec)
        if hit:
            continue
        R[pos] = rec
        changed.append(k)
    return changed


def _patched(piece, maker) -> bool:
    """Whether a patch of the piece's entries evaluates the maker's record anyway (it varies)."""
    return piece.entry and (maker.varies or maker.volatile)


def _differs(x, y) -> bool:
    if x.type is not y.type or x.defaults != y.defaults or x.volatile or y.volatile:
        return True
    if x.const is not None or y.const is not None:
        return x.const is None or y.const is None or x.const != y.const
    return x.exprs != y.exprs


def _records(T, maker, groups: list, node, n: int) -> list:
    """The records of one maker for every enumerated iteration, in order (one record object for
    iterations that agree)."""
    if maker.const is not None:
        return [maker.record(None, T)] * n
    program = T.program
    out: list = []
    for G, _, (slots, cols, m) in groups:
        lanes = _path_lanes(program, maker.exprs, node, slots)
        if not lanes:
            out += [maker.record(G, T)] * m
            continue
        fn = vectorise(program.ec, list(maker.exprs), node, lanes) if m > 1 else None
        if fn is None:
            for r in range(m):
                for s, c in zip(slots, cols):
                    G[s] = float(c[r])
                out.append(maker.record(G, T))
            continue
        values = fn(G, T, *[cols[slots.index(s)] for s in lanes])
        columns = [v.tolist() if type(v) is np.ndarray else [v] * m for v in values]
        defaults = maker.defaults
        for params in zip(*columns):
            out.append(maker.cached(tuple(float(v) for v in params) + defaults, T))
    return out


def _stage(T, swap: Swap, groups: list, out):
    """The writes of one swap (a function), checked against the realisation; None when the
    occurrences found there are not those enumerated."""
    changed = [c for c in _changed(swap.old, swap.new) if not _patched(swap.new, c[1])]
    if not changed:
        return lambda: None  # (its expressions read as they did, or its entries' patch evaluates them)
    R, P = out.records, out.prims
    old = swap.old
    item = old.push.item
    if old.mods is None:  # the statement's records are its primitives
        rec = T.const_records[old.maker.index] if old.maker.const is not None else None
        if rec is not None:
            prims = _positions(P, rec)
        else:
            prims = list(compress(count(), map(is_, map(_item, P), repeat(item))))
        anchors = _positions(R, rec) if rec is not None else _following(R, [P[p] for p in prims])
        head = 0
    else:  # each stands after its push, which is its piece's own
        anchors = _positions(R, old.push)
        head = old.mods.count + 1
        if len(anchors) <= _FEW:
            prims = _following(P, [R[a + head] for a in anchors])
        else:
            prims = list(compress(count(), map(is_, map(_item, P), repeat(item))))
    if anchors is None or prims is None:
        return None
    if swap.path is None:  # (constant records other than transforms: the same wherever they stand)
        n = len(anchors)
        groups = [(None, None, ((), [], n))]
    else:
        n = sum(g[2][2] for g in groups)
    if len(anchors) != n or len(prims) != n:
        return None
    if not all(map(is_, [R[a + head] for a in anchors], [P[p] for p in prims])):
        return None
    node = swap.node.node
    made = [(off, kind, _records(T, maker, groups, node, n)) for off, maker, kind in changed]
    prefixes = [g[1] for g in groups for _ in range(g[2][2])]
    ntr = old.mods.ntr if old.mods is not None else 0
    T.stats["records_evaluated"] += n * len(changed)

    def write() -> None:
        moved = set()
        dirty = out.dirty
        for off, kind, recs in made:
            if recs and recs[0] is recs[-1] and _one(recs):  # (a constant's record, in every iteration)
                changed = _replace_all(R, [a + off for a in anchors], recs[0])
            else:
                changed = _replace(R, anchors, off, recs)
            if kind is GEOMETRY or kind is LOOK:
                ps = [prims[k] for k in changed]
                if kind is GEOMETRY:
                    for k, p in zip(changed, ps):
                        P[p] = recs[k]
                if dirty.keys().isdisjoint(ps):  # (the first aspect reported of each: one set each)
                    dirty.update({p: {kind} for p in ps})
                else:
                    for p in ps:
                        dirty.setdefault(p, set()).add(kind)
            else:
                moved.update(changed)
        for k in sorted(moved):
            base = anchors[k] + 1
            out.moved.append((prims[k], prefixes[k], R[base:base + ntr]))
        T.stats["swapped"] += n  # (the occurrences of swapped statements written in place)

    return write
