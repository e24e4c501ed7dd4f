"""Program: a scene description in, the compiled form the traversal runs.

Every definition becomes a `CNode` (its activation-record layout, compiled
variable initialisers, recursion limit and body) and every item a `Piece`
(`charli.kernel.statements`, `.instances`, `.casts`). Expressions are compiled to Python functions;
parameters that are constant are evaluated once, here, and their records
built once. Consecutive items that cannot change with time and write no
variables are grouped into runs, realised once per distinct input.
"""

from __future__ import annotations

import math
from operator import itemgetter

from ..errors import CharliError, CharliEvaluationError
from ..scene.expr import Number, Point, Pseudo, String, is_literal, walk_expr
from ..scene import description as D
from ..scene import expr as E
from ..types.base import REQUIRED
from ..scene.description import item_exprs
from .analysis import Analysis, analyse, plain_statement
from .codegen import ExprCompiler
from .runtime import ModelRef, Runtime
from .realisation import ATTRIBUTE, PRIMITIVE, TRANSFORM
from .casts import CastStage, ConsumerPiece
from .fragments import Builder, Fragment, InstanceKey
from .instances import InstancePiece
from .records import Modified, RecordMaker, VaryingMaker
from .vector import vectorise
from .loopedit import plan_nested
from .blocks import ForPiece, IfPiece
from .statements import (AssignPiece, AttributePiece, PrimPiece, RunPiece, TransformPiece,
                         note_body, realise_body)


_new_tuple = tuple.__new__

INLINE_ITEMS = 16
"""A model of at most this many statements, with no `for`, that instances nothing is realised into the
loop that instances it (`InstancePiece.inline`)."""


class CNode:
    """A compiled definition (or the script's root)."""

    def __init__(self, facts, source) -> None:
        self.node: D.Node = facts.node
        self.index: int = facts.index
        self.depth: int = facts.depth
        self.nslots: int = facts.nslots
        self.nparams = len(facts.node.params)
        self.pad = self.nslots - 1 - self.nparams  # the slots of an activation record after its arguments
        self.source = source
        self.var_inits: list = []
        self.var_spans: dict = {}  # slot -> where its variable's initialiser is written
        self.pieces: list = []
        self.proto: PrimPiece | None = None
        self.limit_fn = None
        self.limit_span = (facts.node.start, facts.node.end)
        self.reach_idx: tuple = ()
        self.free_fn = None
        self.memo = not facts.writes_outer and not facts.takes_models
        self.reads_time = facts.reads_time or facts.volatile
        self.valuators = tuple(facts.valuators)  # their values key the body's cache, as time does
        # the slots each entry of the body notes the values of (`Entry.env`), and a getter for them
        self.env_slots: tuple = ()
        self.env_get = None
        # it instances no model: its body is realised by a plain call, not a generator
        self.leaf = not facts.direct_calls and not facts.takes_models
        # the positions of the parameters that do not vary (`InstanceKey.same_shape`)
        self.fixed: tuple = ()

    def __repr__(self) -> str:
        return f"<CNode {self.node.path or '<script>'}>"

    def initial_counter(self, T) -> int:
        """The recursion counter at the start of a traversal: the evaluated `limit` (default 1)."""
        if self.limit_fn is None:
            return 1
        try:
            v = self.limit_fn(None, T)
        except CharliError as err:
            raise err.placed(self.source, *self.limit_span) from None
        if type(v) is not float or not math.isfinite(v) or v < 0:
            raise CharliEvaluationError(f"a limit must be a number of levels, 0 or more, not {v!r}",
                                        self.source, *self.limit_span)
        return int(v + 1e-9)

    def key(self, args: tuple, static, T):
        """The cache key of an instance's body: everything its realisation depends on."""
        if not self.memo:
            return None
        for a in args:
            if type(a) is ModelRef:
                return None
        free = self.free_fn(static) if self.free_fn is not None else ()
        for v in free:
            if type(v) is ModelRef:
                return None
        c = T.counters
        # (made as the tuple it is: the named tuple's own constructor is Python code, and the H
        # fractal makes 65,535 keys a traversal)
        return _new_tuple(InstanceKey, (self.index, args, tuple([c[i] for i in self.reach_idx]), free,
                                        T.instant if self.reads_time else None,
                                        tuple([v.value for v in self.valuators]) if self.valuators else ()))

    def activation(self, static, args: tuple, T) -> list:
        """A new activation record: static link, arguments, then the variables initialised in order."""
        F = [static, *args]
        if len(F) < self.nslots:
            F += [0.0] * (self.nslots - len(F))
        if self.var_inits:
            self.init_variables(F, T)
        return F

    def init_variables(self, F: list, T) -> None:
        """Evaluate the variables' initialisers into an activation record, in order; an error
        without a position is placed at the initialiser that raised it."""
        slot = 0
        try:
            for slot, fn in self.var_inits:
                F[slot] = fn(F, T)
        except CharliError as err:
            raise err.placed(self.source, *self.var_spans.get(slot, (self.node.start, self.node.end))) from None

    def realise_leaf(self, T, F) -> "Fragment":
        """`body_generator` for a model that instances nothing (`leaf`): no piece of its body descends."""
        if self.proto is not None and T.settings.use_prototypes:
            b = Builder(T.settings.max_records, self.source)
            self.proto.realise(T, F, b)
        else:
            b = Builder(T.settings.max_records, self.source, [], self.env_get, self.env_slots)
            note_body(T, self.pieces, F, b)
        return b.finish()

    def body_generator(self, T, F):
        if self.proto is not None and T.settings.use_prototypes:
            b = Builder(T.settings.max_records, self.source)
            self.proto.realise(T, F, b)
        else:
            b = Builder(T.settings.max_records, self.source, [], self.env_get, self.env_slots)
            yield from realise_body(T, self.pieces, F, b)
        return b.finish()


