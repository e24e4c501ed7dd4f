"""Edits of a scene description: a request in, a list of reversible changes out.

Every edit is *planned* first: the request is checked and resolved (values
given as Python numbers, (x, y, z) tuples, or Charli source text resolved in
the scope of the place edited, so `"{ 0 at 0 sec ease 90 at 2 sec }"` or
`"radius * 2"` work) and turned into `Change`s, which are applied only when
the whole edit is valid, so a refused edit changes nothing. A change knows
the node it touches and the items it changes, so the kernel recompiles those
alone (`Program.recompile`), and it can be reverted, which is what undo is
(`charli.kernel.editing`).

Lists held by the description (arguments, modifiers) are replaced, never
changed in place, so a change can keep the old list as its inverse;
expression nodes are immutable and an edit builds new ones along the path to
the part it replaces. Bodies (item lists), definitions, variables: changes
insert and delete elements of the live lists, keeping the elements'
identity, so undoing a removal brings back the very item. Definitions and
variables are edited by `charli.lang.declare`.
"""

from __future__ import annotations

from abc import ABC, abstractmethod

import dataclasses
from dataclasses import dataclass
from typing import Any

from ..errors import CharliArityError, CharliError, CharliNameError
from ..scene import description as D
from ..scene import expr as E
from ..scene.expr import InterpolatorTrack, kind_of, walk_expr
from ..types.base import arity
from .resolve import Resolver, resolve_snippet, resolve_expression, resolve_statement, scope_for
from .writer import write_expr

_CALL_ITEMS = (D.Instance, D.PrimitiveItem, D.TransformItem, D.AttributeItem)
_PARTS = {"x": 0, "y": 1, "z": 2, 0: 0, 1: 1, 2: 2}

# ---------------------------------------------------------------------------- changes


@dataclass(frozen=True, slots=True, kw_only=True, eq=False)
class Change(ABC):
    """One reversible change: `apply()` makes it, `revert()` takes it back.

    node: the definition whose body or declarations it changes; items: the
    items it changes, with the `if`/`for` items around them (compiled afresh).
    """

    node: D.Node
    items: tuple = ()

    @abstractmethod
    def apply(self) -> None:
        """Make the change."""

    @abstractmethod
    def revert(self) -> None:
        """Take the change back."""


@dataclass(frozen=True, slots=True, kw_only=True, eq=False)
class SetField(Change):
    """`obj.attr` from `old` to `new` (an argument list, an initialiser, a condition, a limit...)."""

    obj: Any
    attr: str
    old: Any
    new: Any

    def apply(self) -> None:
        setattr(self.obj, self.attr, self.new)

    def revert(self) -> None:
        setattr(self.obj, self.attr, self.old)


@dataclass(frozen=True, slots=True, kw_only=True, eq=False)
class Insert(Change):
    """`element` into a live list (a body, a node's definitions or variables) at `index`."""

    container: list
    index: int
    element: Any

    def apply(self) -> None:
        self.container.insert(self.index, self.element)

    def revert(self) -> None:
        del self.container[self.index]


@dataclass(frozen=True, slots=True, kw_only=True, eq=False)
class Delete(Change):
    """`element` out of a live list at `index`."""

    container: list
    index: int
    element: Any

    def apply(self) -> None:
        del self.container[self.index]

    def revert(self) -> None:
        self.container.insert(self.index, self.element)


def apply_changes(changes: list[Change]) -> None:
    for c in changes:
        c.apply()


# ---------------------------------------------------------------------------- finding things


def node_at(description: D.Description, path: str = "") -> D.Node:
    """The definition at a path such as `body/upper_body/arm` (the script itself for "")."""
    if not isinstance(path, str):
        raise CharliError(f"a definition's path is text such as \"body/upper_body/arm\", not {path!r}")
    node = description.root
    for name in [p for p in path.split("/") if p]:
        child = node.definition(name)
        if child is None:
            raise CharliError(f"no definition `{name}` in `{node.path or '<script>'}`")
        node = child
    return node


def locate(description: D.Description, item: D.Item) -> tuple[D.Node, list, int, tuple]:
    """(node, the list holding the item, its index there, the loop variables around it)."""
    node, container, index, loops, _ = _locate(description, item)
    return node, container, index, loops


