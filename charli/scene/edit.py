"""Edits of a scene description: change an argument, insert or remove an item.

Each edit changes the description in place and returns the node whose body
it touched, so the kernel can recompile that node alone and drop only the
cached realisations that depend on it. Values are given as Python numbers,
(x, y, z) tuples, or Charli source text, which is resolved in the scope of
the item's body (so `"{ 0 at 0 sec ease 90 at 2 sec }"` or `"radius * 2"`
work). The cursor and undo of the editing API build on these.
"""

from __future__ import annotations

from ..errors import CharliArityError, CharliError
from ..lang import syntax as S
from ..lang.resolve import kind_of, resolve_expression, resolve_statement
from . import description as D

_CALL_ITEMS = (D.Instance, D.PrimitiveItem, D.TransformItem, D.AttributeItem)


def node_at(description: D.Description, path: str = "") -> D.Node:
    """The definition at a path such as `body/upper_body/arm` (the script itself for "")."""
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


def as_expression(value, node: D.Node, registry, loops: tuple = ()) -> S.Expr:
    """An expression node for a Python number, an (x, y, z) tuple, or Charli source text."""
    if isinstance(value, bool) or not isinstance(value, (int, float, tuple, str, S.Expr)):
        raise CharliError(f"cannot use {value!r} as a Charli value")
    if isinstance(value, S.Expr):
        return value
    if isinstance(value, (int, float)):
        return S.Number(float(value))
    if isinstance(value, tuple):
        if len(value) != 3:
            raise CharliError(f"a point has three parts, not {len(value)}")
        return S.Point(*(S.Number(float(v)) for v in value))
    return resolve_expression(value, node, registry, loops)


def set_argument(description: D.Description, registry, item: D.Item, index: int, value,
                 modifier: int | None = None) -> D.Node:
    """Replace argument `index` (from 0) of an item, or of its `modifier`-th modifier."""
    node, _, _, loops = locate(description, item)
    if not isinstance(item, _CALL_ITEMS):
        raise CharliError(f"a {type(item).__name__} item has no arguments")
    target = item if modifier is None else item.modifiers[modifier]
    args = list(target.args or [])
    if not 0 <= index < len(args):
        raise CharliArityError(f"`{target.name}` has {len(args)} argument(s) here; there is no argument "
                               f"{index + 1}")
    expr = as_expression(value, node, registry, loops)
    stype = getattr(target, "type", None)
    params = getattr(stype, "params", None) if not isinstance(target, D.Instance) else None
    if params:
        p = params[min(index, len(params) - 1)]
        k = kind_of(expr)
        if k is not None and k != p.kind:
            raise CharliArityError(f"argument {index + 1} of `{target.name}` ({p.name}) must be a {p.kind}, "
                                   f"not a {k}")
    args[index] = expr
    target.args = args
    return node


def insert_item(description: D.Description, registry, node: D.Node, index: int, text: str) -> D.Item:
    """Insert a statement, written as Charli, into a node's body at `index` (at the end when -1)."""
    item = resolve_statement(text, node, registry)
    if isinstance(item, D.Prototype) and node.prototype is not None:
        raise CharliError(f"`{node.name}` already has a prototype")
    if index < 0:
        index = len(node.items)
    node.items.insert(index, item)
    return item


def remove_item(description: D.Description, item: D.Item) -> D.Node:
    """Take an item out of the body that holds it."""
    node, container, index, _ = locate(description, item)
    del container[index]
    return node


def append_operation(description: D.Description, registry, item: D.Item, text: str) -> D.Node:
    """Append operations, written as Charli (`"pull(3)"`, `"select(<1, 0, 0>) pull(0.5)"`), to a
    primitive statement or to its last cast: the interactive log of operations (thesis §3.4.1)."""
    from ..lang.resolve import resolve_statement

    node, _, _, loops = locate(description, item)
    if not isinstance(item, (D.PrimitiveItem, D.Instance)):
        raise CharliError("operations follow a primitive or a cast")
    stage = item.cast
    while stage is not None and stage.next is not None:
        stage = stage.next
    target = stage.target if stage is not None else (item.type.name if isinstance(item, D.PrimitiveItem) else None)
    probe = resolve_statement(f"{target or 'mesh'}(\"x\") {text}" if target == "mesh" else
                              f"cube(1) cast to {target or 'mesh'} {text}", node, registry, loops)
    ops = probe.modifiers if target == "mesh" else probe.cast.modifiers
    if not ops or any(m.category != "operation" for m in ops):
        raise CharliError(f"`{text}` is not a list of operations")
    if stage is None and target != "mesh":
        raise CharliError(f"`{item.name}` is not a mesh: cast it first (`{item.name} cast to mesh`)")
    (stage.modifiers if stage is not None else item.modifiers).extend(ops)
    return node
