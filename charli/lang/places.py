"""Places in a scene description: an item, a variable, a definition or a number in, where it
stands out (the node and body holding it, the loops around it, the slot and path of an expression).

The edits (`charli.lang.edit`) and the kernel's cursor, posing and valuators address what they
change through these; `numbers` lists every plain number of a description with its address.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass
from typing import Any

from ..errors import CharliArityError, CharliError
from ..scene import description as D
from ..scene import expr as E
from ..scene.expr import InterpolatorTrack
from .changes import SetField
from .writer import write_expr

CALL_ITEMS = (D.Instance, D.PrimitiveItem, D.TransformItem, D.AttributeItem)
"""The items that take arguments."""
_PARTS = {"x": 0, "y": 1, "z": 2, 0: 0, 1: 1, 2: 2}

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
    node, container, index, loops, _ = place_of(description, item)
    return node, container, index, loops


def touched(description: D.Description, item: D.Item) -> tuple[D.Node, tuple]:
    """The node holding an item, and the item with the `if`/`for` items around it (all changed by an edit)."""
    node, _, _, _, around = place_of(description, item)
    return node, (*around, item)


def enclosing(description: D.Description, item: D.Item) -> D.Item | None:
    """The `if` or `for` item whose body holds the item, or None at the top of a body."""
    around = place_of(description, item)[4]
    return around[-1] if around else None


def place_of(description: D.Description, item: D.Item):
    """(node, the list holding the item, its index there, the loop variables around it, the `if`/`for`
    items around it); a CharliError when the item is not in the description."""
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
        place_of(description, thing)
    except CharliError:
        return False
    return True


def require_member(description, thing, cls) -> None:
    """Refuse a variable or definition that is not part of the description."""
    if not isinstance(thing, cls) or not contains(description, thing):
        what = "variable" if cls is D.Variable else "definition"
        raise CharliError(f"that is not a {what} of this scene description: {thing!r}")


def as_index(i, what: str = "an index") -> int:
    """An index given to an edit: a whole number (a bool or a float is refused, not truncated)."""
    if isinstance(i, bool) or not isinstance(i, int):
        raise CharliError(f"{what} is a whole number, not {i!r}")
    return i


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
        raise CharliError(f"{article(item)} has no modifiers")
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


def article(item) -> str:
    """What an item is, with its article: "a reference", "an `if`"."""
    return {D.Instance: "a reference", D.PrimitiveItem: "a primitive statement",
            D.TransformItem: "a transform statement", D.AttributeItem: "an attribute statement",
            D.Assign: "an assignment", D.If: "an `if`", D.For: "a `for`", D.Prototype: "a prototype",
            D.Variable: "a variable", D.Node: "a definition"}.get(type(item), "this item")


def argument_slot(item, index: int, modifier: int | None = None) -> Slot:
    """The slot of argument `index` (from 0) of an item, or of its `modifier`-th modifier."""
    item = item.item if isinstance(item, D.Prototype) else item
    if not isinstance(item, CALL_ITEMS):
        raise CharliError(f"{article(item)} has no arguments")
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
        raise CharliError(f"{article(target)} holds its expressions as arguments: give the argument's index")
    field = choices[0] if field is None and len(choices) == 1 else field
    if field not in choices:
        raise CharliError(f"{article(target)} has " + " and ".join(f"`{c}`" for c in choices)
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
    node, _, _, loops, around = place_of(description, target)
    return node, (*around, target), loops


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
        if isinstance(base, CALL_ITEMS):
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
        place_of(description, target)
        of_item(target)
    return out
