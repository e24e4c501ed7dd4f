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
variables are edited by `charli.lang.declare`; the changes are `charli.lang.changes`', and what
an edit addresses (an item's place, an argument's slot, a number's path) `charli.lang.places`'.
"""

from __future__ import annotations

import math

from ..errors import CharliArityError, CharliError, CharliNameError
from ..scene import description as D
from ..scene import expr as E
from ..scene.expr import kind_of, walk_expr
from ..types.base import arity
from .changes import Change, Delete, Insert, SetField, apply_changes
from .places import (CALL_ITEMS, argument_slot, article, as_index, contains, expression_slot, get_at, modifier_at,
                     path_in, place_of, replace_at, stages, where)
from .resolve import Resolver, resolve_snippet, resolve_expression, resolve_statement, scope_for
from .writer import write_expr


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


def as_text(text) -> str:
    """Edit text given to an edit: a str (anything else is refused, not converted)."""
    if not isinstance(text, str):
        raise CharliError(f"write the edit as Charli text, not {text!r}")
    return text


def _finite(v) -> float:
    v = float(v)
    if not math.isfinite(v):
        raise CharliError(f"a Charli number is finite, not {v!r}")
    return v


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
    if not isinstance(base, CALL_ITEMS):
        raise CharliError(f"{article(base)} has no arguments")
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
        raise CharliError(f"{article(target)} has no expression there")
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
            raise CharliError(f"{article(target)} must have its `{slot.attr}`")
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
        raise CharliError(f"{article(item)} takes no modifiers: only a reference or a primitive statement does")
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
    node, _, _, loops, around = place_of(description, where_)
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
    raise CharliError(f"{article(where_)} has no body: statements go into a definition, an `if` or a `for`")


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
    node, container, index, _, around = place_of(description, item)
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
