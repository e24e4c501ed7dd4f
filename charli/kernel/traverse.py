"""Traversal (thesis §4.5.1): compiled items in, fragments of the realisation out.

A *fragment* is the realisation of a stretch of a body — a run of items, or
a whole model instance — as its records, its primitives, and their world
matrices relative to the stretch's start (`rel`, (n, 4, 4)), plus the change
of the current matrix it leaves behind (bare transforms). Fragments compose:
a body's fragment places each child fragment under the current matrix with
one batched matrix product. Because records are values, a fragment does not
depend on where it is placed, and is cached under the inputs it was computed
from: the model, its arguments, the recursion counters of every model it can
enter, the enclosing variables it reads, and the time when it reads time.
The same cache serves the next frame: a subtree whose inputs did not change
is not visited again (DESIGN.md §3 "Incremental update").

Nesting is driven by an explicit stack of generators, never by the Python
call stack, so `max_depth` is a budget and never a RecursionError.
"""

from __future__ import annotations

import math

import numpy as np

from ..errors import CharliBudgetError, CharliError, CharliEvaluationError
from .codegen import ModelRef
from .realisation import ATTRIBUTE, POP, PRIMITIVE, PUSH, TRANSFORM, Record

IDENTITY = np.eye(4)
IDENTITY.setflags(write=False)
_NO_REL = np.zeros((0, 4, 4))
_NO_REL.setflags(write=False)
RECORD_CACHE_LIMIT = 256


class Fragment:
    __slots__ = ("records", "prims", "rel", "end")

    def __init__(self, records: list, prims: list, rel: np.ndarray, end) -> None:
        self.records = records
        self.prims = prims
        self.rel = rel      # (len(prims), 4, 4)
        self.end = end      # 4x4, or None for identity


class Builder:
    """Collects one fragment: records, primitives and their relative world matrices."""

    __slots__ = ("records", "prims", "parts", "singles", "ctm", "limit", "source")

    def __init__(self, limit: int, source) -> None:
        self.records: list = []
        self.prims: list = []
        self.parts: list = []       # arrays of relative matrices, in order
        self.singles: list = []     # pending single matrices (flushed into parts)
        self.ctm = None             # current matrix relative to the fragment's start (None: identity)
        self.limit = limit
        self.source = source

    def prim(self, rec: Record, m) -> None:
        self.records.append(rec)
        self.prims.append(rec)
        self.singles.append(IDENTITY if m is None else m)

    def fragment(self, frag: Fragment, m, item) -> None:
        if len(self.records) + len(frag.records) > self.limit:
            raise budget_error(self.limit, item, self.source)
        self.records += frag.records
        if frag.prims:
            self.prims += frag.prims
            if self.singles:
                self.parts.append(np.array(self.singles))
                self.singles = []
            self.parts.append(frag.rel if m is None else np.matmul(m, frag.rel))

    def finish(self) -> Fragment:
        parts = self.parts
        if self.singles:
            parts.append(np.array(self.singles))
        if not parts:
            rel = _NO_REL
        elif len(parts) == 1:
            rel = parts[0]
        else:
            rel = np.concatenate(parts)
        return Fragment(self.records, self.prims, rel, self.ctm)


def budget_error(limit: int, item, source) -> CharliBudgetError:
    start, end = (item.start, item.end) if item is not None else (None, None)
    return CharliBudgetError(f"the realisation would exceed max_records ({limit:,} records) here",
                             source if item is not None else None, start, end,
                             hint="raise the kernel's max_records, or lower a recursion's limit")


def then(ctm, m):
    """The current matrix after concatenating `m` (None stands for the identity)."""
    if ctm is None:
        return m
    return ctm @ m


