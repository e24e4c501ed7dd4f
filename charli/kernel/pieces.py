"""Pieces: the compiled items of a body, each able to realise itself and to patch itself.

`realise` appends the piece's records to a `Builder` (a full traversal).
`patch` re-evaluates the piece in place in the current realisation, at the
offsets it had last time, when the structure of the scene has not changed:
the thesis's lazy traversal (§3.4.4), stepping through the existing
realisation in step with the description. `patch` returns False when the
piece can no longer be patched (its record count changed, or a bare
transform moved everything after it); the traversal then rebuilds.

Records are built by `RecordMaker`s and cached by evaluated parameters in the
traversal (not the program), so a fresh traversal really builds them.
"""

from __future__ import annotations

import math

import numpy as np

from ..errors import CharliBudgetError, CharliError, CharliEvaluationError
from .codegen import ModelRef
from .realisation import ATTRIBUTE, POP, PRIMITIVE, PUSH, TRANSFORM, Record, made_record, mark, transform_matrix
from .settings import check_geometry, check_value

RECORD_CACHE_LIMIT = 256
# products of a statement's transforms, kept so that an unchanged chain is the same matrix object
# (how an instance's entry sees that it did not move); few are needed, and a scene has many
CHAIN_CACHE_LIMIT = 8
GEOMETRY, PLACEMENT, LOOK = "geometry", "transform", "attributes"
IDENTITY = np.eye(4)
IDENTITY.setflags(write=False)


def then(ctm, m):
    """The current matrix after concatenating `m` (None stands for the identity)."""
    if ctm is None:
        return m
    if m is None:
        return ctm
    return ctm @ m


def budget_error(limit: int, item, source) -> CharliBudgetError:
    start, end = (item.start, item.end) if item is not None else (None, None)
    return CharliBudgetError(f"the realisation would exceed max_records ({limit:,} records) here",
                             source if item is not None else None, start, end,
                             hint="raise the kernel's max_records, or lower a recursion's limit")


def _article(kind: str) -> str:
    return {"number": "a number", "point": "a point", "string": "a string", "model": "a model"}[kind]


def _what(v) -> str:
    return {float: "a number", tuple: "a point", str: "a string", ModelRef: "a model"}.get(type(v), type(v).__name__)


# ---------------------------------------------------------------------------- records