def touched(description: D.Description, item: D.Item) -> tuple[D.Node, tuple]:
    """The node holding an item, and the item with the `if`/`for` items around it (all changed by an edit)."""
    node, _, _, _, around = _locate(description, item)
    return node, (*around, item)


def enclosing(description: D.Description, item: D.Item) -> D.Item | None:
    """The `if` or `for` item whose body holds the item, or None at the top of a body."""
    around = _locate(description, item)[4]
    return around[-1] if around else None


def _locate(description: D.Description, item: D.Item):
    for node in description.nodes():
        found = _find(node.items, item, (), ())
        if found is not None:
            return (node, *found)
    raise CharliError("that item is not in this scene description")


def _find(items: list, item, loops: tuple, around: tuple):
    for i, it in enumerate(items):
        if it is item:
            return items, i, loops, around
        t = type(it)
        if t is D.Prototype and it.item is item:  # the stand-in's primitive: edited through its prototype
            return items, i, loops, (*around, it)
        if t is D.If:
            found = (_find(it.then, item, loops, (*around, it))
                     or (_find(it.orelse, item, loops, (*around, it)) if it.orelse else None))
            if found:
                return found
        elif t is D.For:
            found = _find(it.body, item, (*loops, it.var), (*around, it))
            if found:
                return found
    return None


def contains(description: D.Description, thing) -> bool:
    """True when a node, item or variable is part of the description."""
    if isinstance(thing, D.Node):
        return any(n is thing for n in description.nodes())
    if isinstance(thing, D.Variable):
        return any(v is thing for n in description.nodes() for v in n.variables)
    try:
        _locate(description, thing)
    except CharliError:
        return False
    return True


def require_member(description, thing, cls) -> None:
    """Refuse a variable or definition that is not part of the description."""
    if not isinstance(thing, cls) or not contains(description, thing):
        what = "variable" if cls is D.Variable else "definition"
        raise CharliError(f"that is not a {what} of this scene description: {thing!r}")


def as_expression(value, node: D.Node, registry, loops: tuple = ()) -> E.Expr:
    """An expression node for a Python number, an (x, y, z) tuple, or Charli source text."""
    if isinstance(value, bool) or not isinstance(value, (int, float, tuple, str, E.Expr)):
        raise CharliError(f"cannot use {value!r} as a Charli value")
    if isinstance(value, E.Expr):
        return value
    if isinstance(value, (int, float)):
        return E.Number(_finite(value))
    if isinstance(value, tuple):
        if len(value) != 3:
            raise CharliError(f"a point has three parts, not {len(value)}")
        return E.Point(*(E.Number(_finite(v)) for v in value))
    return resolve_expression(value, node, registry, loops)


def as_index(i, what: str = "an index") -> int:
    """An index given to an edit: a whole number (a bool or a float is refused, not truncated)."""
    if isinstance(i, bool) or not isinstance(i, int):
        raise CharliError(f"{what} is a whole number, not {i!r}")
    return i


def as_text(text) -> str:
    """Edit text given to an edit: a str (anything else is refused, not converted)."""
    if not isinstance(text, str):
        raise CharliError(f"write the edit as Charli text, not {text!r}")
    return text


def _finite(v) -> float:
    import math

    v = float(v)
    if not math.isfinite(v):
        raise CharliError(f"a Charli number is finite, not {v!r}")
    return v


# ---------------------------------------------------------------------------- addressing a number


def stages(item) -> list:
    """The holders of a statement's modifiers: the statement itself, then each of its casts."""
    out = [item]
    c = getattr(item, "cast", None)
    while c is not None:
        out.append(c)
        c = c.next
    return out


def modifier_at(item, modifier: int):
    """The `modifier`-th modifier written after a statement (from 0), counting those after its casts."""
    if not isinstance(item, (D.Instance, D.PrimitiveItem)):
        raise CharliError(f"{_what(item)} has no modifiers")
    modifier = as_index(modifier, "a modifier's index")
    mods = [m for s in stages(item) for m in s.modifiers]
    if not 0 <= modifier < len(mods):
        raise CharliArityError(f"`{item.name}` has {len(mods)} modifier(s); there is no modifier {modifier + 1}")
    return mods[modifier]