class Traversal:
    """The state of one kernel's traversals: context, caches across frames, and counters."""

    def __init__(self, program, settings) -> None:
        self.program = program
        self.settings = settings
        self.cnodes = program.cnodes
        self.time = 0.0
        self.frame = 0.0
        self.counters: list[int] = [0] * len(program.cnodes)
        self.cache: dict = {}       # fragments used by the traversal under way
        self.previous: dict = {}    # fragments of the last traversal: reused, or dropped after this one
        self.stats: dict[str, int] = {}
        self.depth = 0

    # -------------------------------------------------------------------- caches
    def cached(self, key):
        frag = self.cache.get(key)
        if frag is None:
            frag = self.previous.pop(key, None)
            if frag is not None:
                self.cache[key] = frag
        return frag

    def count(self, name: str, n: int = 1) -> None:
        self.stats[name] = self.stats.get(name, 0) + n

    # -------------------------------------------------------------------- the run
    def run(self, time: float, frame: float) -> Fragment:
        """Traverse the whole description at one instant; the root fragment."""
        self.time = time
        self.frame = frame
        self.stats = {"records_evaluated": 0, "records_rebuilt": 0, "subtrees_skipped": 0,
                      "instances": 0, "casts_performed": 0}
        program = self.program
        counters = self.counters
        for cn in program.cnodes:
            counters[cn.index] = cn.initial_counter(self)
        root = program.root
        frame_record = [None] * root.nslots
        for slot, fn in root.var_inits:
            frame_record[slot] = fn(frame_record, self) if fn is not None else 0.0
        try:
            frag = self.drive(root.body_generator(self, frame_record))
        except CharliError as err:
            if err.frame is None:
                err.frame = int(frame)
            raise
        self.previous = self.cache
        self.cache = {}
        return frag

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
            if len(stack) > max_depth:
                cnode, _, item = request
                raise CharliBudgetError(
                    f"models nest more than max_depth ({max_depth:,}) levels deep here",
                    self.program.source, item.start, item.end,
                    hint="a recursion's limit may be too high; raise the kernel's max_depth if it is meant")
            cnode, frame_record, item = request
            stack.append(cnode.body_generator(self, frame_record))
            send = None


# ---------------------------------------------------------------------------- compiled items


class Piece:
    """A compiled item (or run of items) of a body. `descends` pieces are generators."""

    descends = False
    __slots__ = ()


class RecordMaker:
    """Builds (and caches, by evaluated parameters) the record of one type at one item."""

    __slots__ = ("kind", "type", "name", "item", "fn", "const", "cache", "defaults", "span",
                 "source", "settings")

    def __init__(self, kind, stype, name, item, fn, defaults, span, source, settings) -> None:
        self.kind = kind
        self.type = stype
        self.name = name
        self.item = item
        self.fn = fn              # f(F, T) -> args tuple
        self.const = None         # the record, built once, when the arguments are constant
        self.cache: dict = {}
        self.defaults = defaults  # tuple appended to the given arguments
        self.span = span
        self.source = source
        self.settings = settings

    def record(self, F, T) -> Record:
        rec = self.const
        if rec is not None:
            return rec
        params = self.fn(F, T)
        if self.defaults:
            params = params + self.defaults
        rec = self.cache.get(params)
        if rec is None:
            rec = self.build(params, T)
            if len(self.cache) >= RECORD_CACHE_LIMIT:
                self.cache.clear()
            self.cache[params] = rec
        return rec

    def build(self, params: tuple, T) -> Record:
        """Check the evaluated parameters against the signature and make the record."""
        stype = self.type
        sig = stype.params
        for i, v in enumerate(params):
            p = sig[min(i, len(sig) - 1)] if sig else None
            if p is None:
                break
            t = type(v)
            ok = ((p.kind == "number" and t is float and math.isfinite(v))
                  or (p.kind == "point" and t is tuple and all(math.isfinite(x) for x in v))
                  or (p.kind == "string" and t is str))
            if not ok:
                what = {float: "a number", tuple: "a point", str: "a string",
                        ModelRef: "a model"}.get(t, t.__name__)
                if t in (float, tuple) and p.kind == ("number" if t is float else "point"):
                    msg = f"argument {i + 1} of `{self.name}` ({p.name}) is not finite: {v!r}"
                else:
                    msg = f"argument {i + 1} of `{self.name}` ({p.name}) must be {_article(p.kind)}, not {what}"
                raise CharliEvaluationError(msg, self.source, *self.span)
            if p.choices and v not in p.choices:
                raise CharliEvaluationError(f"argument {i + 1} of `{self.name}` must be one of "
                                            + ", ".join(repr(c) for c in p.choices), self.source, *self.span)
        if T is not None:
            T.stats["records_rebuilt"] += 1
        try:
            return make_record(self.kind, stype, self.name, params, self.item, self.settings)
        except CharliError as err:
            if err.source is None:
                raise err.located(self.source, *self.span) from None
            raise


def _article(kind: str) -> str:
    return {"number": "a number", "point": "a point", "string": "a string", "model": "a model"}[kind]


def make_record(kind: str, stype, name: str, params: tuple, item, settings) -> Record:
    if kind is TRANSFORM:
        m = stype.matrix(params)
        m.setflags(write=False)
        return Record(TRANSFORM, name, params, item, matrix=m, type=stype)
    if kind is ATTRIBUTE:
        return Record(ATTRIBUTE, name, params, item, key=stype.key, value=stype.value(params), type=stype)
    geometry = settings.geometry(stype, params)
    return Record(PRIMITIVE, name, params, item, geometry=geometry, role=stype.role, type=stype)