class RecordMaker:
    """Builds the record of one type at one place, cached (in the traversal) by evaluated parameters."""

    __slots__ = ("kind", "type", "name", "item", "fn", "const", "defaults", "at", "source", "settings",
                 "index", "volatile", "numbers", "checked")

    def __init__(self, kind, stype, name, item, fn, defaults, at, source, settings, index: int) -> None:
        self.kind = kind
        self.type = stype
        self.name = name
        self.item = item
        self.fn = fn              # f(F, T) -> args tuple (None when constant)
        self.const = None         # the parameters, evaluated at load, when they are constant
        self.defaults = defaults  # tuple appended to the given arguments
        self.at = at              # what the record is made for (the item or modifier): its span
        self.source = source
        self.settings = settings
        self.index = index        # of this maker's record caches in the traversal
        self.volatile = bool(getattr(stype, "volatile", False))
        # every parameter a plain number (rotatey, translate, colour): checked by a fast path
        self.numbers = settings.plain_numbers(stype)
        self.checked = None       # the constant parameters once checked (and -0.0 normalised)

    @property
    def span(self) -> tuple[int, int]:
        """Where the record's statement or modifier is written (read from it when an error needs it:
        a tuple a maker would weigh on a field of half a million statements)."""
        return self.at.start, self.at.end

    def arg_span(self, i: int) -> tuple[int, int]:
        """Where argument i is written (the statement or modifier when it is a default)."""
        args = getattr(self.at, "args", None)
        if args and i < len(args) and getattr(args[i], "start", -1) >= 0:
            return args[i].start, args[i].end
        return self.span

    def record(self, F, T) -> Record:
        params = self.const
        if params is not None:
            # constant parameters: the record is built by the first traversal that needs it
            rec = T.const_records[self.index]
            if rec is None or self.volatile:
                if params is self.checked:  # checked by an earlier traversal: only the record is made
                    rec = self.made(params, T, lazy=True)
                else:
                    rec = self.build(params, T, False)  # (a transform's matrix computed: a bad one fails here)
                    self.const = self.checked = rec.params
                T.const_records[self.index] = rec
            return rec
        try:
            params = self.fn(F, T)
        except CharliError as err:  # (compiled code places its errors; one from a plug-in may not be)
            if err.source is None:
                raise err.located(self.source, *self.span) from None
            raise
        if self.defaults:
            params = params + self.defaults
        cache = T.record_caches.get(self.index)
        if cache is None:  # (made when first needed: most makers of a large scene are constant)
            cache = T.record_caches[self.index] = {}
        rec = cache.get(params)
        if rec is None or self.volatile:
            rec = self.build(params, T)
            if len(cache) >= RECORD_CACHE_LIMIT:
                cache.clear()
            cache[params] = rec
        return rec

    def build(self, params: tuple, T, share: bool = True) -> Record:
        """Check the evaluated parameters against the signature and make the record.

        -0.0 becomes 0.0: the two compare equal, so they share a cache entry,
        and a record must not depend on which of them came first. Parameters
        without a -0.0 are kept as they are (one tuple, not a copy).
        """
        if (0.0 in params or any(type(v) is tuple and 0.0 in v for v in params)) and _negative_zero(params):
            params = tuple(v + 0.0 if type(v) is float else tuple(x + 0.0 for x in v) if type(v) is tuple
                           else v for v in params)
        if self.numbers:  # the loop below, for a signature of plain numbers
            for v in params:
                if type(v) is not float or v - v != 0.0:  # (not a number, or inf or nan)
                    break
            else:
                return self.made(params, T, share=share)
        sig = self.type.params
        last = len(sig) - 1
        for i, v in enumerate(params):
            if last < 0:
                break
            p = sig[i] if i < last else sig[last]
            t = type(v)
            kind = p.kind
            if kind == "number":
                ok = t is float and math.isfinite(v)
            elif kind == "point":
                ok = t is tuple and all(math.isfinite(x) for x in v)
            else:
                ok = t is str if kind == "string" else True
            if not ok:
                if (t is float and kind == "number") or (t is tuple and kind == "point"):
                    msg = f"argument {i + 1} of `{self.name}` ({p.name}) is not finite: {v!r}"
                else:
                    msg = f"argument {i + 1} of `{self.name}` ({p.name}) must be {_article(kind)}, not {_what(v)}"
                raise CharliEvaluationError(msg, self.source, *self.arg_span(i))
            if p.choices and v not in p.choices:
                raise CharliEvaluationError(f"argument {i + 1} of `{self.name}` must be one of "
                                            + ", ".join(repr(c) for c in p.choices), self.source,
                                            *self.arg_span(i))
        return self.made(params, T, share=share)

    def made(self, params: tuple, T, lazy: bool = False, share: bool = True) -> Record:
        """The record for checked parameters (its matrix, attribute value or geometry built or shared;
        `lazy`: a transform's matrix left to be computed when needed; `share`: a transform's matrix
        shared with other statements through the settings, else its own — a constant statement's,
        which its record drops once its product is made)."""
        if T is not None:
            T.stats["records_rebuilt"] += 1
        kind, stype = self.kind, self.type
        try:
            if kind is TRANSFORM:
                if lazy:
                    data = None
                elif share:
                    data = self.settings.matrix(stype, params)
                else:
                    data = stype.matrix(params)
                    data.setflags(write=False)
            elif kind is ATTRIBUTE:
                data = (stype.key, check_value(stype.value(params)))
            else:
                data = self.settings.geometry(stype, params)  # (checked to be finite when built)
        except CharliError as err:
            if err.source is None:
                raise err.located(self.source, *self.span) from None
            raise
        return made_record(kind, self.name, params, self.item, stype, data)


def _negative_zero(params: tuple) -> bool:
    """Whether a -0.0 is among evaluated parameters (numbers, or the parts of points)."""
    for v in params:
        t = type(v)
        if t is float:
            if v == 0.0 and math.copysign(1.0, v) < 0.0:
                return True
        elif t is tuple:
            for x in v:
                if type(x) is float and x == 0.0 and math.copysign(1.0, x) < 0.0:
                    return True
    return False


def make_record(kind: str, stype, name: str, params: tuple, item, settings) -> Record:
    if kind is TRANSFORM:
        return made_record(TRANSFORM, name, params, item, stype, settings.matrix(stype, params))
    if kind is ATTRIBUTE:
        return made_record(ATTRIBUTE, name, params, item, stype, (stype.key, stype.value(params)))
    return made_record(PRIMITIVE, name, params, item, stype, settings.geometry(stype, params))


