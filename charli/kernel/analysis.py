"""Load-time analysis: a scene description in, the facts the traversal relies on out.

For every definition (node) it works out
- the slot of each parameter, variable and loop variable in the node's
  activation record (`[static link, slot 1, slot 2, ...]`);
- which bindings, items and expressions are *varying* — depend on `time`,
  `frame`, a track, or a binding assigned or passed something varying,
  followed through assignments, parameters, `for` bounds and `if`
  conditions, across references and recursion (a fixpoint). A loop variable
  is never varying: within one realisation of its `for` it is a known
  constant of each iteration, and a `for` whose bounds vary checks them
  whenever it is patched;
- what a node's realisation can depend on: the nodes it may instance
  (`reach`), the bindings of enclosing nodes it reads (`free`), whether it
  writes a binding of an enclosing node (then it cannot be memoised), and
  whether it reads time directly.

The traversal uses these to key its caches precisely, so a cached fragment is
reused exactly when everything it was computed from is unchanged.
"""

from __future__ import annotations

from dataclasses import dataclass, field

from ..scene.expr import Number, Pseudo, Track, ValuatorTrack, is_literal, walk_expr
from ..scene import description as D
from ..scene.description import item_exprs
from ..scene import expr as E


@dataclass(slots=True, eq=False)
class NodeFacts:
    node: D.Node
    index: int
    depth: int
    nslots: int = 1
    direct_reads: set = field(default_factory=set)     # bindings read in this node's own code
    direct_writes: set = field(default_factory=set)    # bindings assigned in this node's own code
    direct_calls: set = field(default_factory=set)     # nodes instanced or passed as models here
    direct_time: bool = False                          # reads time, frame or a track itself
    direct_volatile: bool = False                      # holds a volatile primitive itself
    reach: frozenset = frozenset()                     # nodes this node's realisation may enter
    free: tuple = ()                                    # (binding, owner) read from enclosing nodes
    writes_outer: bool = False                          # assigns a binding of an enclosing node
    reads_time: bool = False                            # its closure reads time directly
    volatile: bool = False                              # its closure holds a volatile primitive
    varying: bool = False                               # its realisation can change with time
    takes_models: bool = False                          # a parameter is instanced as a model
    direct_valuators: set = field(default_factory=set)  # valuator tracks in this node's own code
    valuators: frozenset = frozenset()                  # ... and in every node it may enter
    loop_vars: list = field(default_factory=list)       # the loop variables its `for`s declare
    # the bindings of its activation record whose values differ from one place in its body to
    # another without varying with time: its loop variables, and its variables assigned only values
    # that do not vary (in slot order); a patch restores them for each entry (`Entry.env`)
    env: tuple = ()