class Modified:
    """The transforms and attributes written after a statement, evaluated together."""

    __slots__ = ("transforms", "attributes", "chain_cache", "const_chain", "const_records")

    def __init__(self, transforms: list[RecordMaker], attributes: list[RecordMaker]) -> None:
        self.transforms = transforms[::-1]   # emitted outermost first (DESIGN.md §2)
        self.attributes = attributes
        self.chain_cache: dict = {}
        self.const_chain = None
        self.const_records = None
        if all(m.const is not None for m in transforms) and all(m.const is not None for m in attributes):
            recs = [m.const for m in self.transforms] + [m.const for m in self.attributes]
            self.const_records = recs
            self.const_chain = chain([m.const for m in self.transforms])

    def evaluate(self, F, T) -> tuple[list, object]:
        """(records of the modifiers in emission order, the product of their matrices or None)."""
        if self.const_records is not None:
            return self.const_records, self.const_chain
        trs = [m.record(F, T) for m in self.transforms]
        recs = trs + [m.record(F, T) for m in self.attributes]
        key = tuple(map(id, trs))
        m = self.chain_cache.get(key)
        if m is None:
            m = chain(trs)
            if len(self.chain_cache) >= RECORD_CACHE_LIMIT:
                self.chain_cache.clear()
            self.chain_cache[key] = m
        return recs, m


def chain(trs: list[Record]):
    """The product of transform matrices in emission order (None when there are none)."""
    m = None
    for r in trs:
        m = r.matrix if m is None else m @ r.matrix
    if m is not None and m.flags.writeable:
        m.setflags(write=False)
    return m


class PrimPiece(Piece):
    """A primitive statement: `cube(1) scale(1, 2, 1) rotatez(30)`."""

    __slots__ = ("maker", "mods", "push", "pop")

    def __init__(self, maker: RecordMaker, mods: Modified | None, item) -> None:
        self.maker = maker
        self.mods = mods
        self.push = Record(PUSH, item=item)
        self.pop = Record(POP, item=item)

    def realise(self, T, F, b: Builder) -> None:
        rec = self.maker.record(F, T)
        if len(b.records) >= b.limit:
            raise budget_error(b.limit, self.push.item, b.source)
        mods = self.mods
        if mods is None:
            b.prim(rec, b.ctm)
            T.stats["records_evaluated"] += 1
            return
        recs, m = mods.evaluate(F, T)
        out = b.records
        out.append(self.push)
        out += recs
        b.prim(rec, then(b.ctm, m) if m is not None else b.ctm)
        out.append(self.pop)
        T.stats["records_evaluated"] += len(recs) + 3


class TransformPiece(Piece):
    """A bare transform: concatenates onto the current matrix for the rest of the body."""

    __slots__ = ("maker",)

    def __init__(self, maker: RecordMaker) -> None:
        self.maker = maker

    def realise(self, T, F, b: Builder) -> None:
        rec = self.maker.record(F, T)
        b.records.append(rec)
        b.ctm = then(b.ctm, rec.matrix)
        T.stats["records_evaluated"] += 1


class AttributePiece(Piece):
    __slots__ = ("maker",)

    def __init__(self, maker: RecordMaker) -> None:
        self.maker = maker

    def realise(self, T, F, b: Builder) -> None:
        b.records.append(self.maker.record(F, T))
        T.stats["records_evaluated"] += 1


class AssignPiece(Piece):
    __slots__ = ("fn", "up", "slot")

    def __init__(self, fn, up: int, slot: int) -> None:
        self.fn = fn
        self.up = up
        self.slot = slot

    def realise(self, T, F, b: Builder) -> None:
        value = self.fn(F, T)
        target = F
        for _ in range(self.up):
            target = target[0]
        target[self.slot] = value


def realise_pieces(T, pieces: list, F, b: Builder):
    for p in pieces:
        if p.descends:
            yield from p.realise(T, F, b)
        else:
            p.realise(T, F, b)


class IfPiece(Piece):
    """`if`: the chosen branch is realised in line (its bare transforms carry on after the `if`)."""

    descends = True
    __slots__ = ("cond", "then", "orelse", "span", "source")

    def __init__(self, cond, then: list, orelse: list, span, source) -> None:
        self.cond = cond
        self.then = then
        self.orelse = orelse
        self.span = span
        self.source = source

    def realise(self, T, F, b: Builder):
        v = self.cond(F, T)
        if type(v) is not float:
            raise CharliEvaluationError("an `if` condition must be a number", self.source, *self.span)
        branch = self.then if v != 0.0 else self.orelse
        if branch:
            yield from realise_pieces(T, branch, F, b)