class Modified:
    """The transforms and attributes written after a statement, evaluated together.

    `varying` lists the makers a patch re-evaluates, with their offsets among
    the records (transforms first, in emission order, then attributes): the
    others are constant, and their records already stand in the realisation.
    """

    __slots__ = ("transforms", "attributes", "constant", "index", "count", "ntr", "varying", "keep")

    def __init__(self, transforms: list[RecordMaker], attributes: list[RecordMaker], index: int) -> None:
        self.transforms = tuple(transforms[::-1])   # emitted outermost first (DESIGN.md §2)
        self.attributes = tuple(attributes)
        self.count = len(transforms) + len(attributes)
        self.ntr = len(transforms)
        self.index = index                   # of this statement's caches in the traversal
        self.varying = tuple((off, m) for off, m in enumerate((*self.transforms, *attributes))
                             if m.const is None or m.volatile)
        self.constant = not self.varying
        # whether the product of a single constant transform is kept (the same matrix object each
        # time: how an instance sees that it did not move); a primitive statement needs no such
        # identity, and a field's cubes would each keep a matrix
        self.keep = True

    def evaluate(self, F, T) -> tuple[list, object]:
        """(records of the modifiers in emission order, the product of their matrices or None)."""
        if self.constant:
            done = T.const_mods[self.index]
            if done is None:
                # the records, then their product: one tuple a statement (a field has half a million)
                trs = [m.record(F, T) for m in self.transforms]
                product = chain(trs)
                for r in trs:
                    r.data = None  # the records' matrices: computed again if asked for (`Record.matrix`)
                done = T.const_mods[self.index] = (*trs, *[m.record(F, T) for m in self.attributes],
                                                   product if self.keep or self.ntr != 1 else None)
                return done[:-1], product
            product = done[-1]
            if product is None and self.ntr:  # one transform, not kept: its matrix again
                product = transform_matrix(done[0])
            return done[:-1], product
        trs = [m.record(F, T) for m in self.transforms]
        recs = trs + [m.record(F, T) for m in self.attributes] if self.attributes else trs
        cache = T.chain_caches.get(self.index)
        if cache is None:
            cache = T.chain_caches[self.index] = {}
        key = tuple(map(id, trs))
        hit = cache.get(key)
        if hit is not None and hit[0] == trs:
            return recs, hit[1]
        m = chain(trs)
        if len(cache) >= CHAIN_CACHE_LIMIT:
            cache.clear()
        cache[key] = (trs, m)
        return recs, m


def chain(trs: list[Record]):
    """The product of transform matrices in emission order (None when there are none)."""
    m = None
    for r in trs:
        m = transform_matrix(r) if m is None else m @ transform_matrix(r)
    if m is not None and m.flags.writeable:
        m.setflags(write=False)
    return m


# ---------------------------------------------------------------------------- pieces


class Piece:
    """A compiled item (or run of items) of a body.

    `descends`: realise() is a generator (it may instance models). `entry`: the
    piece is re-evaluated when its body is patched (it varies with time, or it
    assigns a variable).
    """

    descends = False
    entry = False

    def patch(self, T, e, F, R, P, W, rbase: int, pbase: int, M, dirty: dict) -> bool:
        return False


def realise_pieces(T, pieces: list, F, b):
    for p in pieces:
        if p.descends:
            yield from p.realise(T, F, b)
        else:
            p.realise(T, F, b)


class PrimPiece(Piece):
    """A primitive statement: `cube(1) scale(1, 2, 1) rotatez(30)`."""

    __slots__ = ("maker", "mods", "push", "pop", "entry", "cast")

    def __init__(self, maker: RecordMaker, mods: Modified | None, item, cast: CastStage | None = None) -> None:
        self.maker = maker
        self.mods = mods
        if mods is not None:
            mods.keep = False  # (a primitive statement is patched by its records, not by its matrix)
        self.push = mark(PUSH, item)
        self.pop = mark(POP, item)
        self.entry = False
        self.cast = cast

    def realise(self, T, F, b) -> None:
        rec = self.maker.record(F, T)
        if len(b.records) >= b.limit:
            raise budget_error(b.limit, self.push.item, b.source)
        if self.cast is not None:
            self.realise_cast(T, F, b, rec)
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

    def realise_cast(self, T, F, b, rec) -> None:
        made = self.cast.run(T, F, {rec.type.name: [(rec.geometry, None)]}, rec)
        emit_made(self, T, F, b, made)

    def patch(self, T, e, F, R, P, W, rbase, pbase, M, dirty) -> bool:
        """Re-evaluate the varying records in place; a changed transform queues the primitive's
        world matrix, computed with the others' after the patch (`Traversal.place_moved`)."""
        if self.cast is not None:
            return False  # a cast can change how many primitives it makes: rebuild
        pos = rbase + e.rec_off
        p = pbase + e.prim_off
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
                T.moved.append((p, then(M, e.ctm), R[base:base + ntr]))
            pos = base + mods.count
        maker = self.maker
        if maker.const is None or maker.volatile:
            rec = maker.record(F, T)
            T.stats["records_evaluated"] += 1
            if R[pos] is not rec:
                R[pos] = rec
                P[p] = rec
                dirty.setdefault(p, set()).add(GEOMETRY)
        if look:
            dirty.setdefault(p, set()).add(LOOK)
        return True


