"""The editing cursor (thesis appendix B, "Current Node" and "Current Item"): a place in the description.

A cursor holds a current node (a definition, or the script itself) and a
current item in it (a statement, or none). It moves through the description
as a tree:

- a node's children are its nested definitions, in order, then the items of
  its body; an `if` item's children are the items of its `then` branch and
  then of its `else` branch; a `for` item's are the items of its body; other
  items have none (their modifiers and arguments are edited by index);
- the cursor stands either *at a node* (item None: the node itself, or "no
  current item" in the thesis's words) or *at an item* of that node's body or
  of an `if`/`for` inside it.

So `parent()` goes from an item to the `if`/`for` around it or else to its
node, and from a node to the node that defines it; `first_child()`,
`next()` and `previous()` follow the children lists above (the next sibling
of a node's last definition is the first item of the enclosing body). A move
that has nowhere to go raises a `CharliError` and leaves the cursor where it
was.

Edits go through the kernel (`charli.kernel.editing`), so they are undoable
and show in the next realisation and in `to_script()`. As in the thesis,
statements are inserted after the current item and become the current item;
with no current item they go to the head of the node's body. After an undo
the cursor stays where it was if that place still exists, else it falls back
to the nearest place that does.
"""

from __future__ import annotations

from ..errors import CharliError
from ..scene import description as D
from ..lang import places
from ..lang.writer import write


