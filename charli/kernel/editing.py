"""The kernel's editing interface (thesis appendix B, DESIGN.md §6): edits, valuators, picking, undo.

`EditingMixin` gives `Kernel` its editing methods. Each edit is planned by
`charli.lang.edit` as reversible changes, applied, and noted: the nodes and
items it touched are recompiled alone at the next update (`Program.recompile`;
adding or removing a *definition* recompiles everything, since the set of
models changed), and the changes go on the undo log.

Undo is a log of commands, each the list of changes one edit made; undoing
reverts them in reverse order, redoing applies them again. The changes hold
the live objects, so an item removed and brought back by undo is the same
item (a cursor, a pick or a studio selection holding it stays valid), and an
edit costs what it changes. The alternative, a snapshot of the script's text
before each edit, was measured and rejected: on a model of 2,000 statements
an edit with its undo costs 0.01 ms as commands, while a snapshot costs a
`to_script()` per edit (20 ms) and a load per undo (500 ms, compiling
included), and a reloaded description has new items, so every reference a
cursor, a pick or an interface held would go stale.

Valuators (thesis §3.4.2 "User Interaction"): `k.valuator(...)` binds one
number of the description to a `ValuatorTrack`; setting `v.value` changes it
in real time while the animation's instant stands still, and `k.refresh()`
re-realises that instant through the incremental update, so only what reads
the valuator is rebuilt. `v.release()` writes the final value back as a
number, one undoable edit. Any other edit, undo or redo first releases the
valuators in use (an edit must not capture a value still moving). A bound
number is not a constant: the checks a load makes of constants (cue times in
order) apply to it where it is evaluated, as to any animated value. Every
number can be addressed: `k.numbers()` lists them with their addresses and
their spans in the text the script was read from (an editor's selection).
"""

from __future__ import annotations

import math
from contextlib import contextmanager
from dataclasses import dataclass, field

from ..errors import CharliError
from ..scene import expr as E
from ..scene.expr import ValuatorTrack, is_literal
from ..lang.writer import write_expr
from ..scene import description as D
from ..lang import declare, edit, places
from ..lang.changes import Delete, Insert, SetField, apply_changes
from .analysis import plain_statement
from .picking import Pick, Picker, made_by
from .textedit import SourceUpdate, unsynced, update_source


@dataclass(slots=True)
class Command:
    """One undoable step: the changes of one edit (or of a group of edits), in the order applied."""

    label: str
    changes: list = field(default_factory=list)


class _Session:
    """The valuators bound in one expression holder (an argument list, an initialiser), released together."""

    __slots__ = ("holder", "attr", "original", "valuators", "node", "items")

    def __init__(self, holder, attr: str, original, node, items) -> None:
        self.holder = holder
        self.attr = attr
        self.original = original  # the holder's value before the first valuator was bound
        self.valuators: list[Valuator] = []
        self.node = node
        self.items = items


class Valuator:
    """A number of the description bound to a valuator track: set `value`, then `k.refresh()`.

    `release()` writes the final value into the description in place of the
    number (one undoable edit) and ends the binding; valuators bound in one
    argument list (or one initialiser) are released together.
    """

    __slots__ = ("_kernel", "track", "_session", "_index", "_steps", "released", "original")

    def __init__(self, kernel, track: ValuatorTrack, session: _Session, index, steps: tuple) -> None:
        self._kernel = kernel
        self.track = track
        self._session = session
        self._index = index
        self._steps = steps
        self.released = False
        self.original = track.value  # the number it replaced

    @property
    def value(self) -> float:
        return self.track.value

    @value.setter
    def value(self, x: float) -> None:
        if self.released:
            raise CharliError("this valuator was released: bind the number again to move it")
        if isinstance(x, bool) or not isinstance(x, (int, float)) or not math.isfinite(x):
            raise CharliError(f"a valuator's value is a finite number, not {x!r}")
        self.track.value = float(x)  # (a Python float: generated code and records test `type(v) is float`)
        self._kernel._valuator_moved()

    def release(self) -> float:
        """Write the final value into the description (and `to_script()`); returns it."""
        if not self.released:
            self._kernel._release_session(self._session)
        return self.track.value

    def __repr__(self) -> str:
        state = "released" if self.released else "bound"
        return f"<valuator {self.track.value:g} ({state}, was {self.original:g})>"