@dataclass(frozen=True, slots=True)
class Slot:
    """Where an expression stands: `holder.attr`, or `holder.attr[index]` for an argument list."""

    holder: Any
    attr: str
    index: int | None = None

    def get(self) -> E.Expr | None:
        value = getattr(self.holder, self.attr)
        return value if self.index is None else value[self.index]

    def replaced(self, expr) -> Any:
        """The attribute's new value with the expression at this slot replaced."""
        if self.index is None:
            return expr
        args = list(getattr(self.holder, self.attr))
        args[self.index] = expr
        return args

    def change(self, node: D.Node, items: tuple, expr) -> SetField:
        return SetField(node=node, items=items, obj=self.holder, attr=self.attr,
                        old=getattr(self.holder, self.attr), new=self.replaced(expr))


def _what(item) -> str:
    """What an item is, with its article: "a reference", "an `if`"."""
    return {D.Instance: "a reference", D.PrimitiveItem: "a primitive statement",
            D.TransformItem: "a transform statement", D.AttributeItem: "an attribute statement",
            D.Assign: "an assignment", D.If: "an `if`", D.For: "a `for`", D.Prototype: "a prototype",
            D.Variable: "a variable", D.Node: "a definition"}.get(type(item), "this item")


def argument_slot(item, index: int, modifier: int | None = None) -> Slot:
    """The slot of argument `index` (from 0) of an item, or of its `modifier`-th modifier."""
    item = item.item if isinstance(item, D.Prototype) else item
    if not isinstance(item, _CALL_ITEMS):
        raise CharliError(f"{_what(item)} has no arguments")
    target = item if modifier is None else modifier_at(item, modifier)
    n = len(target.args or ())
    if not 0 <= as_index(index, "an argument's index") < n:
        raise CharliArityError(f"`{target.name}` has {n} argument(s) here; there is no argument {index + 1}")
    return Slot(target, "args", index)


def expression_slot(target, field: str | None = None) -> Slot:
    """The slot of a non-argument expression: a variable's initialiser, an assignment's value, an `if`'s
    condition, a `for`'s `first` or `last` bound, a definition's `limit`."""
    t = type(target)
    choices = {D.Variable: ("init",), D.Assign: ("value",), D.If: ("condition",), D.For: ("first", "last"),
               D.Node: ("limit",)}.get(t)
    if choices is None:
        raise CharliError(f"{_what(target)} holds its expressions as arguments: give the argument's index")
    field = choices[0] if field is None and len(choices) == 1 else field
    if field not in choices:
        raise CharliError(f"{_what(target)} has " + " and ".join(f"`{c}`" for c in choices)
                          + (f", not `{field}`" if field is not None else ": say which"))
    if t is D.Node and target.parent is None:
        raise CharliError("the script itself has no limit: only a definition has one")
    return Slot(target, field)


def path_in(expr, part=None, cue: int | None = None, path=None) -> tuple:
    """The steps from an expression to one number in it.

    `part` (0, 1, 2 or "x", "y", "z") picks a part of a point, `cue` (from 0)
    the value of a cue; each is taken where it applies, so `<0, {...}, 0>` is
    (part=1, cue=i) and `{<0, 0, 0> at 0 sec ...}` is (cue=i, part=0). Any
    other number is reached by a `path` of steps, as `numbers()` gives them:
    ("part", k), ("cue", k) (a cue's value), ("time", k) (a cue's time),
    ("left", 0), ("right", 0), ("operand", 0), ("arg", k) (a function's or a
    model value's argument).
    """
    if path is not None:
        if part is not None or cue is not None:
            raise CharliError("address a number by a path, or by part= and cue=, not both")
        try:
            steps = tuple((str(kind), int(k)) for kind, k in path)
        except (TypeError, ValueError):
            raise CharliError(f"a path is a list of (step, index) pairs, not {path!r}") from None
        get_at(expr, steps)
        return steps
    if part is not None and part not in _PARTS:
        raise CharliError(f"a point's part is 0, 1, 2 or \"x\", \"y\", \"z\", not {part!r}")
    steps: list = []
    want_part, want_cue = part is not None, cue is not None
    e = expr
    while want_part or want_cue:
        if want_part and type(e) is E.Point:
            k = _PARTS[part]
            steps.append(("part", k))
            e = (e.x, e.y, e.z)[k]
            want_part = False
        elif want_cue and type(e) is InterpolatorTrack:
            if isinstance(cue, bool) or not isinstance(cue, int) or not 0 <= cue < len(e.cues):
                raise CharliError(f"the interpolation has {len(e.cues)} cues; there is no cue {cue!r} (from 0)")
            steps.append(("cue", cue))
            e = e.cues[cue].value
            want_cue = False
        else:
            what = "a point" if want_part else "an interpolation"
            raise CharliError(f"`{write_expr(e)}` is not {what}")
    return tuple(steps)


