"""Model instances: a reference to a model in, the model's body realised under the instance out.

`InstancePiece` realises a model instance (by name, or through a parameter
holding a model) as a fragment cached under its `InstanceKey`, and patches
it in place: an instance whose inputs are unchanged is passed over (moved, if
its own transforms changed), the same instance at another instant is patched
inside, and a different one is realised and written in place when it has the
same shape.
"""

from __future__ import annotations

from ..errors import CharliError, CharliEvaluationError
from .casts import cast_pieces
from .runtime import ModelRef
from .fragments import GEOMETRY, LOOK, PLACEMENT, Entry, Site, then
from .realisation import ATTRIBUTE, POP, PUSH, attributes_of, mark
from .records import unplaced_span, value_kind
from .statements import Piece


class InstancePiece(Piece):
    """A reference to a model (by name, or through a parameter holding a model)."""

    __slots__ = ("cnode", "param", "args", "const_args", "mods", "static_up", "push", "pop", "item",
                 "source", "entry", "cast", "vary", "descends", "realise", "inline")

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
        self.source = source
        self.entry = False
        # (positions of the model's parameters that vary, f(F, T) -> the arguments there, the loop
        # variables' slots it reads), or None (`charli.kernel.batch.InstanceBatch`)
        self.vary = None
        # an instance of a model that instances nothing is realised by a plain call (a loop of ten
        # thousand tiles makes no generators); any other is a generator the traversal drives
        self.descends = cnode is None or not cnode.leaf
        self.realise = self.realise_nested if self.descends else self.realise_leaf
        # realised into the body instancing it when a patch never re-evaluates it (`inline`): set for a
        # small model that instances nothing, instanced in a loop (a tile of a field)
        self.inline = False

    @property
    def span(self) -> tuple[int, int]:
        """Where the statement is written (read from it: a text edit moves it without compiling it)."""
        return self.item.start, self.item.end

    def make_inline(self) -> None:
        """Realise the instances of this statement in line (`realise_inline`)."""
        self.inline = True
        self.realise = self.realise_inline

    def arguments(self, F, T) -> tuple:
        """The evaluated arguments of an instance whose arguments are not constant."""
        try:
            return self.args(F, T)
        except CharliError as err:
            raise err.placed(self.source, *unplaced_span(self.item, self.span)) from None

    def static(self, F) -> list:
        """The static link of an instance of a named model: the activation record it is defined in."""
        for _ in range(self.static_up):
            F = F[0]
        return F

    def target(self, F, T):
        """(compiled node, evaluated arguments, static link) of this instance."""
        if self.cnode is not None:
            args = self.const_args if self.const_args is not None else self.arguments(F, T)
            static = F
            for _ in range(self.static_up):
                static = static[0]
            return self.cnode, args, static
        ref = self.param(F)
        if type(ref) is not ModelRef:
            raise CharliEvaluationError(f"`{self.item.name}` must hold a model to be instanced, not "
                                        f"{value_kind(ref)}", self.source, *self.span)
        return T.cnodes[ref.node], ref.args, ref.static

    def realise_nested(self, T, F, b):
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
        self.emit(T, F, b, frag, key, recs, m)

    def realise_leaf(self, T, F, b) -> None:
        """`realise_nested` for a model that instances nothing: its body realised by a plain call."""
        cn = self.cnode
        counters = T.counters
        index = cn.index
        if counters[index] <= 0:
            b.child = None
            b.chain = None
            return
        args = self.const_args if self.const_args is not None else self.arguments(F, T)
        static = F
        for _ in range(self.static_up):
            static = static[0]
        if self.mods is not None:
            recs, m = self.mods.evaluate(F, T)
        else:
            recs, m = (), None
        key = cn.key(args, static, T)
        frag = T.cached(key) if key is not None else None
        if frag is None:
            counters[index] -= 1
            try:
                T.stats["instances"] += 1
                frag = cn.realise_leaf(T, cn.activation(static, args, T))
            finally:
                counters[index] += 1
            if key is not None:
                T.keep(key, frag)
        else:
            T.stats["subtrees_skipped"] += 1
        self.emit(T, F, b, frag, key, recs, m)

    def realise_inline(self, T, F, b) -> None:
        """Realise the body of a small model that instances nothing straight into the body instancing
        it: an instance a patch never re-evaluates needs no fragment of its own (a loop of ten thousand
        tiles is realised as fast as ten thousand statements). A large model keeps its fragment, which
        a rebuild takes from the cache; an instance that is an entry keeps it to be patched."""
        if self.entry:
            self.realise_leaf(T, F, b)
            return
        cn = self.cnode
        counters = T.counters
        index = cn.index
        if counters[index] <= 0:
            b.child = b.chain = None
            return
        args = self.const_args
        if args is None:
            try:
                args = self.args(F, T)
            except CharliError as err:
                raise err.placed(self.source, *unplaced_span(self.item, self.span)) from None
        static = F
        for _ in range(self.static_up):
            static = static[0]
        Fc = [static, *args]
        if cn.pad:
            Fc += [0.0] * cn.pad
        if cn.var_inits:
            cn.init_variables(Fc, T)
        out = b.records
        out.append(self.push)
        ctm, entries = b.ctm, b.entries
        m = None
        mods = self.mods
        if mods is not None:
            recs, m = mods.evaluate(F, T)
            out += recs
            b.ctm = then(ctm, m)
        b.entries = None  # (what it realises is not the body's to patch)
        counters[index] -= 1
        try:
            if cn.proto is not None and T.settings.use_prototypes:
                cn.proto.realise(T, Fc, b)
            else:
                for p in cn.pieces:
                    p.realise(T, Fc, b)
        finally:
            counters[index] += 1
            b.ctm = ctm
            b.entries = entries
        out.append(self.pop)
        b.child = b.child_key = None
        b.chain = m
        stats = T.stats
        stats["instances"] += 1
        stats["records_evaluated"] += 2

    def emit(self, T, F, b, frag, key, recs, m) -> None:
        """push, the instance's own records, its body's fragment (or what its cast made), pop."""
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

    def patch(self, T, e: Entry, F: list, at: Site) -> bool:
        if self.cast is not None:
            return False  # the model's cast may make other primitives: rebuild
        cn, args, static = self.target(F, T)
        counters = T.counters
        index = cn.index
        if counters[index] <= 0:
            return e.child is None  # refused then and now
        if e.child is None:
            return False
        out = at.patch
        R = out.records
        look = False
        if self.mods is not None:
            recs, m = self.mods.evaluate(F, T)
            pos = at.rbase + e.rec_off + 1
            for i, r in enumerate(recs, pos):
                if R[i] is not r:
                    R[i] = r
                    look = look or r.kind is ATTRIBUTE
        else:
            recs, m = (), None
        T.stats["records_evaluated"] += len(recs) + 2
        key = cn.key(args, static, T)
        moved = m is not e.chain
        placement = then(then(at.placement, e.ctm), m)
        child = Site(out, at.rbase + e.rec_off + 1 + len(recs), at.pbase + e.prim_off, placement)
        ok = self.patch_child(T, e, cn, args, static, key, m, moved, child, len(recs))
        if ok and look:  # an attribute written after the instance changed: all in it looks different
            for i in range(child.pbase, child.pbase + e.prim_len):
                out.mark(i, LOOK)
        return ok

    def patch_child(self, T, e: Entry, cn, args: tuple, static, key, m, moved: bool, child: Site,
                    nrec: int) -> bool:
        """Bring the instance's body up to date at its site: passed over, patched inside, or realised
        again and written in place (spliced in when it has another size)."""
        out = child.patch
        counters = T.counters
        index = cn.index
        if key is not None and key == e.child_key and not e.patched:
            T.stats["subtrees_skipped"] += 1
            if moved:
                e.chain = m
                place(e.child, child)
            return True
        if (key is not None and e.child_key is not None and not moved and e.child.entries is not None
                and key.same_shape(e.child_key, cn.fixed) and T.patch_depth < 64):
            # the same instance at another time, or with other values for the parameters that vary:
            # patch inside it
            counters[index] -= 1
            T.patch_depth += 1
            T.stats["subtrees_skipped"] += e.child.passed
            try:
                Fc = cn.activation(static, args, T)
                ok = T.patch_body(e.child_live(), Fc, child)
            finally:
                counters[index] += 1
                T.patch_depth -= 1
            if ok:
                e.child_key = key
                e.patched = True
                if out.resized is not None:  # a block inside was spliced: the instance is another size
                    e.rec_len += out.resized[0]
                    e.prim_len += out.resized[1]
            return ok
        # a different instance: realise it, and write it in place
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
        r0, p0 = child.rbase, child.pbase
        live_rec = e.rec_len - 2 - nrec  # (its push, its own records and its pop around the body)
        if n_rec != live_rec or n_prim != e.prim_len:
            # another size: spliced in (what the body's attributes set ends with its pop)
            rows = frag.rel if child.placement is None else child.placement @ frag.rel
            out.splice(r0, live_rec, p0, e.prim_len, frag.records, frag.prims, rows, attributes_of)
            e.rec_len += n_rec - live_rec
            e.prim_len = n_prim
            e.child, e.child_key, e.chain, e.patched, e.live = frag, key, m, False, None
            return True
        R = out.records
        look = any(rec.kind is ATTRIBUTE and R[i] is not rec for i, rec in enumerate(frag.records, r0))
        R[r0:r0 + n_rec] = frag.records
        P = out.prims
        for i, rec in enumerate(frag.prims, p0):
            if P[i] is not rec:
                P[i] = rec
                out.mark(i, GEOMETRY)
            if look:
                out.mark(i, LOOK)
        e.child, e.child_key, e.chain, e.patched, e.live = frag, key, m, False, None
        place(frag, child)
        return True


def place(frag, at: Site) -> None:
    """Write the world matrices of a child's primitives at its site; mark those that moved."""
    n = len(frag.prims)
    if not n:
        return
    out, p0 = at.patch, at.pbase
    W = out.world
    rows = frag.rel if at.placement is None else at.placement @ frag.rel
    moved = (W[p0:p0 + n] != rows).any(axis=(1, 2))
    W[p0:p0 + n] = rows
    for i in moved.nonzero()[0]:
        out.mark(p0 + int(i), PLACEMENT)
