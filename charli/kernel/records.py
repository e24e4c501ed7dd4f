"""Records: the evaluated parameters of one type at one place in, the realisation's record out.

`RecordMaker` builds the record of a primitive, transform or attribute from
its compiled arguments (checked against the type's signature, -0.0
normalised, its matrix, attribute value or geometry built or shared), cached
in the traversal by evaluated parameters, so a fresh traversal really builds
its records. `Modified` evaluates the transforms and attributes written
after a statement together, with the product of their matrices.
"""

from __future__ import annotations

import math
from math import copysign

from ..errors import CharliError, CharliEvaluationError
from .runtime import ModelRef
from .realisation import ATTRIBUTE, TRANSFORM, Record, made_record, transform_matrix
from .settings import IDENTITY, check_value
from ..scene.expr import is_literal

_NOTHING: frozenset = frozenset()  # (one empty set for the makers of constants: a field has half a million)
RECORD_CACHE_LIMIT = 256
# products of a statement's transforms, kept so that an unchanged chain is the same matrix object
# (how an instance's entry sees that it did not move); few are needed, and a scene has many
CHAIN_CACHE_LIMIT = 8


def _article(kind: str) -> str:
    return {"number": "a number", "point": "a point", "string": "a string", "model": "a model"}[kind]


def expr_span(e, default: tuple[int, int]) -> tuple[int, int]:
    """Where an expression is written, or `default` when it has no span (one made by an edit)."""
    start = getattr(e, "start", -1)
    return (start, e.end) if start is not None and start >= 0 else default


def unplaced_span(at, default: tuple[int, int]) -> tuple[int, int]:
    """Where an error without a position from evaluating a statement's or modifier's arguments goes:
    the argument, when only one is not a constant (only such can fail), else `default`."""
    varying = [a for a in getattr(at, "args", None) or () if not is_literal(a)]
    return expr_span(varying[0], default) if len(varying) == 1 else default


def value_kind(v) -> str:
    """What an evaluated value is, as messages say it ("a number", "a point", ...)."""
    return {float: "a number", tuple: "a point", str: "a string", ModelRef: "a model"}.get(type(v), type(v).__name__)


# ---------------------------------------------------------------------------- records


class RecordMaker:
    """Builds the record of one type at one place, cached (in the traversal) by evaluated parameters.

    This class is the maker of constant parameters (`const`), which a field has by the hundred
    thousand: what only a maker of varying ones holds is `VaryingMaker`'s, and reads as these
    class attributes here."""

    __slots__ = ("kind", "type", "name", "item", "const", "defaults", "at", "source", "settings",
                 "index", "volatile", "numbers", "checked")

    fn = None                     # f(F, T) -> args tuple (None when constant)
    varies = False                # its parameters can change with time (then a patch evaluates them again)
    lanes: tuple = ()             # the loop variables' slots (`Entry.env`) its parameters read
    vector = None                 # f(F, T, *lane arrays): its parameters in many iterations at once
    reads = _NOTHING              # the slots of its activation record its parameters read

    def __init__(self, kind, stype, name, item, defaults, at, source, settings, index: int) -> None:
        self.kind = kind
        self.type = stype
        self.name = name
        self.item = item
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

    def unplaced_span(self) -> tuple[int, int]:
        """Where an error without a position from evaluating the parameters goes (`unplaced_span`)."""
        return unplaced_span(self.at, self.span)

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
        except CharliError as err:  # (compiled code places most of its errors: the others here)
            if err.source is None:
                raise err.located(self.source, *self.unplaced_span()) from None
            raise
        if self.defaults:
            params = params + self.defaults
        # (`cached`, written inline: every varying record of a full traversal comes through here, and
        # the call cost a W2-flat full traversal 1-4% in an interleaved A/B run)
        cache = T.record_caches.get(self.index)
        if cache is None:  # (made when first needed: most makers of a large scene are constant)
            cache = T.record_caches[self.index] = {}
        rec = cache.get(params)
        if rec is None or self.volatile:
            rec = self.build(params, T, self.varies)
            if len(cache) >= RECORD_CACHE_LIMIT:
                cache.clear()
            cache[params] = rec
        return rec

    def cached(self, params: tuple, T, share: bool | None = None) -> Record:
        """The record of evaluated `params` from the traversal's cache of this maker's records, built
        and kept when it is not there (a volatile maker's is built every time). A varying transform's
        matrix is shared through the settings (a hundred statements turning by one track share one
        matrix a frame); one that reads only loop variables has its own (`share` defaults to that)."""
        cache = T.record_caches.get(self.index)
        if cache is None:  # (made when first needed: most makers of a large scene are constant)
            cache = T.record_caches[self.index] = {}
        rec = cache.get(params)
        if rec is None or self.volatile:
            rec = self.build(params, T, self.varies if share is None else share)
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
        if self.numbers:  # a signature of plain numbers (rotatey, translate, colour): the checks below, fast
            zero = False
            for v in params:
                if type(v) is not float or v - v != 0.0:  # (not a number, or inf or nan)
                    break
                if v == 0.0 and copysign(1.0, v) < 0.0:
                    zero = True
            else:
                if zero:
                    params = tuple([v + 0.0 for v in params])
                return self.made(params, T, share=share)
        if (0.0 in params or any(type(v) is tuple and 0.0 in v for v in params)) and _negative_zero(params):
            params = tuple(v + 0.0 if type(v) is float else tuple(x + 0.0 for x in v) if type(v) is tuple
                           else v for v in params)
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
                    msg = f"argument {i + 1} of `{self.name}` ({p.name}) must be {_article(kind)}, not {value_kind(v)}"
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


class VaryingMaker(RecordMaker):
    """The maker of a record whose parameters are evaluated at each traversal (`fn`)."""

    __slots__ = ("fn", "varies", "lanes", "vector", "reads", "exprs")

    def __init__(self, kind, stype, name, item, fn, defaults, at, source, settings, index: int) -> None:
        super().__init__(kind, stype, name, item, defaults, at, source, settings, index)
        self.exprs: tuple = ()  # the argument expressions it was compiled from
        self.fn = fn
        self.varies = False
        self.lanes = ()
        self.vector = None
        self.reads = _NOTHING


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
        varying, constant = [], True
        for off, m in enumerate((*self.transforms, *attributes)):  # (a loop: a field has half a million)
            if m.varies or m.volatile:
                varying.append((off, m))
            if m.const is None:
                constant = False
        self.varying = tuple(varying)
        self.constant = constant and not varying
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
        if not self.keep:
            # a primitive statement is patched by its records: no chain identity needed. The records
            # and `chain`'s product in one pass (a loop of ten thousand cubes takes this path each)
            recs = []
            product = None
            for m in self.transforms:
                r = m.record(F, T)
                recs.append(r)
                t = r.data
                if t is None:
                    t = transform_matrix(r)
                elif not (m.varies or m.volatile):
                    r.data = None  # computed again if asked for: a loop of a million holds no matrices
                if t is not IDENTITY:
                    product = t if product is None else product.dot(t)
            if product is not None and product.flags.writeable:
                product.setflags(write=False)
            for m in self.attributes:
                recs.append(m.record(F, T))
            return recs, product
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
    """The product of transform matrices in emission order (None when there are none, or when all are
    the identity: a `rotatey(0)` is passed over, as many of a loop's are)."""
    m = None
    for r in trs:
        t = transform_matrix(r)
        if t is IDENTITY:
            continue
        m = t if m is None else m.dot(t)  # (`dot`: the same product as `@`, a quarter of its cost)
    if m is not None and m.flags.writeable:
        m.setflags(write=False)
    return m