def _children(e) -> list[tuple[tuple, object]]:
    """The sub-expressions of an expression node, each with its step."""
    t = type(e)
    if t is E.Point:
        return [(("part", 0), e.x), (("part", 1), e.y), (("part", 2), e.z)]
    if t is InterpolatorTrack:
        return ([(("cue", k), c.value) for k, c in enumerate(e.cues)]
                + [(("time", k), c.time) for k, c in enumerate(e.cues)])
    if t is E.Binary:
        return [(("left", 0), e.left), (("right", 0), e.right)]
    if t is E.Unary:
        return [(("operand", 0), e.operand)]
    if t is E.BuiltinCall or t is E.ModelValue:
        return [(("arg", k), a) for k, a in enumerate(e.args or ())]
    return []


def children(e) -> list[tuple[tuple, object]]:
    """The sub-expressions of an expression node, each with its step (as `path_in` takes steps)."""
    return _children(e)


def get_at(expr, steps: tuple):
    for step in steps:
        for st, sub in _children(expr):
            if st == step:
                expr = sub
                break
        else:
            raise CharliError(f"`{write_expr(expr)}` has no part {step!r}")
    return expr


def replace_at(expr, steps: tuple, new):
    """A copy of `expr` with the part at `steps` replaced by `new` (the nodes along the path are new)."""
    if not steps:
        return new
    (kind, k), rest = steps[0], steps[1:]
    if kind == "part":
        parts = [expr.x, expr.y, expr.z]
        parts[k] = replace_at(parts[k], rest, new)
        return dataclasses.replace(expr, x=parts[0], y=parts[1], z=parts[2])
    if kind in ("cue", "time"):
        cues = list(expr.cues)
        field = "value" if kind == "cue" else "time"
        cues[k] = dataclasses.replace(cues[k], **{field: replace_at(getattr(cues[k], field), rest, new)})
        return dataclasses.replace(expr, cues=cues)
    if kind in ("left", "right", "operand"):
        return dataclasses.replace(expr, **{kind: replace_at(getattr(expr, kind), rest, new)})
    args = list(expr.args)
    args[k] = replace_at(args[k], rest, new)
    return dataclasses.replace(expr, args=args)


def where(description: D.Description, target) -> tuple[D.Node, tuple, tuple]:
    """(node, changed items, loop variables in scope) for an item, variable or definition."""
    if isinstance(target, (D.Variable, D.Node)):
        if not contains(description, target):
            raise CharliError(f"that {'variable' if isinstance(target, D.Variable) else 'definition'} is not in "
                              "this scene description")
        return (target.node if isinstance(target, D.Variable) else target), (), ()
    node, _, _, loops, around = _locate(description, target)
    return node, (*around, target), loops


# ---------------------------------------------------------------------------- arguments


def _check_kind(target, index: int, expr) -> None:
    stype = getattr(target, "type", None)
    params = getattr(stype, "params", None) if not isinstance(target, D.Instance) else None
    if params:
        p = params[min(index, len(params) - 1)]
        k = kind_of(expr)
        if k is not None and k != p.kind:
            raise CharliArityError(f"argument {index + 1} of `{target.name}` ({p.name}) must be a {p.kind}, "
                                   f"not a {k}")


