"""The scene description (thesis §3.4.1): the live, editable form of a script.

One `Node` per model definition (and one for the script itself) holds its
parameters, variables, nested definitions, recursion limit and a list of
*items*, one per statement. Parameters stay unevaluated: expression trees
whose leaves are numbers, strings, references to variables and parameters,
pseudo-variables and tracks. The resolver builds a description from a syntax
tree; the writer turns one back into Charli source; the kernel traverses it.

Names are resolved: an item or reference holds the object it names (a
`Node`, a `Variable`, a registered type) beside the name as written. Equality
compares what a description says — names, values, structure and comments —
and leaves out positions and the links back to parents, so a description
equals the one parsed from its own written form.

Items and nodes are mutable (editing changes them in place); expression nodes
(`charli.scene.expr`) are treated as immutable and are replaced, never changed.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

from ..errors import FILE_SHIFT
from .expr import Expr

def file_index(offset: int) -> int:
    """Which file of a load an offset points into: 0 for the script, n for its n-th include
    (`charli.errors.FILE_SHIFT`); an item made by an edit (offset −1) counts as the script's."""
    return offset >> FILE_SHIFT if offset >= 0 else 0


# ---------------------------------------------------------------------------- bindings


@dataclass(slots=True)
class Comments:
    """Comments attached to a statement: whole lines before it, and one after it on its line."""

    leading: list[str] = field(default_factory=list)
    trailing: str | None = None


@dataclass(slots=True, eq=False)
class Parameter:
    """A definition's parameter: a slot of each activation record."""

    name: str
    index: int
    node: "Node" = field(repr=False)
    start: int = -1
    end: int = -1
    as_model: bool = False  # instanced as a statement in the body, so it must receive a model


@dataclass(slots=True, eq=False)
class Variable:
    """A variable declared with `var`, with its optional initialiser."""

    name: str
    init: Expr | None
    node: "Node" = field(repr=False)
    comments: Comments = field(default_factory=Comments)
    start: int = -1
    end: int = -1

    def same(self, other: "Variable") -> bool:
        return self.name == other.name and self.init == other.init and self.comments == other.comments


@dataclass(slots=True, eq=False)
class LoopVar:
    """The variable a `for` declares, local to its body."""

    name: str
    start: int = -1
    end: int = -1


# ---------------------------------------------------------------------------- items


@dataclass(slots=True)
class Modifier:
    """A transform, attribute or operation written after a statement."""

    name: str
    type: Any = field(compare=False)  # Transform | Attribute | Operation
    args: list[Expr] | None
    start: int = field(default=-1, compare=False)
    end: int = field(default=-1, compare=False)

    @property
    def category(self) -> str:
        return self.type.category


@dataclass(slots=True)
class Cast:
    """`cast to target` with the operations that follow it, and possibly a further cast."""

    target: str
    modifiers: list[Modifier] = field(default_factory=list)
    next: "Cast | None" = None
    start: int = field(default=-1, compare=False)
    end: int = field(default=-1, compare=False)


@dataclass(slots=True)
class Item:
    """Base of items: one statement of a body."""


@dataclass(slots=True)
class Instance(Item):
    """A reference: an instance of a model (a `Node`, or a parameter holding a model)."""

    name: str
    model: Any = field(compare=False)  # Node | Parameter
    args: list[Expr] | None
    modifiers: list[Modifier] = field(default_factory=list)
    cast: Cast | None = None
    comments: Comments = field(default_factory=Comments)
    start: int = field(default=-1, compare=False)
    end: int = field(default=-1, compare=False)


@dataclass(slots=True)
class PrimitiveItem(Item):
    name: str
    type: Any = field(compare=False)  # Primitive
    args: list[Expr] | None
    modifiers: list[Modifier] = field(default_factory=list)
    cast: Cast | None = None
    comments: Comments = field(default_factory=Comments)
    start: int = field(default=-1, compare=False)
    end: int = field(default=-1, compare=False)


@dataclass(slots=True)
class TransformItem(Item):
    """A bare transform: concatenates onto the current matrix for the rest of the body."""

    name: str
    type: Any = field(compare=False)
    args: list[Expr] | None
    comments: Comments = field(default_factory=Comments)
    start: int = field(default=-1, compare=False)
    end: int = field(default=-1, compare=False)