class Program:
    """The compiled description: one `CNode` per definition, `root` first."""

    def __init__(self, description: D.Description, registry, settings) -> None:
        self.description = description
        self.registry = registry
        self.source = description.source
        self.settings = settings
        self.analysis: Analysis = analyse(description)
        a = self.analysis
        self.node_index = {node: f.index for node, f in a.facts.items()}
        self.cnodes = [CNode(f, self.source) for f in sorted(a.facts.values(), key=lambda f: f.index)]
        self.by_node = {cn.node: cn for cn in self.cnodes}
        self.root = self.cnodes[0]
        self.ec = ExprCompiler(a, Runtime(self.source), registry, settings.fps, self.node_index)
        self.runs = 0
        self.run_info: dict[int, tuple[int, tuple]] = {}  # run ident -> (node index, reach)
        # node -> (items, pieces): what was compiled in the node's body (nested bodies included), in
        # step; an edit reuses the pieces of the untouched items (two lists, not a dict entry an item:
        # a field has half a million)
        self.compiled: dict = {}
        self.reusable: dict = {}   # id(item) -> piece, while recompiling
        self.runs_of: dict = {}    # node -> {id(first item): (items, RunPiece)}: the node's runs
        self.reusable_runs: dict = {}  # the runs of the nodes being recompiled, while recompiling
        self.kept_runs: set = set()    # idents of the runs the last recompile kept (their fragments stay)
        self.layouts: dict = {}    # node -> (its items, its body's pieces, the items each piece stands for)
        self.defaults: dict = {}  # (type, arguments given) -> the defaults appended to them
        self.makers = 0       # record makers, each with a record cache in the traversal
        self.casts = 0        # cast stages, each with a cache of conversions in the traversal
        self.modifieds = 0    # modifier lists, each with a chain cache in the traversal
        self.statements_compiled = 0  # compile_item calls, counted for the kernel's stats
        # the last recompile's statements swapped inside loops (`charli.kernel.loopedit`), when that was
        # all it did: the live realisation follows them in place; None when it is to be rebuilt
        self.swaps: list | None = None
        for cn in self.cnodes:
            self.compile_node(cn)

    # -------------------------------------------------------------------- edits
    def recompile(self, edited: set, edited_items: set = frozenset(), facts_kept: bool = False,
                  whole: set = frozenset()) -> set[int] | None:
        # edited_items holds the ids of the items the edits changed
        """Recompile after edits to the bodies of `edited` nodes.

        Returns the indices of the nodes whose cached realisations may be stale
        (the edited ones, those whose analysed facts changed, and every node
        that can reach one of them), or None when definitions were added or
        removed and everything must be compiled afresh. `facts_kept`: the edits
        only put plain values where plain values were (`plain_statement`), so
        the analysis stands as it is. An edited node whose facts stand has only
        its changed statements compiled again (`patch_body`), unless it is in
        `whole` (its declarations or limit were edited).
        """
        old = self.analysis
        new = old if facts_kept else analyse(self.description)
        if set(new.facts) != set(old.facts) or any(new.facts[n].index != f.index for n, f in old.facts.items()):
            return None
        changed = set(edited)
        flipped_nodes = {n for n in new.facts if self.facts_changed(n, old, new)
                         or (n in new.varying_limits) != (n in old.varying_limits)}
        changed |= flipped_nodes
        for node, f in new.facts.items():  # how an item instancing a changed model is grouped may change
            if f.direct_calls & flipped_nodes:
                changed.add(node)
        for node in list(changed):  # a new slot layout changes the code of the definitions inside too
            if new.facts[node].nslots != old.facts[node].nslots or any(
                    new.slot.get(b) != old.slot.get(b) for b in old.slot if old.owner.get(b) is node):
                changed.update(node.walk())
        self.analysis = new
        self.ec.analysis = new
        self.kept_runs = set()
        # edits inside loops, with the analysis standing: the statements compiled again in place in
        # their blocks (`charli.kernel.loopedit`), which the live realisation follows without a rebuild
        self.swaps = None
        nested: set = set()
        if new is old and not (changed - set(edited)) and not whole:
            swaps: list = []
            for node in edited:
                made = plan_nested(self, self.by_node[node], edited_items)
                if made is None:
                    break
                nested.add(node)
                swaps += made
            else:
                self.swaps = swaps
        # an edited node whose facts stand has only its changed statements compiled again
        patched = nested | {node for node in changed if node in edited and node not in whole
                            and node not in flipped_nodes and node not in nested
                            and not self.facts_changed(node, old, new) and not new.facts[node].direct_calls & flipped_nodes
                            and self.patch_body(self.by_node[node], edited_items)}
        # the others are compiled whole, keeping the pieces of their untouched items (and so their
        # records), and the runs of items all untouched (and so their cached fragments); a node whose
        # analysed facts changed is compiled afresh, and so are the `if`s and `for`s of one that instances
        # a changed model (their bodies' runs were grouped by its old facts)
        again = [node for node in edited if node not in patched and not self.facts_changed(node, old, new)]
        self.reusable = {id(item): piece for node in again
                         for item, piece in zip(*self.compiled.get(node, ((), ())))
                         if id(item) not in edited_items and not (
                             type(item) in (D.If, D.For) and new.facts[node].direct_calls & flipped_nodes)}
        self.reusable_runs = {k: run for node in again for k, run in self.runs_of.get(node, {}).items()}
        for node in changed - patched:
            self.compiled.pop(node, None)
            self.runs_of.pop(node, None)
            self.layouts.pop(node, None)
        again_whole = changed - patched
        for node in again_whole:  # every node's own facts first (`leaf`, ...): a caller compiled before its
            self.by_node[node].__init__(new.facts[node], self.source)   # callee reads the callee's
        for node in again_whole:
            self.compile_node(self.by_node[node])
        self.reusable = {}
        self.reusable_runs = {}
        for cn in self.cnodes:  # (the valuators a body reads change with edits inside the nodes it enters)
            cn.valuators = tuple(new.facts[cn.node].valuators)
        affected = set(changed)
        for node, f in new.facts.items():
            if f.reach & changed:
                affected.add(node)
        return {self.node_index[n] for n in affected}

    # -------------------------------------------------------------------- nodes
    def compile_node(self, cn: CNode) -> None:
        node, a, ec = cn.node, self.analysis, self.ec
        facts = a.facts[node]
        for v in node.variables:
            cn.var_inits.append((a.slot[v], ec.scalar(v.init, node) if v.init is not None else None))
            if v.init is not None:
                cn.var_spans[a.slot[v]] = (v.init.start, v.init.end)
        cn.var_inits = [(s, f) if f is not None else (s, _zero) for s, f in cn.var_inits]
        if node.limit is not None:
            cn.limit_fn = ec.scalar(node.limit, node)
            cn.limit_span = (node.limit.start, node.limit.end)
        cn.reach_idx = tuple(sorted({self.node_index[n] for n in facts.reach} | {cn.index}))
        cn.fixed = tuple(i for i, p in enumerate(node.params) if p not in a.varying)
        cn.env_slots = tuple(a.slot[b] for b in facts.env)
        if len(cn.env_slots) == 1:
            only = cn.env_slots[0]
            cn.env_get = lambda F: (F[only],)
        elif cn.env_slots:
            cn.env_get = itemgetter(*cn.env_slots)
        if facts.free:
            parent_depth = cn.depth - 1
            parts = []
            for binding, owner in facts.free:
                up = parent_depth - a.facts[owner].depth
                parts.append("S" + "[0]" * up + f"[{a.slot[binding]}]")
            cn.free_fn = eval("lambda S: (" + "".join(p + ", " for p in parts) + ")", {})  # noqa: S307
        proto = node.prototype
        if proto is not None:
            cn.proto = self.compile_item(proto.item, node)
        bounds: list = []
        cn.pieces = self.compile_body(node.items, node, bounds)
        self.layouts[node] = (list(node.items), cn.pieces, bounds)

    @staticmethod
    def facts_changed(node, old, new) -> bool:
        f, g = new.facts[node], old.facts[node]
        return ((f.varying, f.reach, f.free, f.writes_outer, f.reads_time, f.volatile, f.nslots,
                 f.takes_models, f.env, f.direct_calls)
                != (g.varying, g.reach, g.free, g.writes_outer, g.reads_time, g.volatile, g.nslots,
                    g.takes_models, g.env, g.direct_calls)
                or bool(f.direct_reads & (new.varying ^ old.varying)))

    # -------------------------------------------------------------------- bodies
    def compile_body(self, items: list[D.Item], node: D.Node, bounds: list | None = None, base: int = 0,
                     loops: frozenset = frozenset()) -> list:
        """Compile items, grouping stretches that cannot change with time into runs.

        `bounds`, when given, gets the (first, end) indices in `items` (plus
        `base`) of what each piece returned stands for. `loops`: the variables
        of the `for`s the items are in. A stretch that reads one is not made a
        run (cached once per iteration, a run would only cost): its pieces are
        realised once each, with the iteration.
        """
        out: list = []
        group: list[tuple[D.Item, object, int]] = []

        def flush() -> None:
            if not group:
                return
            pieces = [p for _, p, _ in group]
            run = None
            if len(group) > 1 or pieces[0].descends:
                run = self.make_run([it for it, _, _ in group], pieces, node, loops)
            if run is not None:
                out.append(run)
                if bounds is not None:
                    bounds.append((base + group[0][2], base + k))
            else:
                for _, p, at in group:
                    p.entry = False
                    out.append(p)
                    if bounds is not None:
                        bounds.append((base + at, base + at + 1))
            group.clear()

        compiled = self.compiled.get(node)
        if compiled is None:
            compiled = self.compiled[node] = ([], [])
        items_done, pieces_done = compiled
        a = self.analysis
        env = a.facts[node].env
        k = 0
        for k, item in enumerate(items):
            if type(item) is D.Prototype:
                continue  # a stand-in: drawn instead of the model only when prototypes are on
            piece = self.reusable.get(id(item))
            if piece is None:
                piece = self.compile_item(item, node, loops)
            items_done.append(item)
            pieces_done.append(piece)
            if plain_statement(item):  # (nothing to walk: it varies only if its type is volatile)
                varying, pure = type(item) is D.PrimitiveItem and getattr(item.type, "volatile", False), True
            else:
                varying, pure = a.item_varying(item, node), self.is_pure(item)
            if not varying and pure:
                group.append((item, piece, k))
                continue
            flush()
            t = type(item)
            if t is D.If or t is D.For:
                # re-evaluated whenever its body is patched when its condition or bounds vary; else
                # transparent: the entries of what it realises are the body's
                piece.entry = piece.varies
            elif t is D.Assign:
                # a variable of this body assigned only values that do not vary is restored from each
                # entry's `env`; any other assignment is repeated whenever the body is patched
                piece.entry = item.target not in env
            else:
                piece.entry = True  # re-evaluated whenever its body is patched
            out.append(piece)
            if bounds is not None:
                bounds.append((base + k, base + k + 1))
        k = len(items)
        flush()
        return out

    def patch_body(self, cn: CNode, edited_items: set) -> bool:
        """Compile again only the statements of an edited body that changed (`edited_items`, or not the
        same objects as before), with the runs and pieces beside them, and keep the rest of the body's
        pieces; False when the body is to be compiled whole (a prototype, no layout kept)."""
        node = cn.node
        layout = self.layouts.get(node)
        if layout is None or cn.proto is not None:
            return False
        old, out, bounds = layout
        items = node.items
        n_old, n_new = len(old), len(items)
        # the items that stay the same objects at the start and at the end (compared in C, by identity)
        ids_old, ids_new = list(map(id, old)), list(map(id, items))
        p = _common(ids_old, ids_new)
        q = _common(ids_old[::-1], ids_new[::-1], min(n_old, n_new) - p)
        if p == n_old == n_new:  # the same items, some edited in place: those bound the window (the
            # common prefix took them all, leaving no suffix to narrow)
            at = [i for i, x in enumerate(ids_new) if x in edited_items]
            if at:
                p, q = at[0], n_new - 1 - at[-1]
        else:
            for changed in edited_items:  # (and those edited in place)
                try:
                    i = ids_new.index(changed)
                except ValueError:
                    continue
                p, q = min(p, i), min(q, n_new - 1 - i)
        # the pieces standing for the changed items and one item on each side (runs may join or part)
        lo_i, hi_i = max(0, p - 1), min(n_old, n_old - q + 1)
        a = 0
        while a < len(bounds) and bounds[a][1] <= lo_i:
            a += 1
        b = a
        while b < len(bounds) and bounds[b][0] < hi_i:
            b += 1
        lo = bounds[a][0] if a < len(bounds) else n_old
        hi = bounds[b - 1][1] if b > a else lo
        hi = max(hi, n_old - q)
        shift = n_new - n_old
        window = items[lo:hi + shift]
        if any(type(it) is D.Prototype for it in window):
            return False
        reusable = {}
        for piece, (blo, bhi) in zip(out[a:b], bounds[a:b]):
            pieces = piece.pieces if type(piece) is RunPiece else (piece,)
            for item, done in zip(old[blo:bhi], pieces):
                if id(item) not in edited_items:
                    reusable[id(item)] = done
            if type(piece) is RunPiece:
                self.runs_of.get(node, {}).pop(id(old[blo]), None)
        for piece in (*out[:a], *out[b:]):
            if type(piece) is RunPiece:
                self.kept_runs.add(piece.ident)
        self.reusable = reusable
        new_bounds: list = []
        done = self.compiled.pop(node, None)
        new = self.compile_body(window, node, new_bounds, lo)
        self.reusable = {}
        if done is not None:  # what was compiled in the body, in step: the window's stretch replaced
            made_items, made_pieces = self.compiled[node]
            flat = list(map(id, done[0]))
            s = flat.index(id(old[lo])) if lo < n_old and id(old[lo]) in flat else len(flat)
            e = flat.index(id(old[hi]), s) if hi < n_old and id(old[hi]) in flat else len(flat)
            self.compiled[node] = (done[0][:s] + made_items + done[0][e:], done[1][:s] + made_pieces + done[1][e:])
        else:
            self.compiled.pop(node, None)
        out[a:b] = new
        bounds[a:b] = new_bounds
        if shift:
            bounds[a + len(new):] = [(x + shift, y + shift) for x, y in bounds[a + len(new):]]
        layout[0][:] = items
        return True

    def is_pure(self, item: D.Item) -> bool:
        """True when realising the item assigns no variable outside the instances it makes."""
        t = type(item)
        facts = self.analysis.facts
        if t is D.Assign:
            return False
        if t is D.If:
            return all(self.is_pure(i) for i in (*item.then, *(item.orelse or ())))
        if t is D.For:
            return all(self.is_pure(i) for i in item.body)
        if t is D.Instance:
            if type(item.model) is not D.Node or facts[item.model].writes_outer:
                return False
        for e in item_exprs(item):
            if is_literal(e):
                continue
            for sub in walk_expr(e):
                if type(sub) is E.ModelValue and type(sub.model) is D.Node and facts[sub.model].writes_outer:
                    return False
        return True

    def make_run(self, items: list[D.Item], pieces: list, node: D.Node, loops: frozenset) -> RunPiece | None:
        """The run of these items: the one an edit kept when it holds the same items and pieces, else a
        new one; None when a run would read a loop variable (`_make_run`)."""
        runs = self.runs_of.setdefault(node, {})
        old = self.reusable_runs.get(id(items[0]))
        if old is not None and len(old[0]) == len(items) and all(a is b for a, b in zip(old[0], items)) \
                and all(a is b for a, b in zip(old[1].pieces, pieces)):
            runs[id(items[0])] = old
            self.kept_runs.add(old[1].ident)
            return old[1]
        run = self._make_run(items, pieces, node, loops)
        if run is not None:
            runs[id(items[0])] = (list(items), run)
        return run

    def _make_run(self, items: list[D.Item], pieces: list, node: D.Node, loops: frozenset) -> RunPiece | None:
        a = self.analysis
        reads: dict = {}
        reach: set = set()
        internal: set = set()
        ancestors = set()
        n = node
        while n is not None:
            ancestors.add(n)
            n = n.parent

        def visit(its: list[D.Item]) -> None:
            for it in D.walk_items(its):
                if plain_statement(it):
                    continue
                t = type(it)
                for e in item_exprs(it):
                    if is_literal(e):
                        continue
                    for sub in walk_expr(e):
                        if type(sub) is E.VarRef:
                            reads[sub.binding] = True
                        elif type(sub) is Pseudo and sub.id == "limit":
                            reach.add(node)  # the run reads this node's recursion counter
                        elif type(sub) is E.ModelValue and type(sub.model) is D.Node:
                            reach.add(sub.model)
                            reach.update(a.facts[sub.model].reach)
                if t is D.Instance and type(it.model) is D.Node:
                    reach.add(it.model)
                    reach.update(a.facts[it.model].reach)
                elif t is D.For:
                    internal.add(it.var)

        visit(items)
        for m in reach:
            for binding, owner in a.facts[m].free:
                if owner in ancestors:
                    reads[binding] = True
        wanted = [b for b in reads if b not in internal and a.owner.get(b) in ancestors]
        if loops and any(b in loops for b in wanted):
            return None  # it reads a loop variable: a run per iteration would only cost
        reads_fn = None
        if wanted:
            body = "".join(self.ec.access(b, node) + ", " for b in wanted)
            reads_fn = eval(f"lambda F: ({body})", {})  # noqa: S307
        self.runs += 1
        reach_idx = tuple(sorted(self.node_index[m] for m in reach))
        self.run_info[self.runs] = (self.node_index[node], reach_idx)
        return RunPiece(pieces, reads_fn, reach_idx, self.runs)

    # -------------------------------------------------------------------- items
    def compile_item(self, item: D.Item, node: D.Node, loops: frozenset = frozenset()):
        self.statements_compiled += 1
        t = type(item)
        ec, a = self.ec, self.analysis
        if t is D.PrimitiveItem and getattr(item.type, "consumes_models", False):
            args = list(item.args or [])
            defaults = tuple(p.default for p in item.type.params[len(args):] if p.default is not REQUIRED)
            self.casts += 1
            return ConsumerPiece(item.type, item.name, ec.function(args, node), defaults,
                                 self.modified(item, node), item, self.source, self.settings, self.casts - 1,
                                 self.cast_stage(item, node))
        if t is D.PrimitiveItem:
            maker = self.maker(PRIMITIVE, item.type, item.name, item, item.args, node, item)
            return PrimPiece(maker, self.modified(item, node), item, self.cast_stage(item, node))
        if t is D.TransformItem:
            return TransformPiece(self.maker(TRANSFORM, item.type, item.name, item, item.args, node, item))
        if t is D.AttributeItem:
            return AttributePiece(self.maker(ATTRIBUTE, item.type, item.name, item, item.args, node, item))
        if t is D.Assign:
            owner = a.owner[item.target]
            up = a.facts[node].depth - a.facts[owner].depth
            return AssignPiece(ec.scalar(item.value, node), up, a.slot[item.target], item, self.source)
        if t is D.If:
            cn = self.by_node[node]
            return IfPiece(ec.scalar(item.condition, node), self.compile_body(item.then, node, loops=loops),
                           self.compile_body(item.orelse or [], node, loops=loops),
                           (item.condition.start, item.condition.end), self.source, a.control_varies(item), item,
                           (cn.env_get, cn.env_slots))
        if t is D.For:
            cn = self.by_node[node]
            return ForPiece(ec.scalar(item.first, node), ec.scalar(item.last, node), a.slot[item.var],
                            self.compile_body(item.body, node, loops=loops | {item.var}), (item.start, item.end),
                            self.source, a.control_varies(item), item, (cn.env_get, cn.env_slots),
                            self.is_pure(item) and _leaves_nothing(item.body), not loops)
        if t is D.Instance:
            mods = self.modified(item, node)
            cast = self.cast_stage(item, node)
            if type(item.model) is D.Node:
                callee = self.by_node[item.model]
                args = item.args or []
                const_args = literal_values(args)
                if const_args is None and all(ec.is_constant(x) for x in args):
                    const_args = self.constant(ec.function(args, node), item)
                fn = ec.function(args, node) if const_args is None else None
                static_up = a.facts[node].depth - a.facts[item.model.parent].depth
                piece = InstancePiece(callee, None, fn, const_args, mods, static_up, item, self.source, cast)
                callee_facts = a.facts[item.model]
                if (loops and piece.cast is None and not piece.descends and not callee_facts.loop_vars
                        and len(item.model.items) <= INLINE_ITEMS):
                    piece.make_inline()
                varying = [i for i, p in enumerate(item.model.params) if p in a.varying and i < len(args)]
                if varying and fn is not None:
                    # the arguments for the parameters that vary, apart: instances of one statement in
                    # many iterations are patched together when they get the same values
                    picked = [args[i] for i in varying]
                    piece.vary = (tuple(varying), ec.function(picked, node), self.lanes(picked, node))
                return piece
            param_fn = eval(f"lambda F: {ec.access(item.model, node)}", {})  # noqa: S307
            return InstancePiece(None, param_fn, None, None, mods, 0, item, self.source, cast)
        raise TypeError(f"cannot compile {t.__name__}")

    def cast_stage(self, item, node: D.Node) -> CastStage | None:
        """The casts of a statement and the operations after them (operations written straight
        after a primitive of their own type form a stage that converts nothing)."""
        direct = [m for m in item.modifiers if m.type.category == "operation"]
        if item.cast is None and not direct:   # (most statements)
            return None
        stages = []
        if direct:
            stages.append((None, item.type, direct, item))
        c = item.cast
        while c is not None:
            stages.append((c.target, self.registry.primitives[c.target],
                           [m for m in c.modifiers if m.category == "operation"], c))
            c = c.next
        nxt = None
        for target, target_type, ops, at in reversed(stages):
            compiled = []
            for op in ops:
                args = list(op.args or [])
                extra = tuple(p.default for p in op.type.params[len(args):] if p.default is not REQUIRED)
                values = literal_values(args)
                if values is None and all(self.ec.is_constant(x) for x in args):
                    values = self.constant(self.ec.function(args, node), op)
                fn = self.ec.function(args, node) if values is None else None
                compiled.append((op.type, op.name, fn, (values or ()) + extra, (op.start, op.end), extra))
            self.casts += 1
            nxt = CastStage(target, target_type, compiled, nxt, self.casts - 1, item, (at.start, at.end),
                            self.source, self.registry, self.settings)
        return nxt

    def modified(self, item, node: D.Node) -> Modified | None:
        """The transforms and attributes of a statement, wherever they stand among its casts."""
        mods = item.modifiers
        if item.cast is not None:
            mods = list(mods)
            c = item.cast
            while c is not None:
                mods += c.modifiers
                c = c.next
        if not mods:
            return None
        trs, ats = [], []
        for m in mods:   # (operations are the cast stages')
            category = m.type.category
            if category == "transform":
                trs.append(self.maker(TRANSFORM, m.type, m.name, item, m.args, node, m))
            elif category == "attribute":
                ats.append(self.maker(ATTRIBUTE, m.type, m.name, item, m.args, node, m))
        if not (trs or ats):
            return None
        self.modifieds += 1
        return Modified(trs, ats, self.modifieds - 1)

    def maker(self, kind: str, stype, name: str, item, args, node: D.Node, at) -> RecordMaker:
        """The record maker of one type at one place, with its record built now when it is constant."""
        args = args or ()
        key = (stype, len(args))
        defaults = self.defaults.get(key)
        if defaults is None:  # (the same few types and counts throughout a script)
            params = stype.params
            defaults = ()
            if not (params and params[-1].variadic):
                defaults = tuple(p.default for p in params[len(args):] if p.default is not REQUIRED)
            self.defaults[key] = defaults
        values = literal_values(args)
        fn = None
        if values is None:
            if all(self.ec.is_constant(x) for x in args):
                values = self.constant(self.ec.function(list(args), node), at)
            else:
                fn = self.ec.function(list(args), node)
        if values is not None:
            maker = RecordMaker(kind, stype, name, item, defaults, at, self.source, self.settings, self.makers)
        else:
            maker = VaryingMaker(kind, stype, name, item, fn, defaults, at, self.source, self.settings,
                                 self.makers)
        self.makers += 1
        if values is not None:
            maker.const = values + defaults if defaults else values
        else:
            maker.exprs = tuple(args)  # (what an edit compares its new arguments with: `loopedit`)
            a = self.analysis
            maker.varies = any(a.expr_varying(x) for x in args)
            maker.lanes = self.lanes(args, node)
            maker.reads = self.reads(args, node)
            if maker.varies and maker.lanes:
                maker.vector = vectorise(self.ec, args, node, maker.lanes)
        return maker

    def reads(self, exprs, node: D.Node) -> frozenset:
        """The slots of the node's own activation record that expressions read."""
        a = self.analysis
        found = set()
        for e in exprs:
            if is_literal(e):
                continue
            for sub in walk_expr(e):
                if type(sub) is E.VarRef and a.owner.get(sub.binding) is node:
                    found.add(a.slot[sub.binding])
                elif type(sub) is E.ModelValue and type(sub.model) is D.Parameter:
                    found.add(a.slot[sub.model])
        return frozenset(found)

    def lanes(self, exprs, node: D.Node) -> tuple:
        """The slots of the body's `env` bindings (its loop variables, ...) that expressions read:
        what differs between the iterations of a `for` that the expressions are evaluated in."""
        env = self.analysis.facts[node].env
        if not env:
            return ()
        found = set()
        for e in exprs:
            if is_literal(e):
                continue
            for sub in walk_expr(e):
                if type(sub) is E.VarRef and sub.binding in env:
                    found.add(self.analysis.slot[sub.binding])
        return tuple(sorted(found))

    def constant(self, fn, at) -> tuple:
        try:
            return fn(None, None)
        except CharliEvaluationError as err:
            raise err if err.source is not None else err.located(self.source, at.start, at.end) from None