def plan_set_argument(description, registry, item, index: int, value, modifier: int | None = None) -> list[Change]:
    """Replace argument `index` (from 0) of an item, or of its `modifier`-th modifier."""
    node, items, loops = where(description, item)
    slot = argument_slot(item, index, modifier)
    expr = as_expression(value, node, registry, loops)
    _check_kind(slot.holder, index, expr)
    return [slot.change(node, items, expr)]


def _arity_check(target, n: int) -> None:
    if isinstance(target, D.Instance):
        raise CharliArityError(f"`{target.name}` takes as many arguments as the model has parameters "
                               f"({len(target.model.params) if isinstance(target.model, D.Node) else 0}): set "
                               "them instead")
    lo, hi = arity(target.type.params)
    if n < lo or (hi is not None and n > hi):
        want = f"{lo}" if lo == hi else f"{lo} to {hi}" if hi is not None else f"at least {lo}"
        raise CharliArityError(f"`{target.name}` takes {want} argument(s), so it cannot have {n}")


def plan_insert_argument(description, registry, item, index: int, value,
                         modifier: int | None = None) -> list[Change]:
    """Insert an argument before argument `index` (at the end when -1) of an item or of a modifier."""
    node, items, loops = where(description, item)
    base = item.item if isinstance(item, D.Prototype) else item
    if not isinstance(base, _CALL_ITEMS):
        raise CharliError(f"{_what(base)} has no arguments")
    target = base if modifier is None else modifier_at(base, modifier)
    args = list(target.args or [])
    index = len(args) if as_index(index) == -1 else index
    if not 0 <= index <= len(args):
        raise CharliArityError(f"`{target.name}` has {len(args)} argument(s): insert at 0 to {len(args)}")
    _arity_check(target, len(args) + 1)
    expr = as_expression(value, node, registry, loops)
    _check_kind(target, index, expr)
    args.insert(index, expr)
    return [SetField(node=node, items=items, obj=target, attr="args", old=target.args, new=args)]


def plan_remove_argument(description, item, index: int, modifier: int | None = None) -> list[Change]:
    """Take out argument `index` of an item or of a modifier (within what its signature allows)."""
    node, items, _ = where(description, item)
    slot = argument_slot(item, index, modifier)
    target = slot.holder
    _arity_check(target, len(target.args) - 1)
    args = list(target.args)
    del args[index]
    return [SetField(node=node, items=items, obj=target, attr="args", old=target.args, new=args)]


def plan_replace_number(description, registry, target, index: int | None, value, modifier: int | None = None,
                        part=None, cue: int | None = None, path=None) -> list[Change]:
    """Replace one number (an argument, a part of a point, a cue value, an initialiser...) by an expression,
    typically an interpolation specification: `{ 0 at 0 sec ease 90 at 2 sec }`."""
    node, items, loops = where(description, target)
    slot = argument_slot(target, index, modifier) if index is not None else expression_slot(target)
    root = slot.get()
    if root is None:
        raise CharliError(f"{_what(target)} has no expression there")
    steps = path_in(root, part, cue, path)
    old = get_at(root, steps)
    if type(old) is not E.Number:
        raise CharliError(f"there is no number there but `{write_expr(old)}`: set the whole expression instead")
    expr = as_expression(value, node, registry, loops)
    k = kind_of(expr)
    if k is not None and k != "number":
        raise CharliArityError(f"a number can only be replaced by a number, not a {k}")
    return [slot.change(node, items, replace_at(root, steps, expr))]


def plan_set_expression(description, registry, target, value, field: str | None = None) -> list[Change]:
    """Replace a non-argument expression: a variable's initialiser (None removes it), an assignment's
    value, an `if`'s condition, a `for`'s bound, a definition's `limit` (None removes it)."""
    slot = expression_slot(target, field)
    node, items, loops = where(description, target)
    if value is None:
        if slot.attr not in ("init", "limit"):
            raise CharliError(f"{_what(target)} must have its `{slot.attr}`")
        return [SetField(node=node, items=items, obj=target, attr=slot.attr, old=slot.get(), new=None)]
    if isinstance(target, D.Node):
        expr = as_expression(value, target, registry)
        for sub in walk_expr(expr):
            if type(sub) is E.VarRef or (type(sub) is E.Pseudo and sub.id == "limit"):
                raise CharliNameError("a limit is evaluated when a traversal starts, so it may use numbers, "
                                      "interpolations, `time` and `frame`, but not "
                                      f"`{sub.name if type(sub) is E.VarRef else 'limit'}`")
    elif isinstance(target, D.Variable):
        expr = as_expression(value, node, registry)
        _check_declared_before(target, expr)
    else:
        expr = as_expression(value, node, registry, loops)
    return [SetField(node=node, items=items, obj=target, attr=slot.attr, old=slot.get(), new=expr)]