class Cursor:
    """A current node and item in a kernel's scene description, and edits made there."""

    __slots__ = ("_kernel", "_node", "_item", "_seen")

    def __init__(self, kernel, node: D.Node | None = None, item: D.Item | None = None) -> None:
        self._kernel = kernel
        self._seen = -1
        self._node = node if node is not None else kernel.description.root
        self._item = item
        self._seen = self._stamp()
        if node is not None and not places.contains(kernel.description, node):
            raise CharliError("that definition is not in this scene description")
        if item is not None:
            self.goto(item)

    # -------------------------------------------------------------------- where it is
    def _stamp(self) -> tuple:
        st = self._kernel._editing()
        return (st.edits, id(self._kernel.description))

    def _check(self) -> None:
        """After edits (an undo may have taken the place away), fall back to the nearest place that exists."""
        stamp = self._stamp()
        if stamp == self._seen:
            return
        self._seen = stamp
        d = self._kernel.description
        if not places.contains(d, self._node):
            self._node, self._item = d.root, None
            return
        if self._item is not None:
            try:
                node, _, _, _ = places.locate(d, self._item)
            except CharliError:
                self._item = None
            else:
                self._node = node

    @property
    def node(self) -> D.Node:
        """The current node (a definition, or the script's root)."""
        self._check()
        return self._node

    @property
    def item(self) -> D.Item | None:
        """The current item, or None when the cursor stands at the node."""
        self._check()
        return self._item

    @property
    def path(self) -> str:
        """The current node's path (`body/upper_body/arm`; "" for the script)."""
        return self.node.path

    def __repr__(self) -> str:
        where = self.node.path or "<script>"
        if self._item is None:
            return f"<cursor at {where}>"
        text = write(D.Node(None, items=[self._item])).strip().splitlines()[0]
        return f"<cursor at {where}: {text}>"

    # -------------------------------------------------------------------- moving
    def goto(self, target=None, item: D.Item | None = None) -> "Cursor":
        """Go to a node (or its path; the script when None), or to an item (found wherever it is)."""
        d = self._kernel.description
        self._check()
        if isinstance(target, (str, type(None))):
            target = places.node_at(d, target or "")
        if isinstance(target, D.Node):
            if not places.contains(d, target):
                raise CharliError("that definition is not in this scene description")
            if item is None:
                self._node, self._item = target, None
                return self
            target = item
        if isinstance(target, D.Item):
            node, _, _, _ = places.locate(d, target)
            if item is not None and item is not target:
                raise CharliError("give a node and an item of it, or an item alone")
            self._node, self._item = node, target
            return self
        raise CharliError(f"a cursor goes to a definition, a path or an item, not {target!r}")

    def select(self, pick) -> "Cursor":
        """Go to the statement a pick names (`k.pick(...)[0]`)."""
        from .picking import Pick

        if not isinstance(pick, Pick):
            raise CharliError(f"select takes a pick (from `k.pick(...)`), not {pick!r}")
        return self.goto(pick.item)

    def null_item(self) -> "Cursor":
        """No current item: the cursor stands at its node."""
        self._check()
        self._item = None
        return self

    def children(self) -> list[tuple[D.Node, D.Item | None]]:
        """The places below this one, as (node, item) pairs (item None for a definition)."""
        return self._children(self.node, self.item)

    @staticmethod
    def _children(node: D.Node, item) -> list[tuple[D.Node, D.Item | None]]:
        if item is None:
            return [(d, None) for d in node.definitions] + [(node, it) for it in node.items]
        t = type(item)
        if t is D.If:
            return [(node, it) for it in (*item.then, *(item.orelse or ()))]
        if t is D.For:
            return [(node, it) for it in item.body]
        return []

    def _parent_place(self) -> tuple[D.Node, D.Item | None] | None:
        node, item = self.node, self.item
        if item is not None:
            return node, places.enclosing(self._kernel.description, item)
        if node.parent is None:
            return None
        return node.parent, None

    def parent(self) -> "Cursor":
        """Up one level: from an item to the `if`/`for` around it or to its node; from a node to its parent."""
        place = self._parent_place()
        if place is None:
            raise CharliError("the script is the top of the description: it has no parent")
        self._node, self._item = place
        return self

    def first_child(self) -> "Cursor":
        """Down one level, to the first child (see the module's doc for what the children are)."""
        kids = self.children()
        if not kids:
            what = "the node" if self._item is None else "this item"
            raise CharliError(f"{what} has no children: nothing is defined or written inside it")
        self._node, self._item = kids[0]
        return self

    def _step(self, by: int) -> "Cursor":
        place = self._parent_place()
        if place is None:
            raise CharliError("the script has no siblings")
        siblings = self._children(*place)
        here = next(i for i, (n, it) in enumerate(siblings)
                    if (it is self._item if self._item is not None else (it is None and n is self._node)))
        j = here + by
        if not 0 <= j < len(siblings):
            raise CharliError(f"there is no {'next' if by > 0 else 'previous'} sibling here")
        self._node, self._item = siblings[j]
        return self

    def next(self) -> "Cursor":
        """To the next sibling."""
        return self._step(1)

    def previous(self) -> "Cursor":
        """To the previous sibling."""
        return self._step(-1)

    # -------------------------------------------------------------------- statements
    def _body_of_item(self) -> tuple:
        """(where, branch, index after the current item) for an insertion after it."""
        d = self._kernel.description
        node, container, index, _ = places.locate(d, self.item)
        owner = places.enclosing(d, self.item)
        if owner is None:
            return node, None, index + 1
        if type(owner) is D.If:
            return owner, ("then" if container is owner.then else "else"), index + 1
        return owner, None, index + 1

    def insert(self, text: str, *, inside: bool = False, branch: str | None = None) -> D.Item:
        """Insert a statement written as Charli after the current item (at the head of the node's body when
        there is none) and make it current. `inside=True`: at the head of the current `if`/`for` item's body
        (`branch="else"` for an `if`'s else branch)."""
        k = self._kernel
        if inside:
            if type(self.item) not in (D.If, D.For):
                raise CharliError("only an `if` or a `for` has a body to insert into")
            new = k.insert_item(self.item, 0, text, branch)
        elif self.item is None:
            if branch is not None:
                raise CharliError("a branch is given only with inside=True")
            new = k.insert_item(self.node, 0, text)
        else:
            where, own_branch, index = self._body_of_item()
            new = k.insert_item(where, index, text, own_branch)
        self._check()
        self._item = new
        return new

    def remove(self) -> None:
        """Remove the current item (the cursor moves to its next sibling, else the previous one, else up), or,
        with no current item, the current definition (the cursor moves to its parent)."""
        k = self._kernel
        item = self.item
        if item is None:
            node = self.node
            k.remove_definition(node)
            self._check()
            self._node, self._item = node.parent, None
            return
        place = self._parent_place()
        siblings = [it for _, it in self._children(*place) if it is not None]
        i = next(j for j, it in enumerate(siblings) if it is item)
        after = siblings[i + 1] if i + 1 < len(siblings) else siblings[i - 1] if i > 0 else place[1]
        node = self.node
        k.remove_item(item)
        self._check()
        self._node, self._item = node, after

    # -------------------------------------------------------------------- declarations
    def insert_definition(self, text: str) -> D.Node:
        """Define a model (written as Charli) in the current node, after its other definitions; the cursor
        moves to the new definition (thesis: `new_node`)."""
        new = self._kernel.insert_definition(self.node, text)
        self._check()
        self._node, self._item = new, None
        return new

    def variable(self, name: str) -> D.Variable:
        """A variable declared in the current node."""
        return self._kernel.variable(self.node, name)

    def insert_variable(self, name: str, init=None) -> D.Variable:
        """Declare a variable in the current node, after its others."""
        return self._kernel.insert_variable(self.node, name, init)

    def remove_variable(self, name: str) -> None:
        """Take out a variable of the current node that nothing uses."""
        self._kernel.remove_variable(self.variable(name))

    def set_variable(self, name: str, value) -> None:
        """Set the initialiser of a variable of the current node (None removes it)."""
        self._kernel.set_expression(self.variable(name), value)

    # -------------------------------------------------------------------- parameters and expressions
    def _current(self) -> D.Item:
        if self.item is None:
            raise CharliError("there is no current item: move to a statement first")
        return self.item

    def set_argument(self, index: int, value, modifier: int | None = None) -> None:
        """Replace argument `index` of the current statement (or of its `modifier`-th modifier)."""
        self._kernel.set_argument(self._current(), index, value, modifier)

    def insert_argument(self, index: int, value, modifier: int | None = None) -> None:
        """Insert an argument into the current statement's parameter list (-1: at the end)."""
        self._kernel.insert_argument(self._current(), index, value, modifier)

    def remove_argument(self, index: int, modifier: int | None = None) -> None:
        """Take an argument out of the current statement's parameter list."""
        self._kernel.remove_argument(self._current(), index, modifier)

    def insert_modifier(self, index: int, text: str) -> None:
        """Insert transforms, attributes or operations into the current statement (-1: at the end)."""
        self._kernel.insert_modifier(self._current(), index, text)

    def remove_modifier(self, index: int) -> None:
        """Take a modifier out of the current statement."""
        self._kernel.remove_modifier(self._current(), index)

    def set_expression(self, value, field: str | None = None) -> None:
        """Replace the current item's expression (an assignment's value, an `if`'s condition, a `for`'s
        `"first"`/`"last"` bound), or, at a node, the definition's `limit` (None removes it)."""
        target = self.item if self.item is not None else self.node
        self._kernel.set_expression(target, value, field)

    def replace_number(self, index: int | None, value, *, modifier: int | None = None, part=None,
                       cue: int | None = None, path=None) -> None:
        """Replace a number of the current item by an expression, such as an interpolation
        specification `{ 0 at 0 sec ease 90 at 2 sec }` (addressed as for `valuator`)."""
        self._kernel.replace_number(self._current(), index, value, modifier=modifier, part=part, cue=cue, path=path)

    def valuator(self, index: int | None = None, modifier: int | None = None, *, part=None,
                 cue: int | None = None, path=None):
        """Bind a number of the current item (or of the node's limit, with no item) to a valuator."""
        target = self.item if self.item is not None else self.node
        return self._kernel.valuator(target, index, modifier, part=part, cue=cue, path=path)
