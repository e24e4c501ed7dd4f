"""Cast stages and model consumers: primitives, or models' secondary realisations, in; other primitives out.

`CastStage` converts the primitives of a statement (or of a model's
secondary realisation) into another modelling technique and applies the
operations written after the cast (thesis §4.5.2, DESIGN.md §5), caching the
conversion by its input and the shaped result by the operations' arguments.
`ConsumerPiece` is a primitive built from models passed to it (`morph`,
`lathe`). Both are realised, never patched: a change in what they make
rebuilds the realisation.
"""

from __future__ import annotations

import numpy as np

from ..errors import CharliError, CharliEvaluationError
from .runtime import ModelRef
from .fragments import IDENTITY
from .realisation import POP, PRIMITIVE, PUSH, Record
from .records import unplaced_span, value_kind
from .settings import check_geometry
from .statements import Piece, emit_made
from ..types.operations import MeshState


class CastStage:
    """`cast to target op(...) ...`: convert primitives into another technique, then shape the result.

    In: the primitives being cast, by type, each as (Geometry, matrix into
    the cast's coordinates) — one for a cast after a primitive, all of a
    model's secondary realisation for a cast after a reference (thesis
    §4.5.2). Out: the records of the result. Three caches, in the traversal
    (`T.cast_caches[index]`, one dict per cast in the script): the conversion
    by its input (the primitive record, or the model's fragment — both
    values, so an unchanged input is the same object); the result of the
    operations by (conversion, evaluated operation arguments): changing only
    an operation's argument re-applies the operations without casting again;
    and, under "follow", what conversions that work following change keep
    from one cast to the next (thesis §3.4.4): a model of blobs whose input
    changed because one blob moved is re-marched only around that blob.
    `T.stats["casts_performed"]` counts the conversions run: one per cast
    whose input changed, whether computed from nothing or following change
    (so 0 in a frame where nothing feeding a cast changed, and 1 for a blob
    model in which one blob moved, however little of it was re-marched).
    `target` None: operations on a primitive of their own type, no conversion.
    """

    __slots__ = ("target", "target_type", "ops", "next", "index", "item", "span", "source", "registry",
                 "settings", "chains")

    def __init__(self, target, target_type, ops, nxt, index, item, span, source, registry, settings) -> None:
        self.target = target
        self.target_type = target_type
        self.ops = ops            # [(operation type, name, f(F, T) -> args | None, constant args, span)]
        self.next = nxt
        self.index = index
        self.item = item
        self.span = span
        self.source = source
        self.registry = registry
        self.settings = settings
        self.chains: dict = {}

    def chain_from(self, source_type: str):
        found = self.chains.get(source_type)
        if found is None:
            from ..types.casting import find_chain

            found = find_chain(self.registry.conversions, source_type, {self.target})
            if found is None:
                raise CharliEvaluationError(f"cannot cast `{source_type}` to `{self.target}`: no conversion "
                                            "or chain of conversions leads there", self.source, *self.span)
            self.chains[source_type] = found
        return found

    def run(self, T, F, pieces, key) -> list[Record]:
        """The records of the cast result; `key` is the input object (a record or a fragment).

        pieces: the input's primitives by type, {type name: [(geometry, matrix or None)]}, or a
        function that groups them, called only when the input is new to this cast (a frame in
        which nothing feeding the cast changed does not walk its input's primitives).
        """
        caches = T.cast_caches[self.index]
        converted = _recall(caches, ("in", id(key)))
        if converted is None or converted[0] is not key:
            geometries = self.convert(pieces() if callable(pieces) else pieces, T)
            converted = (key, geometries)
            _remember(caches, ("in", id(key)), converted)
        geometries = converted[1]
        try:
            args = tuple(fn(F, T) + extra if fn is not None else const for _, _, fn, const, _, extra in self.ops)
        except CharliError as err:  # (placed at the operation: the first whose arguments fail)
            raise err.placed(self.source, *self.failing_op(F, T)) from None
        out_key = ("out", id(geometries), args)
        done = _recall(caches, out_key)
        if done is None or done[0] is not geometries:
            shaped = self.shape(geometries, args, T)
            if self.next is not None:
                records = self.next.run(T, F, {self.target: [(g, None) for g in shaped]}, shaped)
            else:
                records = [Record(PRIMITIVE, self.target_type.name, (), self.item, geometry=g,
                                  role=self.target_type.role, type=self.target_type) for g in shaped]
                if records:
                    records[0].group = len(records)  # the group's first record references its last
                T.stats["records_rebuilt"] += len(records)
            done = (geometries, records)
            _remember(caches, out_key, done)
        return done[1]

    def failing_op(self, F, T) -> tuple[int, int]:
        """The span of the first operation whose arguments cannot be evaluated."""
        for _, _, fn, _, span, _ in self.ops:
            if fn is not None:
                try:
                    fn(F, T)
                except CharliError:
                    return span
        return self.span

    def convert(self, pieces: dict, T) -> list:
        from ..types.casting import apply_chain, surfaces_to_mesh

        if self.target is None:
            return [g for group in pieces.values() for g, _ in group]
        results = []    # (geometry, matrix placing it in the cast's coordinates)
        memo = T.cast_caches[self.index].setdefault("follow", {})
        for source_type, group in pieces.items():
            chain = self.chain_from(source_type)
            placed = [(g, IDENTITY if m is None else m) for g, m in group]
            try:
                if not chain and self.target == "mesh":   # meshes already: placed and welded below
                    results += [(check_geometry(g), m) for g, m in placed]
                    continue
                results += [(check_geometry(g), IDENTITY)
                            for g in apply_chain(chain, placed, self.settings.build, memo)]
            except CharliError as err:
                raise err if err.source is not None else err.located(self.source, *self.span) from None
        T.stats["casts_performed"] += 1
        # one model cast to a mesh is one mesh, each piece where its transforms put it
        if self.target == "mesh" and (len(results) > 1 or any(not np.array_equal(m, IDENTITY) for _, m in results)):
            return [surfaces_to_mesh(results)]
        return [g for g, _ in results]

    def shape(self, geometries: list, args: tuple, T) -> list:
        if not self.ops:
            return geometries
        out = []
        for g in geometries:
            state = MeshState.from_geometry(g)
            for (op, name, _, _, span, _), params in zip(self.ops, args):
                try:
                    op.apply(state, params)
                except CharliError as err:
                    raise err if err.source is not None else err.located(self.source, *span) from None
            try:
                out.append(check_geometry(state.to_geometry()))
            except CharliError as err:
                raise err.located(self.source, *self.ops[-1][4]) from None
        return out