class Analysis:
    """The facts about one description; build with `analyse()`."""

    def __init__(self, description: D.Description) -> None:
        self.description = description
        self.facts: dict[D.Node, NodeFacts] = {}
        self.slot: dict[object, int] = {}        # binding -> slot in its owner's activation record
        self.owner: dict[object, D.Node] = {}    # binding -> the node whose activation holds it
        self.varying: set = set()                # varying bindings
        self.varying_limits: set = set()         # nodes whose `limit` expression varies
        self._calls: list[tuple] = []            # (callee node, arg exprs, caller node)
        self._assigns: list[tuple] = []          # (variable, value expr, control exprs)

    # -------------------------------------------------------------------- queries
    def expr_varying(self, e) -> bool:
        """True when the expression's value can change from one instant to another."""
        if is_literal(e):
            return False
        for sub in walk_expr(e):
            t = type(sub)
            if t is Pseudo:
                if sub.id != "limit":
                    return True
            elif isinstance(sub, Track):
                return True
            elif t is E.VarRef:
                if sub.binding in self.varying:
                    return True
            elif t is E.ModelValue:
                if type(sub.model) is D.Node and self.facts[sub.model].varying:
                    return True
                if type(sub.model) is D.Parameter and sub.model in self.varying:
                    return True
        return False

    def limit_varies(self, node: D.Node) -> bool:
        return node in self.varying_limits

    def item_varying(self, item: D.Item, node: D.Node) -> bool:
        """True when the item's realisation can change with time (not counting its enclosing node's)."""
        for e in item_exprs(item):
            if self.expr_varying(e):
                return True
        t = type(item)
        if t is D.PrimitiveItem and getattr(item.type, "volatile", False):
            return True  # its shape depends on more than its parameters: rebuilt every update
        if t is D.Instance:
            m = item.model
            if type(m) is D.Node:
                return self.instance_varies(m)
            return m in self.varying
        if t is D.If:
            return any(self.item_varying(i, node) for i in (*item.then, *(item.orelse or ())))
        if t is D.For:
            return any(self.item_varying(i, node) for i in item.body)
        if t is D.Prototype:
            return self.item_varying(item.item, node)
        return False


    def instance_varies(self, m: D.Node) -> bool:
        """True when an instance of `m` given arguments that do not vary can change with time.

        Its body depends on its arguments, the enclosing bindings it reads,
        the recursion counters of what it enters, and time (read directly by
        its closure, or through a volatile primitive): a model whose parameter
        is passed an animated value at one call site (`tile(i, j, {...})`) is
        constant at another (`tile(i, j, 0)`).
        """
        f = self.facts[m]
        return (f.reads_time or f.volatile or any(self.limit_varies(n) for n in f.reach | {m})
                or any(b in self.varying for b, _ in f.free))

    def control_varies(self, item: D.Item) -> bool:
        """True when an `if`'s condition or a `for`'s bounds can change with time."""
        return any(self.expr_varying(e) for e in item_exprs(item))


def plain_statement(item: D.Item) -> bool:
    """A primitive, transform or attribute statement of plain values (numbers, strings, points of
    numbers) without a cast: it reads and writes nothing and never varies but by its type (volatile).
    Most statements of a big script are; knowing it at once spares walking their expressions."""
    t = type(item)
    if t is D.PrimitiveItem:
        if item.cast is not None:
            return False
        mods = item.modifiers
    elif t is D.TransformItem or t is D.AttributeItem:
        mods = ()
    else:
        return False
    for a in item.args or ():
        if type(a) is not Number and not is_literal(a):
            return False
    for m in mods:
        for a in m.args or ():
            if type(a) is not Number and not is_literal(a):
                return False
    return True


def analyse(description: D.Description) -> Analysis:
    a = Analysis(description)
    _collect(a, description.root, None, 0)
    _fixpoint(a)
    _closures(a)
    for f in a.facts.values():
        written = [b for b in f.direct_writes if a.owner.get(b) is f.node and b not in a.varying]
        f.env = tuple(sorted([*f.loop_vars, *written], key=lambda b: a.slot[b]))
    return a


# ---------------------------------------------------------------------------- collection


def _collect(a: Analysis, node: D.Node, parent_facts: NodeFacts | None, depth: int) -> None:
    facts = NodeFacts(node, len(a.facts), depth)
    a.facts[node] = facts
    for p in node.params:
        _bind(a, facts, p)
        if p.as_model:
            facts.takes_models = True
    for v in node.variables:
        _bind(a, facts, v)
        if v.init is not None:
            _reads(a, facts, v.init)
            a._assigns.append((v, v.init, ()))
    for child in node.definitions:
        _collect(a, child, facts, depth + 1)
    if node.limit is not None:
        _reads(a, facts, node.limit)
    _items(a, facts, node.items, ())


def _bind(a: Analysis, facts: NodeFacts, binding) -> None:
    a.slot[binding] = facts.nslots
    a.owner[binding] = facts.node
    facts.nslots += 1


def _reads(a: Analysis, facts: NodeFacts, e) -> None:
    if is_literal(e):
        return
    for sub in walk_expr(e):
        t = type(sub)
        if t is E.VarRef:
            facts.direct_reads.add(sub.binding)
        elif t is E.ModelValue:
            if type(sub.model) is D.Node:
                facts.direct_calls.add(sub.model)
                a._calls.append((sub.model, sub.args or [], facts.node))
            else:
                facts.direct_reads.add(sub.model)
        elif t is Pseudo and sub.id != "limit":
            facts.direct_time = True
        elif isinstance(sub, Track):
            facts.direct_time = True
            if type(sub) is ValuatorTrack:
                facts.direct_valuators.add(sub)