def emit_made(piece, T, F, b, made: list[Record]) -> None:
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

    def realise(self, T, F, b) -> None:
        rec = self.maker.record(F, T)
        b.records.append(rec)
        b.ctm = then(b.ctm, rec.matrix)
        T.stats["records_evaluated"] += 1

    def patch(self, T, e, F, R, P, W, rbase, pbase, M, dirty) -> bool:
        T.stats["records_evaluated"] += 1
        return R[rbase + e.rec_off] is self.maker.record(F, T)  # moving everything after it: rebuild


class AttributePiece(Piece):
    __slots__ = ("maker", "entry")

    def __init__(self, maker: RecordMaker) -> None:
        self.maker = maker
        self.entry = False

    def realise(self, T, F, b) -> None:
        b.records.append(self.maker.record(F, T))
        T.stats["records_evaluated"] += 1

    def patch(self, T, e, F, R, P, W, rbase, pbase, M, dirty) -> bool:
        T.stats["records_evaluated"] += 1
        return R[rbase + e.rec_off] is self.maker.record(F, T)


class AssignPiece(Piece):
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

    def patch(self, T, e, F, R, P, W, rbase, pbase, M, dirty) -> bool:
        self.realise(T, F, None)
        return True


class BlockPiece(Piece):
    """Shared by `if` and `for`: patching realises the block again and writes it in place."""

    descends = True

    def patch(self, T, e, F, R, P, W, rbase, pbase, M, dirty) -> bool:
        from .traverse import Builder

        b = Builder(T.settings.max_records, T.program.source)
        b.ctm = e.ctm
        T.drive(self.realise(T, F, b))
        frag = b.finish()
        if len(frag.records) != e.rec_len or len(frag.prims) != e.prim_len or frag.end is not e.ctm_after:
            return False
        r0, p0 = rbase + e.rec_off, pbase + e.prim_off
        for i, rec in enumerate(frag.records, r0):
            if rec.kind is ATTRIBUTE and R[i] is not rec:
                return False  # a bare attribute in the block reaches past it: rebuild
        R[r0:r0 + e.rec_len] = frag.records
        for i, rec in enumerate(frag.prims):
            if P[p0 + i] is not rec:
                P[p0 + i] = rec
                dirty.setdefault(p0 + i, set()).add(GEOMETRY)
        if e.prim_len:
            rows = frag.rel if M is None else M @ frag.rel
            changed = (W[p0:p0 + e.prim_len] != rows).any(axis=(1, 2))
            W[p0:p0 + e.prim_len] = rows
            for i in changed.nonzero()[0]:
                dirty.setdefault(p0 + int(i), set()).add(PLACEMENT)
        return True


class IfPiece(BlockPiece):
    """`if`: the chosen branch is realised in line (its bare transforms carry on after the `if`)."""

    __slots__ = ("cond", "then", "orelse", "span", "source", "entry")

    def __init__(self, cond, then: list, orelse: list, span, source) -> None:
        self.cond = cond
        self.then = then
        self.orelse = orelse
        self.span = span
        self.source = source
        self.entry = False

    def realise(self, T, F, b):
        v = self.cond(F, T)
        if type(v) is not float:
            raise CharliEvaluationError("an `if` condition must be a number", self.source, *self.span)
        branch = self.then if v != 0.0 else self.orelse
        if branch:
            yield from realise_pieces(T, branch, F, b)