CAST_CACHE_LIMIT = 64
"""Inputs and results one cast remembers (beyond, the least recently used are dropped one by one)."""


def _recall(caches: dict, key):
    """A cast cache's entry, made the most recently used; None when absent."""
    hit = caches.pop(key, None)
    if hit is not None:
        caches[key] = hit
    return hit


def _remember(caches: dict, key, value) -> None:
    """Store an entry in a cast cache, dropping the least recently used beyond `CAST_CACHE_LIMIT`
    (what the cast keeps to follow change, under "follow", is never dropped)."""
    caches[key] = value
    while len(caches) > CAST_CACHE_LIMIT + ("follow" in caches):
        del caches[next(k for k in caches if k != "follow")]


def cast_pieces(frag) -> dict:
    """The primitives of a secondary realisation, grouped by type, with their matrices."""
    groups: dict = {}
    for i, rec in enumerate(frag.prims):
        if rec.geometry is None:
            continue  # cameras and lights are not shapes
        groups.setdefault(rec.type.name, []).append((rec.geometry, frag.rel[i]))
    return groups


class ConsumerPiece(Piece):
    """A primitive built from models passed to it: `morph(a, b, t)`, `lathe(profile, n)` (thesis §4.5.2).

    Each model argument is realised like an instance — a secondary realisation
    under the identity, cached like any model's body — and its primitives are
    handed, placed, to the type's `build_from`. The result is cached by the
    models' realisations (fragments are values) and the other arguments.
    """

    descends = True
    __slots__ = ("type", "name", "fn", "defaults", "model_slots", "mods", "push", "pop", "item", "span",
                 "source", "settings", "index", "entry", "cast")

    def __init__(self, stype, name, fn, defaults, mods, item, source, settings, index, cast=None) -> None:
        self.type = stype
        self.name = name
        self.fn = fn
        self.defaults = defaults
        self.model_slots = [i for i, p in enumerate(stype.params) if p.kind == "model"]
        self.mods = mods
        self.push = Record(PUSH, item=item)
        self.pop = Record(POP, item=item)
        self.item = item
        self.span = (item.start, item.end)
        self.source = source
        self.settings = settings
        self.index = index
        self.entry = False
        self.cast = cast

    def realise(self, T, F, b):
        try:
            args = self.fn(F, T) + self.defaults
        except CharliError as err:
            raise err.placed(self.source, *unplaced_span(self.item, self.span)) from None
        frags = []
        for i in self.model_slots:
            ref = args[i]
            if type(ref) is not ModelRef:
                raise CharliEvaluationError(f"argument {i + 1} of `{self.name}` must be a model, not {value_kind(ref)}",
                                            self.source, *self.span)
            cn = T.cnodes[ref.node]
            key = cn.key(ref.args, ref.static, T)
            frag = T.cached(key) if key is not None else None
            if frag is None:
                if T.counters[cn.index] <= 0:
                    raise CharliEvaluationError(f"the model passed to `{self.name}` is beyond its recursion "
                                                "limit here", self.source, *self.span)
                T.counters[cn.index] -= 1
                try:
                    frag = yield cn, cn.activation(ref.static, ref.args, T), self.item
                finally:
                    T.counters[cn.index] += 1
                if key is not None:
                    T.keep(key, frag)
            frags.append(frag)
        numbers = tuple(a for i, a in enumerate(args) if i not in self.model_slots)
        cache = T.cast_caches[self.index]
        ckey = (tuple(map(id, frags)), numbers)
        hit = cache.get(ckey)
        if hit is None or any(a is not f for a, f in zip(hit[0], frags)):
            models = [[(r.geometry, f.rel[i]) for i, r in enumerate(f.prims) if r.geometry is not None]
                      for f in frags]
            try:
                geometry = check_geometry(self.type.build_from(models, args, self.settings.build))
            except CharliError as err:
                raise err if err.source is not None else err.located(self.source, *self.span) from None
            T.stats["records_rebuilt"] += 1
            rec = Record(PRIMITIVE, self.name, numbers, self.item, geometry=geometry, role=self.type.role,
                         type=self.type)
            if len(cache) > 64:
                cache.clear()
            hit = cache[ckey] = (frags, rec)
        rec = hit[1]
        made = self.cast.run(T, F, {self.name: [(rec.geometry, None)]}, rec) if self.cast is not None else [rec]
        emit_made(self, T, F, b, made)