class ForPiece(Piece):
    descends = True
    __slots__ = ("first", "last", "slot", "body", "span", "source")

    def __init__(self, first, last, slot: int, body: list, span, source) -> None:
        self.first = first
        self.last = last
        self.slot = slot
        self.body = body
        self.span = span
        self.source = source

    def realise(self, T, F, b: Builder):
        a, z = self.first(F, T), self.last(F, T)
        if type(a) is not float or type(z) is not float or not (math.isfinite(a) and math.isfinite(z)):
            raise CharliEvaluationError("the bounds of a `for` must be finite numbers", self.source, *self.span)
        lo, hi = math.ceil(a - 1e-9), math.floor(z + 1e-9)
        if hi - lo + 1 > T.settings.max_records:
            raise CharliBudgetError(f"this loop would run {hi - lo + 1:,} times, more than max_records "
                                    f"({T.settings.max_records:,})", self.source, *self.span)
        body, slot = self.body, self.slot
        for i in range(lo, hi + 1):
            F[slot] = float(i)
            yield from realise_pieces(T, body, F, b)


class InstancePiece(Piece):
    """A reference to a model (by name, or through a parameter holding a model)."""

    descends = True
    __slots__ = ("cnode", "param", "args", "const_args", "mods", "static_up", "push", "pop", "item",
                 "span", "source")

    def __init__(self, cnode, param, args, const_args, mods, static_up, item, source) -> None:
        self.cnode = cnode            # the model, or None when it comes through a parameter
        self.param = param            # f(F) -> ModelRef, for a parameter holding a model
        self.args = args              # f(F, T) -> args tuple
        self.const_args = const_args
        self.mods = mods
        self.static_up = static_up
        self.push = Record(PUSH, item=item)
        self.pop = Record(POP, item=item)
        self.item = item
        self.span = (item.start, item.end)
        self.source = source

    def realise(self, T, F, b: Builder):
        if self.cnode is not None:
            cn = self.cnode
            args = self.const_args if self.const_args is not None else self.args(F, T)
            static = F
            for _ in range(self.static_up):
                static = static[0]
        else:
            ref = self.param(F)
            if type(ref) is not ModelRef:
                raise CharliEvaluationError(f"`{self.item.name}` must hold a model to be instanced, not "
                                            f"{'a number' if type(ref) is float else 'a point' if type(ref) is tuple else 'a string'}",
                                            self.source, *self.span)
            cn = T.cnodes[ref.node]
            args = ref.args
            static = ref.static
        counters = T.counters
        index = cn.index
        if counters[index] <= 0:
            return  # the recursion limit refuses this instance
        if self.mods is not None:
            recs, m = self.mods.evaluate(F, T)
        else:
            recs, m = (), None
        key = cn.key(args, static, T)
        frag = T.cached(key) if key is not None else None
        if frag is None:
            counters[index] -= 1
            frame_record = cn.activation(static, args, T)
            T.stats["instances"] += 1
            frag = yield cn, frame_record, self.item
            counters[index] += 1
            if key is not None:
                T.cache[key] = frag
        else:
            T.stats["subtrees_skipped"] += 1
        out = b.records
        out.append(self.push)
        out += recs
        b.fragment(frag, then(b.ctm, m) if m is not None else b.ctm, self.item)
        out.append(self.pop)
        T.stats["records_evaluated"] += len(recs) + 2


class RunPiece(Piece):
    """A run of items whose realisation cannot change with time: realised once per distinct input."""

    descends = True
    __slots__ = ("pieces", "reads", "reach", "ident")

    def __init__(self, pieces: list, reads, reach: tuple, ident: int) -> None:
        self.pieces = pieces
        self.reads = reads      # f(F) -> tuple of the values the run reads, or None
        self.reach = reach      # node indices whose counters the run depends on
        self.ident = ident

    def realise(self, T, F, b: Builder):
        counters = T.counters
        key = ("run", self.ident, self.reads(F) if self.reads is not None else (),
               tuple(counters[i] for i in self.reach))
        frag = T.cached(key)
        if frag is None:
            sub = Builder(b.limit, b.source)
            yield from realise_pieces(T, self.pieces, F, sub)
            frag = sub.finish()
            T.cache[key] = frag
        else:
            T.stats["subtrees_skipped"] += 1
        b.fragment(frag, b.ctm, None)
        if frag.end is not None:
            b.ctm = then(b.ctm, frag.end)