class ForPiece(BlockPiece):
    __slots__ = ("first", "last", "slot", "body", "span", "source", "entry")

    def __init__(self, first, last, slot: int, body: list, span, source) -> None:
        self.first = first
        self.last = last
        self.slot = slot
        self.body = body
        self.span = span
        self.source = source
        self.entry = False

    def realise(self, T, F, b):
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
                 "span", "source", "entry", "cast")

    def __init__(self, cnode, param, args, const_args, mods, static_up, item, source, cast=None) -> None:
        self.cast = cast              # `model cast to ...`: the model's realisation is converted
        self.cnode = cnode            # the model, or None when it comes through a parameter
        self.param = param            # f(F) -> ModelRef, for a parameter holding a model
        self.args = args              # f(F, T) -> args tuple
        self.const_args = const_args
        self.mods = mods
        self.static_up = static_up
        self.push = mark(PUSH, item)
        self.pop = mark(POP, item)
        self.item = item
        self.span = (item.start, item.end)
        self.source = source
        self.entry = False

    def target(self, F, T):
        """(compiled node, evaluated arguments, static link) of this instance."""
        if self.cnode is not None:
            args = self.const_args if self.const_args is not None else self.args(F, T)
            static = F
            for _ in range(self.static_up):
                static = static[0]
            return self.cnode, args, static
        ref = self.param(F)
        if type(ref) is not ModelRef:
            raise CharliEvaluationError(f"`{self.item.name}` must hold a model to be instanced, not "
                                        f"{_what(ref)}", self.source, *self.span)
        return T.cnodes[ref.node], ref.args, ref.static

    def realise(self, T, F, b):
        cn, args, static = self.target(F, T)
        counters = T.counters
        index = cn.index
        if counters[index] <= 0:
            b.child = None
            b.chain = None
            return  # the recursion limit refuses this instance
        if self.mods is not None:
            recs, m = self.mods.evaluate(F, T)
        else:
            recs, m = (), None
        key = cn.key(args, static, T)
        frag = T.cached(key) if key is not None else None
        if frag is None:
            counters[index] -= 1
            try:
                frame_record = cn.activation(static, args, T)
                T.stats["instances"] += 1
                frag = yield cn, frame_record, self.item
            finally:
                counters[index] += 1
            if key is not None:
                T.keep(key, frag)
        else:
            T.stats["subtrees_skipped"] += 1
        out = b.records
        out.append(self.push)
        out += recs
        if self.cast is not None:
            place = then(b.ctm, m)
            made = self.cast.run(T, F, lambda: cast_pieces(frag), frag)  # (grouped only when new)
            for r in made:
                b.prim(r, place)
            T.stats["records_evaluated"] += len(made)
        else:
            b.fragment(frag, then(b.ctm, m), self.item)
        out.append(self.pop)
        b.child, b.child_key, b.chain = frag, key, m
        T.stats["records_evaluated"] += len(recs) + 2

    def patch(self, T, e, F, R, P, W, rbase, pbase, M, dirty) -> bool:
        if self.cast is not None:
            return False  # the model's cast may make other primitives: rebuild
        cn, args, static = self.target(F, T)
        counters = T.counters
        index = cn.index
        if counters[index] <= 0:
            return e.child is None  # refused then and now
        if e.child is None:
            return False
        look = False
        if self.mods is not None:
            recs, m = self.mods.evaluate(F, T)
            pos = rbase + e.rec_off + 1
            for i, r in enumerate(recs, pos):
                if R[i] is not r:
                    R[i] = r
                    look = look or r.kind is ATTRIBUTE
        else:
            recs, m = (), None
        T.stats["records_evaluated"] += len(recs) + 2
        key = cn.key(args, static, T)
        moved = m is not e.chain
        placement = then(then(M, e.ctm), m)
        child_rbase = rbase + e.rec_off + 1 + len(recs)
        child_pbase = pbase + e.prim_off
        if look:  # an attribute written after the instance changed: every primitive in it looks different
            for i in range(child_pbase, child_pbase + e.prim_len):
                dirty.setdefault(i, set()).add(LOOK)
        if key is not None and key == e.child_key and not e.patched:
            T.stats["subtrees_skipped"] += 1
            if moved:
                e.chain = m
                self._place(e.child, placement, W, child_pbase, dirty)
            return True
        if (key is not None and e.child_key is not None and not moved and e.child.entries is not None
                and key[:4] == e.child_key[:4] and T.patch_depth < 64):
            # the same instance at another time: patch inside it
            counters[index] -= 1
            T.patch_depth += 1
            T.stats["subtrees_skipped"] += e.child.passed
            try:
                Fc = cn.activation(static, args, T)
                ok = T.patch_body(e.child_live(), Fc, R, P, W, child_rbase, child_pbase, placement, dirty)
            finally:
                counters[index] += 1
                T.patch_depth -= 1
            if ok:
                e.child_key = key
                e.patched = True
            return ok
        # a different instance: realise it, and write it in place if it has the same shape
        frag = T.cached(key) if key is not None else None
        if frag is None:
            counters[index] -= 1
            try:
                frag = T.drive(cn.body_generator(T, cn.activation(static, args, T)))
            finally:
                counters[index] += 1
            T.stats["instances"] += 1
            if key is not None:
                T.keep(key, frag)
        n_rec, n_prim = len(frag.records), len(frag.prims)
        if n_rec != len(e.child.records) or n_prim != len(e.child.prims):
            return False
        look = any(rec.kind is ATTRIBUTE and R[i] is not rec
                   for i, rec in enumerate(frag.records, child_rbase))
        R[child_rbase:child_rbase + n_rec] = frag.records
        for i, rec in enumerate(frag.prims, child_pbase):
            if P[i] is not rec:
                P[i] = rec
                dirty.setdefault(i, set()).add(GEOMETRY)
            if look:
                dirty.setdefault(i, set()).add(LOOK)
        e.child, e.child_key, e.chain, e.patched, e.live = frag, key, m, False, None
        self._place(frag, placement, W, child_pbase, dirty)
        return True

    @staticmethod
    def _place(frag, placement, W, p0: int, dirty: dict) -> None:
        """Write the world matrices of a child's primitives; mark those that moved."""
        n = len(frag.prims)
        if not n:
            return
        rows = frag.rel if placement is None else placement @ frag.rel
        moved = (W[p0:p0 + n] != rows).any(axis=(1, 2))
        W[p0:p0 + n] = rows
        for i in moved.nonzero()[0]:
            dirty.setdefault(p0 + int(i), set()).add(PLACEMENT)