def _common(a: list, b: list, most: int | None = None) -> int:
    """How many elements `a` and `b` have equal at their start (at most `most`), by halving: slices
    compared in C."""
    lo, hi = 0, min(len(a), len(b)) if most is None else most
    while lo < hi:
        mid = (lo + hi + 1) // 2
        if a[lo:mid] == b[lo:mid]:
            lo = mid
        else:
            hi = mid - 1
    return lo


def _leaves_nothing(items: list) -> bool:
    """True when realising the items changes nothing for what follows them: no bare transform or
    attribute, in them or in the `if`s and `for`s among them."""
    return not any(type(it) is D.TransformItem or type(it) is D.AttributeItem for it in D.walk_items(items))


def _zero(F, T) -> float:
    return 0.0


def literal_values(args: list) -> tuple | None:
    """The values of arguments written as plain numbers, strings and points of numbers, else None.

    Most arguments in real scripts are literals; reading them directly saves
    compiling a function for each (which dominated loading a 10,000-cube field).
    """
    out = []
    for a in args:
        t = type(a)
        if t is Number:
            v = a.value
            out.append(v if type(v) is float else float(v))
        elif t is String:
            out.append(a.value)
        elif t is Point and type(a.x) is Number and type(a.y) is Number and type(a.z) is Number:
            out.append((float(a.x.value), float(a.y.value), float(a.z.value)))
        else:
            return None
    return tuple(out)