def _check_declared_before(var: D.Variable, expr) -> None:
    """An initialiser sees the variables declared before its own (as the resolver does)."""
    before = var.node.variables[:next((i for i, v in enumerate(var.node.variables) if v is var),
                                      len(var.node.variables))]
    for sub in walk_expr(expr):
        if type(sub) is E.VarRef and type(sub.binding) is D.Variable and sub.binding.node is var.node \
                and not any(sub.binding is v for v in before):
            raise CharliNameError(f"`{var.name}` is declared before `{sub.name}`, so its initialiser cannot "
                                  f"read it")


# ---------------------------------------------------------------------------- modifiers


def _resolve_modifiers(text: str, node: D.Node, registry, loops: tuple) -> list[D.Modifier]:
    """Transforms, attributes and operations written as Charli (`"rotatey(30) pull(2)"`), resolved."""
    def read(parser):
        stmt = parser.call_stmt()
        parser.expect(";", "`;`")
        if stmt.cast is not None or not stmt.modifiers:
            raise parser.error("write transforms, attributes or operations here", 0)
        return stmt

    def resolve_it(r: Resolver, stmt):
        return r.modifiers(stmt.modifiers, scope_for(node, loops))

    return resolve_snippet(f"cube(1) {as_text(text).rstrip().rstrip(';')};", "<edit>", registry, read,
                            "write transforms, attributes or operations here", resolve_it)


def plan_insert_modifier(description, registry, item, index: int, text: str) -> list[Change]:
    """Insert modifiers written as Charli (`"rotatey(30)"`, `"pull(3)"`) before modifier `index` of a
    statement (counting those after its casts, as `modifier_at`; -1 appends them to the last stage)."""
    node, items, loops = where(description, item)
    if not isinstance(item, (D.Instance, D.PrimitiveItem)):
        raise CharliError(f"{_what(item)} takes no modifiers: only a reference or a primitive statement does")
    holders = stages(item)
    mods = _resolve_modifiers(text, node, registry, loops)
    counts = [len(h.modifiers) for h in holders]
    total = sum(counts)
    if as_index(index) == -1:
        holder, at = holders[-1], counts[-1]
    else:
        if not 0 <= index <= total:
            raise CharliArityError(f"`{item.name}` has {total} modifier(s): insert at 0 to {total}")
        at = index
        holder = holders[-1]
        for h, n in zip(holders, counts):
            if at <= n:
                holder = h
                break
            at -= n
    target = _stage_type(item, holder)
    for m in mods:
        if m.category == "operation" and (target is None or m.type.applies_to != target):
            raise CharliNameError(f"`{m.name}` is an operation on {m.type.applies_to}; here it would apply to "
                                  f"{'a model' if target is None else '`' + target + '`'}",
                                  hint=f"cast it first: `{item.name} cast to {m.type.applies_to} {m.name}(...)`")
    new = list(holder.modifiers)
    new[at:at] = mods
    return [SetField(node=node, items=items, obj=holder, attr="modifiers", old=holder.modifiers, new=new)]


def _stage_type(item, holder) -> str | None:
    if holder is item:
        return item.type.name if isinstance(item, D.PrimitiveItem) else None
    return holder.target


def plan_remove_modifier(description, item, index: int) -> list[Change]:
    """Take out the `index`-th modifier of a statement (counting those after its casts)."""
    node, items, _ = where(description, item)
    victim = modifier_at(item, index)
    for holder in stages(item):
        for i, m in enumerate(holder.modifiers):
            if m is victim:
                new = holder.modifiers[:i] + holder.modifiers[i + 1:]
                return [SetField(node=node, items=items, obj=holder, attr="modifiers", old=holder.modifiers,
                                 new=new)]
    raise CharliError("that modifier is not in this statement")  # (modifier_at found it: unreachable)