def _items(a: Analysis, facts: NodeFacts, items: list[D.Item], control: tuple) -> None:
    for item in items:
        if plain_statement(item):
            continue
        for e in item_exprs(item):
            _reads(a, facts, e)
        t = type(item)
        if t is D.PrimitiveItem and getattr(item.type, "volatile", False):
            facts.direct_volatile = True
        if t is D.Instance:
            if type(item.model) is D.Node:
                facts.direct_calls.add(item.model)
                a._calls.append((item.model, item.args or [], facts.node))
            else:
                facts.direct_reads.add(item.model)
        elif t is D.Assign:
            facts.direct_writes.add(item.target)
            a._assigns.append((item.target, item.value, control))
        elif t is D.If:
            inner = (*control, item.condition)
            _items(a, facts, item.then, inner)
            _items(a, facts, item.orelse or [], inner)
        elif t is D.For:
            _bind(a, facts, item.var)
            facts.loop_vars.append(item.var)
            _items(a, facts, item.body, (*control, item.first, item.last))
        elif t is D.Prototype:
            pass


# ---------------------------------------------------------------------------- fixpoint


def _fixpoint(a: Analysis) -> None:
    """Spread "varying" through bindings and nodes until nothing changes."""
    changed = True
    while changed:
        changed = False
        for node, f in a.facts.items():
            if node.limit is not None and node not in a.varying_limits and a.expr_varying(node.limit):
                a.varying_limits.add(node)
                changed = True
        for var, value, control in a._assigns:
            if var not in a.varying and (a.expr_varying(value) or any(a.expr_varying(c) for c in control)):
                a.varying.add(var)
                changed = True
        for callee, args, _caller in a._calls:
            for p, arg in zip(callee.params, args):
                if p not in a.varying and a.expr_varying(arg):
                    a.varying.add(p)
                    changed = True
        for node, f in a.facts.items():
            if not f.varying and _node_varying(a, node, f):
                f.varying = True
                changed = True


def _node_varying(a: Analysis, node: D.Node, f: NodeFacts) -> bool:
    if f.direct_time or f.direct_volatile:
        return True
    if any(b in a.varying for b in f.direct_reads):
        return True
    if any(v.init is not None and a.expr_varying(v.init) for v in node.variables):
        return True
    for callee in f.direct_calls:
        if a.facts[callee].varying or callee in a.varying_limits:
            return True
    return False


def _closures(a: Analysis) -> None:
    """Reach, free reads and outer writes of each node, through everything it may instance."""
    for node, f in a.facts.items():
        reach: set = set()
        stack = list(f.direct_calls)
        while stack:
            n = stack.pop()
            if n in reach:
                continue
            reach.add(n)
            stack.extend(a.facts[n].direct_calls)
        f.reach = frozenset(reach)
        closure = [f, *(a.facts[n] for n in reach if n is not node)]
        ancestors = set()
        p = node.parent
        while p is not None:
            ancestors.add(p)
            p = p.parent
        free = {}
        writes_outer = False
        reads_time = volatile = False
        for g in closure:
            for b in g.direct_reads:
                owner = a.owner.get(b)
                if owner in ancestors:
                    free[b] = owner
            for b in g.direct_writes:
                if a.owner.get(b) in ancestors:
                    writes_outer = True
            reads_time = reads_time or g.direct_time
            volatile = volatile or g.direct_volatile
        f.free = tuple(sorted(free.items(), key=lambda kv: (a.facts[kv[1]].depth, a.slot[kv[0]])))
        f.writes_outer = writes_outer
        f.reads_time = reads_time
        f.volatile = volatile
        # a valuator changes while time stands still: the cache keys of a node's body hold the values
        # of every valuator its realisation reads
        f.valuators = frozenset().union(*(g.direct_valuators for g in closure))