class _EditState:
    __slots__ = ("description", "undo", "redo", "group", "sessions", "picker", "edits")

    def __init__(self, description) -> None:
        self.description = description
        self.undo: list[Command] = []
        self.redo: list[Command] = []
        self.group: Command | None = None
        self.sessions: dict[tuple[int, str], _Session] = {}
        self.picker = Picker()
        self.edits = 0  # changes applied so far (keys the picker's item-to-node table)


def keeps_facts(change) -> bool:
    """Whether a change leaves the load-time analysis as it was: it puts plain values where plain values
    were (an argument list of numbers for another), or inserts, removes or rewrites statements of plain
    values alone, which read, write and vary by nothing (`plain_statement`)."""
    if type(change) is SetField:
        if change.attr == "args":
            return _plain_args(change.old) and _plain_args(change.new)
        return change.attr == "end_comments"
    if type(change) is Insert or type(change) is Delete:
        return isinstance(change.element, D.Item) and plain_statement(change.element)
    return False


def _plain_args(args) -> bool:
    return args is None or all(type(a) is E.Number or is_literal(a) for a in args)


class EditingMixin:
    """Editing methods of `Kernel`: edits, valuators, undo and redo, picking, cursors.

    Places are given as the description's objects: a definition (`k.node(path)`),
    an item (a statement of a body), a `Variable`. Values are Python numbers,
    (x, y, z) tuples, or Charli source text resolved where it goes. Every edit
    shows in the next realisation and in `to_script()`; a refused edit raises a
    `CharliError` and changes nothing.
    """

    # -------------------------------------------------------------------- state
    def _editing(self) -> _EditState:
        st = self.__dict__.get("_edit_state")
        if st is None or st.description is not self.description:
            # (a new description: the kernel re-read its script when the registry changed)
            if st is not None:
                for s in st.sessions.values():
                    for v in s.valuators:
                        v.released = True
            st = self.__dict__["_edit_state"] = _EditState(self.description)
        return st

    def _mark(self, changes) -> None:
        """Note what changed, so the next update recompiles those nodes and items alone (and the next
        text given to `update_source` reads them again)."""
        kept = self.__dict__.get("_facts_kept", not self._edited)
        whole = self.__dict__.setdefault("_edited_whole", set())
        for c in changes:
            self._edited.add(c.node)
            self._edited_items.update(map(id, c.items))
            kept = kept and keeps_facts(c)
            if not c.items:  # (a declaration, a limit, the body's end comments: compiled whole)
                whole.add(c.node)
        self.__dict__["_facts_kept"] = kept
        self._editing().edits += 1
        self.__dict__["_unsynced"] = unsynced(changes, self.__dict__.get("_unsynced", []))

    def _commit(self, label: str, changes: list) -> None:
        apply_changes(changes)
        self._mark(changes)
        st = self._editing()
        if st.group is not None:
            st.group.changes.extend(changes)
        else:
            self._log(Command(label, list(changes)))
        st.redo.clear()

    undo_limit = 1000
    """How many steps undo can take back (the oldest are forgotten beyond it)."""

    def _log(self, cmd: Command) -> None:
        undo = self._editing().undo
        undo.append(cmd)
        if len(undo) > self.undo_limit:
            del undo[:len(undo) - self.undo_limit]

    def _planned(self, label: str, plan, *args):
        """Release the valuators in use, plan an edit, apply it and log it; returns what the plan made."""
        self._release_valuators()
        made = plan(self.description, *args)
        changes, result = made if isinstance(made, tuple) else (made, None)
        self._commit(label, changes)
        return result

    # -------------------------------------------------------------------- finding
    def node(self, path: str = "") -> D.Node:
        """The definition at a path such as `body/upper_body/arm` ("" is the script itself)."""
        return places.node_at(self.description, path)

    def variable(self, node, name: str) -> D.Variable:
        """The variable `name` declared in a definition (a node or its path)."""
        node = self._as_node(node)
        for v in node.variables:
            if v.name == name:
                return v
        raise CharliError(f"`{node.path or '<script>'}` declares no variable `{name}`")

    def _as_node(self, node) -> D.Node:
        if isinstance(node, str):
            return self.node(node)
        if not isinstance(node, D.Node) or not places.contains(self.description, node):
            raise CharliError(f"give a definition of this scene, or its path, not {node!r}")
        return node

    # -------------------------------------------------------------------- statements
    def insert_item(self, node, index: int, text: str, branch: str | None = None):
        """Insert a statement written as Charli into a body at `index` (-1: at the end); returns the item.

        The body is a definition's (a node or its path) or an `if`/`for` item's
        (`branch="else"` for an `if`'s else branch, made if it has none)."""
        where = self._as_node(node) if isinstance(node, (str, D.Node)) else node
        return self._planned("insert statement", edit.plan_insert_item, self.registry, where, index, text, branch)

    def remove_item(self, item) -> None:
        """Take an item out of its body."""
        self._planned("remove statement", edit.plan_remove_item, item)

    def set_argument(self, item, index: int, value, modifier: int | None = None) -> None:
        """Replace an argument of an item (or of its `modifier`-th modifier, counting those after its
        casts) with a number, a point, or Charli source text; the next update shows it."""
        self._planned("set argument", edit.plan_set_argument, self.registry, item, index, value, modifier)

    def insert_argument(self, item, index: int, value, modifier: int | None = None) -> None:
        """Insert an argument before `index` (-1: at the end), within what the type's signature allows."""
        self._planned("insert argument", edit.plan_insert_argument, self.registry, item, index, value, modifier)

    def remove_argument(self, item, index: int, modifier: int | None = None) -> None:
        """Take out an argument, within what the type's signature allows."""
        self._planned("remove argument", edit.plan_remove_argument, item, index, modifier)

    def replace_number(self, target, index: int | None, value, *, modifier: int | None = None, part=None,
                       cue: int | None = None, path=None) -> None:
        """Replace one number by an expression, typically an interpolation (`"{ 0 at 0 sec ease 90 at 2 sec }"`).

        The number is addressed as for `valuator`."""
        self._planned("animate number", edit.plan_replace_number, self.registry, target, index, value, modifier,
                      part, cue, path)

    def set_expression(self, target, value, field: str | None = None) -> None:
        """Replace an expression that is not an argument: a `Variable`'s initialiser, an assignment's value,
        an `if`'s condition, a `for`'s `"first"` or `"last"` bound, a definition's `limit` (None removes an
        initialiser or a limit)."""
        self._planned("set expression", edit.plan_set_expression, self.registry, target, value, field)

    def insert_modifier(self, item, index: int, text: str) -> None:
        """Insert transforms, attributes or operations (`"rotatey(30)"`) before modifier `index` of a statement
        (-1: after its last, or its last cast's)."""
        self._planned("insert modifier", edit.plan_insert_modifier, self.registry, item, index, text)

    def remove_modifier(self, item, index: int) -> None:
        """Take out the `index`-th modifier of a statement (counting those after its casts)."""
        self._planned("remove modifier", edit.plan_remove_modifier, item, index)

    def append_operation(self, item, text: str) -> None:
        """Append operations (`"pull(3)"`) to a primitive statement or its last cast: the log of
        operations (thesis §3.4.1); the next update applies them, and to_script() writes them."""
        self._planned("append operation", edit.plan_append_operation, self.registry, item, text)

    # -------------------------------------------------------------------- declarations
    def insert_definition(self, node, text: str, index: int = -1) -> D.Node:
        """Define a model written as Charli (`"def leg(h) cube(1) scale(1, h, 1); end"`) inside a definition
        (a node or its path); returns its node. The next update compiles everything afresh."""
        return self._planned("insert definition", declare.plan_insert_definition, self.registry,
                             self._as_node(node), text, index)

    def remove_definition(self, node) -> None:
        """Take out a definition that nothing outside it uses."""
        self._planned("remove definition", declare.plan_remove_definition, self._as_node(node))

    def insert_variable(self, node, name: str, init=None, index: int = -1) -> D.Variable:
        """Declare a variable in a definition (after its others when -1), with an optional initialiser."""
        return self._planned("insert variable", declare.plan_insert_variable, self.registry, self._as_node(node),
                             name, init, index)

    def remove_variable(self, variable: D.Variable) -> None:
        """Take out a variable that nothing reads or assigns."""
        self._planned("remove variable", declare.plan_remove_variable, variable)

    # -------------------------------------------------------------------- the script as text
    def update_source(self, text: str) -> SourceUpdate:
        """Make the scene the script `text`: the text is compared with the one the description was read
        from, and only the statements around what changed are parsed, resolved and (at the next update)
        compiled again; what that cannot cover is read whole (`charli.kernel.textedit`).

        Afterwards the kernel equals `charli.loads(text)` (its description, the spans of its numbers and
        statements, its realisations); bad text raises the `CharliErrors` loading raises and changes
        nothing. Valuators in use are released first; undo and redo are cleared (a text edit is undone
        in the text). Returns what was parsed again."""
        st = self._editing()
        if st.group is not None:
            raise CharliError("a new text for the script cannot be part of a group of edits")
        return update_source(self, text)

    def _replace_description(self, description, program) -> None:
        """Take a new description (a text read whole) and its compiled program; every cache is dropped."""
        self.description = description
        self._invalidate()
        self._edited.clear()
        self._edited_items.clear()
        self._recompile(program)

    def _forget_history(self) -> None:
        st = self._editing()
        st.undo.clear()
        st.redo.clear()

    def _restart_controllers(self) -> None:
        """Forget the controllers' captures: they run again from frame 0, as after a fresh load."""
        self._motion = None
        self._valuator_moved()  # (the frames kept for replay were realised from the old captures)

    # -------------------------------------------------------------------- grouping, undo, redo
    @contextmanager
    def edits(self, label: str = "edits"):
        """Group the edits made inside the block into one undoable step."""
        st = self._editing()
        if st.group is not None:  # nested: the outer group takes them
            yield
            return
        st.group = Command(label)
        try:
            yield
        finally:
            group, st.group = st.group, None
            if group.changes:
                self._log(group)
                st.redo.clear()

    def undo(self) -> bool:
        """Take back the last edit (valuators in use are released first, so a drag is undone as one edit);
        False when there is nothing to undo."""
        self._release_valuators()
        st = self._editing()
        if st.group is not None:
            raise CharliError("cannot undo inside a group of edits")
        if not st.undo:
            return False
        cmd = st.undo.pop()
        for c in reversed(cmd.changes):
            c.revert()
        self._mark(cmd.changes)
        st.redo.append(cmd)
        return True

    def redo(self) -> bool:
        """Make again the last edit undone; False when there is none."""
        self._release_valuators()
        st = self._editing()
        if st.group is not None:
            raise CharliError("cannot redo inside a group of edits")
        if not st.redo:
            return False
        cmd = st.redo.pop()
        for c in cmd.changes:
            c.apply()
        self._mark(cmd.changes)
        st.undo.append(cmd)
        return True

    @property
    def can_undo(self) -> bool:
        return bool(self._editing().undo)

    @property
    def can_redo(self) -> bool:
        return bool(self._editing().redo)

    def history(self) -> list[str]:
        """The labels of the steps that undo would take back, oldest first."""
        return [c.label for c in self._editing().undo]

    # -------------------------------------------------------------------- valuators
    def valuator(self, target, index: int | None = None, modifier: int | None = None, *, part=None,
                 cue: int | None = None, path=None) -> Valuator:
        """Bind one number of the description to a valuator, and return it.

        Addressing: `target` an item and `index` its argument (from 0), or of
        its `modifier`-th modifier (counting those after its casts); `target` a
        `Variable` (its initialiser), an assignment (its value), an `if` (its
        condition), a definition (its limit), with `index` None. Inside that
        expression, `part` (0-2 or "x"-"z") takes a part of a point and `cue`
        (from 0) the value of a cue of an interpolation; any other number inside
        it (in an operation, a cue's time, a function's argument) by a `path`
        of steps, as `numbers()` gives them. What is addressed must be a number.
        """
        st = self._editing()
        node, items, _ = places.where(self.description, target)
        slot = (places.argument_slot(target, index, modifier) if index is not None
                else places.expression_slot(target))
        root = slot.get()
        if root is None:
            raise CharliError("there is no expression there to bind")
        steps = places.path_in(root, part, cue, path)
        old = places.get_at(root, steps)
        if type(old) is ValuatorTrack:
            raise CharliError("that number is already bound to a valuator")
        if type(old) is not E.Number:
            raise CharliError(f"a valuator replaces a number, and `{write_expr(old)}` is not one: address a "
                              "number inside it (part=, cue=) or set the expression")
        key = (id(slot.holder), slot.attr)
        session = st.sessions.get(key)
        if session is None:
            session = st.sessions[key] = _Session(slot.holder, slot.attr, getattr(slot.holder, slot.attr),
                                                  node, items)
        track = ValuatorTrack(float(old.value), old.start, old.end)
        change = slot.change(node, items, places.replace_at(root, steps, track))
        change.apply()
        self._mark([change])  # (not logged: the release is the undoable edit)
        v = Valuator(self, track, session, slot.index, steps)
        session.valuators.append(v)
        return v

    def numbers(self, target=None) -> list:
        """The plain numbers of an item, a variable or a definition (or of the whole description), each with
        its address for `valuator(**place.address)` and its span in the text the script was read from."""
        return places.numbers(self.description, target)

    @property
    def valuators(self) -> list[Valuator]:
        """The valuators bound now."""
        return [v for s in self._editing().sessions.values() for v in s.valuators]

    def _release_session(self, session: _Session) -> None:
        st = self._editing()
        st.sessions.pop((id(session.holder), session.attr), None)
        current = getattr(session.holder, session.attr)
        final = list(current) if isinstance(current, list) else current
        for v in session.valuators:
            number = E.Number(v.track.value, v.track.start, v.track.end)
            if v._index is None:
                final = places.replace_at(final, v._steps, number)
            else:
                final[v._index] = places.replace_at(final[v._index], v._steps, number)
            v.released = True
        # (-0.0 and 0.0 are written apart, `-0` and `0`: a move between them is a move)
        moved = any(v.track.value != v.original or math.copysign(1.0, v.track.value) != math.copysign(1.0, v.original)
                    for v in session.valuators)
        new = final if moved else session.original
        change = SetField(node=session.node, items=session.items, obj=session.holder, attr=session.attr,
                               old=current, new=new)
        change.apply()
        self._mark([change])
        if moved:  # one undoable edit: from the number before binding to the released value
            logged = SetField(node=session.node, items=session.items, obj=session.holder, attr=session.attr,
                                   old=session.original, new=final)
            if st.group is not None:
                st.group.changes.append(logged)
            else:
                self._log(Command("valuator", [logged]))
            st.redo.clear()

    def _valuator_moved(self) -> None:
        """Forget the frames kept for replay (realised from controllers' captures): they hold the old value."""
        traversal = self.__dict__.get("_traversal")
        frames = getattr(traversal, "frames", None)
        if frames:
            frames.clear()
            traversal.frames_held = 0

    def _release_valuators(self) -> None:
        st = self.__dict__.get("_edit_state")
        if st is None:
            return
        for session in list(self._editing().sessions.values()):
            self._release_session(session)

    def refresh(self):
        """Realise the current instant again (after moving a valuator, or after edits), through the
        incremental update: only what changed is rebuilt. Returns the realisation."""
        return self._update()

    # -------------------------------------------------------------------- picking
    @property
    def picker(self) -> Picker:
        """The kernel's picker (its world-space triangles are kept between picks)."""
        return self._editing().picker

    def pick(self, origin, direction, *, parent_in_pick: int | bool = 0, tolerance: float = 0.0) -> list[Pick]:
        """What a ray in world space hits in the current realisation, nearest first (one `Pick` per primitive).

        `parent_in_pick` (thesis appendix B): drop that many names from each
        path, giving the instance one level up (per level) and the reference
        statement that made it; True means 1. `tolerance`: lines are picked
        when the ray passes within that distance (surfaces always are).
        """
        r = self.realisation
        table = self._item_nodes()
        return self.picker.pick(r, origin, direction, lambda item: table.get(id(item)), int(parent_in_pick),
                                tolerance)

    def instances_of(self, item) -> list[int]:
        """Indices (in `k.realisation.prims`) of the primitives a statement made, directly or inside the
        instances it made (an `if` or `for`: everything its bodies made)."""
        return made_by(self.realisation, list(D.walk_items([item])))

    # -------------------------------------------------------------------- posing (charli.kernel.posing)
    def plan_pose(self, index: int, target, mode: str = "translate"):
        """The edits that give primitive `index` of the realisation the world matrix `target` (4x4) by a
        move, a rotation about its origin or a scale along its axes (`mode`), written into the statement
        that made it: merged into its transforms, a cue at the current time where they are animated."""
        from .posing import Instant, plan_pose

        r = self.realisation
        if not 0 <= int(index) < len(r.prims):
            raise CharliError(f"the realisation has {len(r.prims)} primitives; there is no primitive {index}")
        item = r.prims[index].item
        instances = len(self.instances_of(item)) if item is not None else 0
        return plan_pose(r, int(index), item, target, mode, Instant(self.time, self.frame, self.fps), instances)

    def pose(self, index: int, target, mode: str = "translate"):
        """Pose primitive `index` (see `plan_pose`): one undoable edit, shown in the next realisation and in
        `to_script()`. Returns the plan (its `message` says how many instances followed)."""
        plan = self.plan_pose(index, target, mode)
        self.apply_plan(plan)
        return plan

    def plan_cue_time(self, address, cue: int, seconds: float):
        """The edit that moves cue `cue` of the interpolation at `address` (a `posing.Address`) to `seconds`:
        its time rewritten, or where its time is an expression the value of the variable it reads."""
        from .posing import plan_cue_time

        return plan_cue_time(self.description, address, cue, float(seconds), self.fps)

    def apply_plan(self, plan) -> None:
        """Make a plan's edits (a pose, a cue moved) as one undoable step."""
        if not plan.ops:
            return
        with self.edits(plan.label):
            for op in plan.ops:
                op.apply(self)

    # -------------------------------------------------------------------- cursors
    def cursor(self, node=None, item=None):
        """A cursor at a definition (a node or its path; the script when None) or at an item."""
        from .cursor import Cursor

        node = self._as_node(node) if node is not None else None
        return Cursor(self, node, item)

    def _item_nodes(self) -> dict[int, D.Node]:
        """id(item) -> the definition holding it, for every item (kept until the next edit)."""
        st = self._editing()
        cached = self.__dict__.get("_item_node_table")
        if cached is not None and cached[0] == (st.edits, id(self.description)):
            return cached[1]
        table: dict[int, D.Node] = {}
        for node in self.description.nodes():
            for it in node.walk_items():
                table[id(it)] = node
        self.__dict__["_item_node_table"] = ((st.edits, id(self.description)), table)
        return table


__all__ = ["EditingMixin", "Valuator", "Command", "Pick", "SourceUpdate"]