@dataclass(slots=True)
class AttributeItem(Item):
    """A bare attribute: sets the attribute for the rest of the body."""

    name: str
    type: Any = field(compare=False)
    args: list[Expr] | None
    comments: Comments = field(default_factory=Comments)
    start: int = field(default=-1, compare=False)
    end: int = field(default=-1, compare=False)


@dataclass(slots=True)
class Assign(Item):
    name: str
    target: Variable = field(compare=False)
    value: Expr
    comments: Comments = field(default_factory=Comments)
    start: int = field(default=-1, compare=False)
    end: int = field(default=-1, compare=False)


@dataclass(slots=True)
class If(Item):
    condition: Expr
    then: list[Item]
    orelse: list[Item] | None = None
    comments: Comments = field(default_factory=Comments)
    end_comments: list[str] = field(default_factory=list)
    start: int = field(default=-1, compare=False)
    end: int = field(default=-1, compare=False)


@dataclass(slots=True)
class For(Item):
    var: LoopVar = field(compare=False)
    name: str
    first: Expr
    last: Expr
    body: list[Item]
    comments: Comments = field(default_factory=Comments)
    end_comments: list[str] = field(default_factory=list)
    start: int = field(default=-1, compare=False)
    end: int = field(default=-1, compare=False)


@dataclass(slots=True)
class Prototype(Item):
    """`prototype primitive`: the stand-in drawn for the model when prototypes are on."""

    item: PrimitiveItem
    comments: Comments = field(default_factory=Comments)
    start: int = field(default=-1, compare=False)
    end: int = field(default=-1, compare=False)


# ---------------------------------------------------------------------------- nodes


@dataclass(slots=True, eq=False)
class Control:
    """`control name = kind(args);`: a high-level motion controller of the script.

    `kind` is the registered controller class; `args` are expressions of
    constants, interpolations, `time` and `frame`, which the controller
    evaluates at the instants it steps (so its parameters are animatable).
    """

    name: str
    kind_name: str
    kind: Any = field(repr=False)
    args: list[Expr]
    comments: Comments = field(default_factory=Comments)
    start: int = -1
    end: int = -1

    def __eq__(self, other: object) -> bool:
        if not isinstance(other, Control):
            return NotImplemented
        return (self.name, self.kind_name, self.args) == (other.name, other.kind_name, other.args)

    __hash__ = object.__hash__


@dataclass(slots=True)
class Include:
    """`include "path";` in a body: the file whose definitions, variables and statements were
    placed there (they are in the node's lists like its own, their spans in that file).

    path: as written; file: the file it named (an absolute path, or "charli:NAME" for the
    shipped library); section and position: where it stands among the node's own
    declarations and statements (see `charli.lang.syntax.IncludeStmt`); added: how many
    variables, definitions and statements it placed (0 of each when the file was already
    included around it, so it added nothing).
    """

    path: str
    file: str = field(compare=False)
    section: str = "stmts"
    position: int = 0
    comments: Comments = field(default_factory=Comments)
    added: tuple = field(default=(0, 0, 0), compare=False)
    start: int = field(default=-1, compare=False)
    end: int = field(default=-1, compare=False)