class RunPiece(Piece):
    """A run of items whose realisation cannot change with time: realised once per distinct input."""

    descends = True
    __slots__ = ("pieces", "reads", "reach", "ident")

    def __init__(self, pieces: list, reads, reach: tuple, ident: int) -> None:
        self.pieces = pieces
        self.reads = reads      # f(F) -> tuple of the values the run reads, or None
        self.reach = reach      # node indices whose counters the run depends on
        self.ident = ident

    def realise(self, T, F, b):
        from .traverse import Builder

        counters = T.counters
        key = ("run", self.ident, self.reads(F) if self.reads is not None else (),
               tuple(counters[i] for i in self.reach))
        frag = T.cached(key)
        if frag is None:
            sub = Builder(b.limit, b.source)
            yield from realise_pieces(T, self.pieces, F, sub)
            frag = sub.finish()
            T.keep(key, frag)
        else:
            T.stats["subtrees_skipped"] += 1
        b.fragment(frag, b.ctm, None)
        if frag.end is not None:
            b.ctm = then(b.ctm, frag.end)


# ---------------------------------------------------------------------------- casts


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
        args = tuple(fn(F, T) + extra if fn is not None else const for _, _, fn, const, _, extra in self.ops)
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

    def convert(self, pieces: dict, T) -> list:
        from ..types.casting import apply_chain, surfaces_to_mesh

        if self.target is None:
            return [g for group in pieces.values() for g, _ in group]
        results = []
        memo = T.cast_caches[self.index].setdefault("follow", {})
        for source_type, group in pieces.items():
            chain = self.chain_from(source_type)
            placed = [(g, IDENTITY if m is None else m) for g, m in group]
            try:
                results += [check_geometry(g) for g in apply_chain(chain, placed, self.settings.build, memo)]
            except CharliError as err:
                raise err if err.source is not None else err.located(self.source, *self.span) from None
        T.stats["casts_performed"] += 1
        if self.target == "mesh" and len(results) > 1:  # one model cast to a mesh is one mesh
            results = [surfaces_to_mesh([(g, IDENTITY) for g in results])]
        return results

    def shape(self, geometries: list, args: tuple, T) -> list:
        if not self.ops:
            return geometries
        from ..types.operations import MeshState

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
        args = self.fn(F, T) + self.defaults
        frags = []
        for i in self.model_slots:
            ref = args[i]
            if type(ref) is not ModelRef:
                raise CharliEvaluationError(f"argument {i + 1} of `{self.name}` must be a model, not {_what(ref)}",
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