def plan_append_operation(description, registry, item, text: str) -> list[Change]:
    """Append operations (`"pull(3)"`, `"select(<1, 0, 0>) pull(0.5)"`) to a primitive statement or to its
    last cast: the interactive log of operations (thesis §3.4.1)."""
    if not isinstance(item, (D.PrimitiveItem, D.Instance)):
        raise CharliError("operations follow a primitive or a cast")
    node, _, loops = where(description, item)
    ops = _resolve_modifiers(text, node, registry, loops)
    if any(m.category != "operation" for m in ops):
        raise CharliError(f"`{text}` is not a list of operations")
    target = _stage_type(item, stages(item)[-1])
    if target is None or any(m.type.applies_to != target for m in ops):
        raise CharliError(f"`{item.name}` is not a {ops[0].type.applies_to}: cast it first "
                          f"(`{item.name} cast to {ops[0].type.applies_to}`)")
    return plan_insert_modifier(description, registry, item, -1, text)


# ---------------------------------------------------------------------------- items


def body_of(description: D.Description, where_, branch: str | None = None) -> tuple[D.Node, list | None, tuple,
                                                                                  tuple]:
    """(node, body list, loop variables, `if`/`for` items around) for a node or an `if`/`for` item.

    The list is None for the missing `else` of an `if` (an insertion creates it).
    """
    if isinstance(where_, D.Node):
        if not contains(description, where_):
            raise CharliError("that definition is not in this scene description")
        if branch is not None:
            raise CharliError("only an `if` has an `else` branch")
        return where_, where_.items, (), ()
    node, _, _, loops, around = _locate(description, where_)
    around = (*around, where_)
    if type(where_) is D.If:
        if branch in (None, "then"):
            return node, where_.then, loops, around
        if branch == "else":
            return node, where_.orelse, loops, around
        raise CharliError(f"an `if` has the branches \"then\" and \"else\", not {branch!r}")
    if type(where_) is D.For:
        if branch is not None:
            raise CharliError("a `for` has one body: give no branch")
        return node, where_.body, (*loops, where_.var), around
    raise CharliError(f"{_what(where_)} has no body: statements go into a definition, an `if` or a `for`")


def plan_insert_item(description, registry, where_, index: int, text: str,
                     branch: str | None = None) -> tuple[list[Change], D.Item]:
    """Insert a statement written as Charli into a body (a node's, or an `if`/`for` item's) at `index`
    (at the end when -1); returns the changes and the new item."""
    node, body, loops, around = body_of(description, where_, branch)
    item = resolve_statement(as_text(text), node, registry, loops)
    if isinstance(item, D.Prototype):
        if body is not node.items:
            raise CharliError("a prototype stands in the body of a definition itself, not inside `if` or `for`")
        if node.parent is None:
            raise CharliError("a prototype stands in for a model: write it inside a definition")
        if node.prototype is not None:
            raise CharliError(f"`{node.name}` already has a prototype")
    changes: list[Change] = []
    if body is None:  # the first statement of a new `else`
        body = []
        changes.append(SetField(node=node, items=around, obj=where_, attr="orelse", old=None, new=body))
    if as_index(index) < 0:
        index = len(body)
    if index > len(body):
        raise CharliError(f"the body has {len(body)} statement(s): insert at 0 to {len(body)}")
    changes.append(Insert(node=node, items=(*around, item), container=body, index=index, element=item))
    return changes, item


def plan_remove_item(description, item: D.Item) -> list[Change]:
    """Take an item out of the body that holds it."""
    node, container, index, _, around = _locate(description, item)
    return [Delete(node=node, items=(*around, item), container=container, index=index, element=item)]


# ---------------------------------------------------------------------------- direct forms (plan and apply)


def set_argument(description: D.Description, registry, item: D.Item, index: int, value,
                 modifier: int | None = None) -> D.Node:
    """Replace argument `index` (from 0) of an item, or of its `modifier`-th modifier; returns the node."""
    changes = plan_set_argument(description, registry, item, index, value, modifier)
    apply_changes(changes)
    return changes[0].node