@dataclass(slots=True, eq=False)
class Node:
    """One model definition (the script itself is the root node, with no name)."""

    name: str | None
    parent: "Node | None" = field(default=None, repr=False)
    params: list[Parameter] = field(default_factory=list)
    variables: list[Variable] = field(default_factory=list)
    definitions: list["Node"] = field(default_factory=list)
    items: list[Item] = field(default_factory=list)
    limit: Expr | None = None
    controls: list["Control"] = field(default_factory=list)  # only the script (root) declares them
    comments: Comments = field(default_factory=Comments)
    end_comments: list[str] = field(default_factory=list)
    start: int = -1
    end: int = -1
    includes: list[Include] = field(default_factory=list)

    @property
    def prototype(self) -> Prototype | None:
        for item in self.items:
            if isinstance(item, Prototype):
                return item
        return None

    @property
    def path(self) -> str:
        """The definition's name qualified by its enclosing ones: `body/upper_body/arm`."""
        names = []
        node: Node | None = self
        while node is not None and node.name is not None:
            names.append(node.name)
            node = node.parent
        return "/".join(reversed(names))

    def definition(self, name: str) -> "Node | None":
        for d in self.definitions:
            if d.name == name:
                return d
        return None

    def walk(self):
        """This node and every node nested in it, parents first."""
        yield self
        for d in self.definitions:
            yield from d.walk()

    def walk_items(self):
        """Every item of this node's body and of the bodies inside it (`walk_items`); the items of
        nested definitions are theirs."""
        return walk_items(self.items)

    def exprs(self):
        """(where, expression) for every expression written in this node's body, in order: each
        variable's initialiser (where: the variable), each control's arguments (the control), the
        limit (the node), then each item's (the item), those of items inside `if`/`for` included;
        a nested definition's are its own."""
        for v in self.variables:
            if v.init is not None:
                yield v, v.init
        for c in self.controls:
            for a in c.args:
                yield c, a
        if self.limit is not None:
            yield self, self.limit
        for it in walk_items(self.items):
            if type(it) is not Prototype:  # (its primitive comes next)
                for e in item_exprs(it):
                    yield it, e

    def __eq__(self, other: object) -> bool:
        if not isinstance(other, Node):
            return NotImplemented
        return (self.name == other.name
                and [p.name for p in self.params] == [p.name for p in other.params]
                and len(self.variables) == len(other.variables)
                and all(a.same(b) for a, b in zip(self.variables, other.variables))
                and self.definitions == other.definitions
                and self.items == other.items
                and self.limit == other.limit
                and self.controls == other.controls
                and self.comments == other.comments
                and self.end_comments == other.end_comments
                and self.includes == other.includes)

    __hash__ = object.__hash__

    def __repr__(self) -> str:
        return f"<Node {self.path or '<script>'}: {len(self.items)} items>"


@dataclass(slots=True, eq=False)
class Description:
    """A whole scene description: its root node and the source it came from."""

    root: Node
    source: Any = field(default=None, repr=False)  # charli.errors.Source
    include_dirs: tuple = field(default=(), repr=False)  # where `include` looked, after the file's folder
    assets: Any = field(default=None, repr=False)        # charli.types.assets.Assets: the files it read

    def from_include(self, thing) -> bool:
        """Whether a variable, definition, control or item was read from an included file
        rather than written in the script itself (edits, and text added with `add_script`,
        count as the script's)."""
        k = file_index(getattr(thing, "start", -1))
        if k == 0:
            return False
        table = getattr(self.source, "table", None)
        return table is None or k >= len(table) or table[k].included_from is not None

    def __eq__(self, other: object) -> bool:
        if not isinstance(other, Description):
            return NotImplemented
        return self.root == other.root

    __hash__ = object.__hash__

    def nodes(self):
        """Every node, the root first."""
        return self.root.walk()

    def exprs(self):
        """(node, where, expression) for every expression of the description, node by node, the
        root first (`Node.exprs`)."""
        for node in self.root.walk():
            for where, e in node.exprs():
                yield node, where, e


# ---------------------------------------------------------------------------- walks


def walk_items(items):
    """Every item of a body and of the bodies inside it (an `if`'s branches, a `for`'s body, a
    prototype's primitive), in text order, each before the ones inside it (with a stack of its
    own: a body nested 10,000 deep is walked without recursion)."""
    stack = [iter(items)]
    while stack:
        for it in stack[-1]:
            yield it
            t = type(it)
            if t is If:
                if it.orelse:
                    stack.append(iter(it.orelse))
                stack.append(iter(it.then))
                break
            if t is For:
                stack.append(iter(it.body))
                break
            if t is Prototype:
                yield it.item
        else:
            stack.pop()


def item_exprs(item: Item):
    """The expressions written directly in an item (not in the items nested in `if`/`for`)."""
    t = type(item)
    if t in (Instance, PrimitiveItem):
        yield from item.args or ()
        for m in item.modifiers:
            yield from m.args or ()
        c = item.cast
        while c is not None:
            for m in c.modifiers:
                yield from m.args or ()
            c = c.next
    elif t in (TransformItem, AttributeItem):
        yield from item.args or ()
    elif t is Assign:
        yield item.value
    elif t is If:
        yield item.condition
    elif t is For:
        yield item.first
        yield item.last
    elif t is Prototype:
        yield from item_exprs(item.item)