def insert_item(description: D.Description, registry, node: D.Node, index: int, text: str) -> D.Item:
    """Insert a statement, written as Charli, into a node's body at `index` (at the end when -1)."""
    changes, item = plan_insert_item(description, registry, node, index, text)
    apply_changes(changes)
    return item


def remove_item(description: D.Description, item: D.Item) -> D.Node:
    """Take an item out of the body that holds it."""
    changes = plan_remove_item(description, item)
    apply_changes(changes)
    return changes[0].node


def append_operation(description: D.Description, registry, item: D.Item, text: str) -> D.Node:
    """Append operations, written as Charli, to a primitive statement or to its last cast."""
    changes = plan_append_operation(description, registry, item, text)
    apply_changes(changes)
    return changes[0].node


# ---------------------------------------------------------------------------- the numbers of a description


@dataclass(frozen=True, slots=True, eq=False)
class NumberPlace:
    """One plain number of the description and its address (`k.valuator(**place.address)` binds it).

    path: the steps from the argument (or initialiser, condition, limit) to
    the number, as `path_in` takes them. start / end: its span in the text the
    description was read from (-1 for a number an edit wrote; positions in
    expressions edits rebuilt from text refer to that text, not the script).
    """

    target: Any
    index: int | None
    modifier: int | None
    path: tuple
    value: float
    start: int
    end: int

    @property
    def address(self) -> dict:
        return {"target": self.target, "index": self.index, "modifier": self.modifier, "path": self.path}


def _places_in(expr, target, index, modifier) -> list[NumberPlace]:
    """Every number inside an expression, in written order, with its path."""
    out: list[NumberPlace] = []

    def visit(e, path: tuple) -> None:
        if type(e) is E.Number:
            out.append(NumberPlace(target, index, modifier, path, e.value, e.start, e.end))
            return
        kids = _children(e)
        if type(e) is InterpolatorTrack:  # written order: value, then time, cue by cue
            n = len(e.cues)
            kids = [kids[i // 2 + (i % 2) * n] for i in range(2 * n)]
        for step, sub in kids:
            visit(sub, (*path, step))

    visit(expr, ())
    return out


def numbers(description: D.Description, target=None) -> list[NumberPlace]:
    """Every plain number of an item, a variable or a definition's own expressions (its limit, its
    variables' initialisers), or of the whole description when `target` is None, in written order.
    (Not a `for`'s bounds, which are set with `set_expression`.)"""
    out: list[NumberPlace] = []

    def of_item(it) -> None:
        base = it.item if type(it) is D.Prototype else it
        if isinstance(base, _CALL_ITEMS):
            for i, a in enumerate(base.args or ()):
                out.extend(_places_in(a, it, i, None))
            if isinstance(base, (D.Instance, D.PrimitiveItem)):
                mods = [m for s in stages(base) for m in s.modifiers]
                for m, mod in enumerate(mods):
                    for i, a in enumerate(mod.args or ()):
                        out.extend(_places_in(a, it, i, m))
        elif type(it) is D.Assign:
            out.extend(_places_in(it.value, it, None, None))
        elif type(it) is D.If:
            out.extend(_places_in(it.condition, it, None, None))

    def of_items(its) -> None:
        inner = None
        for it in D.walk_items(its):
            if it is not inner:  # (a prototype's primitive: its numbers are the prototype's)
                of_item(it)
            inner = it.item if type(it) is D.Prototype else None

    def of_node(n: D.Node, deep: bool) -> None:
        for v in n.variables:
            if v.init is not None:
                out.extend(_places_in(v.init, v, None, None))
        if deep:
            for d in n.definitions:
                of_node(d, True)
            of_items(n.items)
        if n.limit is not None:
            out.extend(_places_in(n.limit, n, None, None))

    if target is None:
        of_node(description.root, True)
    elif isinstance(target, D.Node):
        require_member(description, target, D.Node)
        of_node(target, False)
    elif isinstance(target, D.Variable):
        require_member(description, target, D.Variable)
        if target.init is not None:
            out.extend(_places_in(target.init, target, None, None))
    else:
        _locate(description, target)
        of_item(target)
    return out
