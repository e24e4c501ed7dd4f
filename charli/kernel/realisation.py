"""The scene realisation (thesis §3.4.3): the evaluated scene as a flat list of records.

In: the root fragment of a traversal. Out: what renderers and exporters read —
the records in order (`push`, `pop`, `transform`, `attribute`, `primitive`),
the world matrix of every primitive, the cameras and lights with theirs, and
the listing of figure 3.5.

Records are values: a record says what was evaluated (its kind, name,
parameters, matrix or built geometry) and which description item made it, but
nothing about *where* it stands, so one record object is shared by every
instance that evaluates to the same thing (the H fractal's 65,535 lines are one
`line` record). Where a record stands — its instance path, its world matrix,
its attributes — is a matter of position in the list and is computed here.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from difflib import SequenceMatcher
from operator import attrgetter
from types import MappingProxyType
from typing import Any, Iterator, Mapping

import numpy as np

from ..lang.lexer import quote
from .collector import paused_collector
from ..lang.writer import fmt_number

PUSH, POP, TRANSFORM, ATTRIBUTE, PRIMITIVE = "push", "pop", "transform", "attribute", "primitive"
_EMPTY_ATTRS: MappingProxyType = MappingProxyType({})
_KINDS = {k: k for k in (PUSH, POP, TRANSFORM, ATTRIBUTE, PRIMITIVE)}
_kind, _type = attrgetter("kind"), attrgetter("type")


class Record:
    """One entry of the realisation.

    kind: "push", "pop", "transform", "attribute" or "primitive"; name: the
    type's name ("rotatey"); params: the evaluated arguments (floats, (x, y, z)
    tuples, strings); item: the description item it came from. Transforms have
    `matrix` (4x4), attributes `key` and `value`, primitives `geometry` (with
    `.vertices` and `.faces`) and a `role` ("surface", "line", "camera", "light").

    A scene holds millions of records, so a record keeps one slot for what
    its kind carries (`data`: the matrix, the (key, value) pair or the
    geometry) and reads its role from its type; a push or a pop (two a
    statement) keeps only its kind and item.
    """

    __slots__ = ("kind", "item")
    name = ""
    params: tuple = ()
    type = None
    data = None
    group = 1  # on the first of several primitives made by one cast: how many (its last is i+group-1)

    def __new__(cls, kind: str | None = None, name: str = "", params: tuple = (), item: Any = None, **data):
        if cls is Record and kind is not None and (kind not in _MARKS or name or params
                                                   or any(v is not None for v in data.values())):
            cls = _Record
        return object.__new__(cls)

    def __init__(self, kind: str, name: str = "", params: tuple = (), item: Any = None, *,
                 matrix: np.ndarray | None = None, geometry: Any = None, role: str | None = None,
                 key: str | None = None, value: Any = None, type: Any = None) -> None:
        self.kind = kind = _KINDS.get(kind, kind)  # (the properties below compare kinds by identity)
        self.item = item
        if self.__class__ is Record:
            return  # a push or a pop
        self.name = name
        self.params = params
        self.type = type
        if kind is TRANSFORM:
            self.data = matrix
        elif kind is ATTRIBUTE:
            self.data = (key, value)
        else:
            self.data = geometry
            if role is not None and role != getattr(type, "role", None):
                raise ValueError(f"a {name} record's role is its type's ({getattr(type, 'role', None)!r}), "
                                 f"not {role!r}")
        self.group = 1

    def __setstate__(self, state) -> None:
        """Unpickled: the slots, with the kind as the module's own string (kinds compare by identity)."""
        slots = state[1] if isinstance(state, tuple) else state
        for name, v in (slots or {}).items():
            object.__setattr__(self, name, v)
        self.kind = _KINDS.get(self.kind, self.kind)

    @property
    def matrix(self) -> np.ndarray | None:
        """The 4x4 matrix of a transform record (None for other kinds); read-only.

        A constant statement's transform records are made without their
        matrix (a field of half a million cubes would hold half a million):
        it is computed, and kept, when first asked for.
        """
        if self.kind is not TRANSFORM:
            return None
        m = self.data
        if m is None and self.type is not None:
            m = self.data = transform_matrix(self)
        return m

    @property
    def geometry(self) -> Any:
        """The built geometry of a primitive record (None for other kinds, cameras and lights)."""
        return self.data if self.kind is PRIMITIVE else None

    @property
    def role(self) -> str | None:
        """"surface", "line", "camera" or "light" for a primitive record (its type's), else None."""
        return getattr(self.type, "role", None) if self.kind is PRIMITIVE else None

    @property
    def key(self) -> str | None:
        """The attribute an attribute record sets ("colour"), else None."""
        return self.data[0] if self.kind is ATTRIBUTE else None

    @property
    def value(self) -> Any:
        """The value an attribute record sets, else None."""
        return self.data[1] if self.kind is ATTRIBUTE else None

    @property
    def vertices(self) -> np.ndarray:
        """(N, 3) vertices in local coordinates (surface and line primitives)."""
        if self.geometry is None:
            raise AttributeError(f"a {self.name} record has no vertices")
        return self.geometry.vertices

    @property
    def faces(self) -> tuple:
        """Faces as 0-based vertex-index tuples (surface primitives); lines for line primitives."""
        if self.geometry is None:
            raise AttributeError(f"a {self.name} record has no faces")
        return self.geometry.faces if self.geometry.faces else self.geometry.lines

    def text(self) -> str:
        """The record as one line of the listing: `name( a, b )`."""
        if self.kind in (PUSH, POP):
            return self.kind
        if not self.params:
            return f"{self.name}()"
        return f"{self.name}( {', '.join(format_value(p) for p in self.params)} )"

    def __repr__(self) -> str:
        return f"<{self.kind} {self.text()}>"


class _Record(Record):
    """A record with a name, parameters, a type and what its kind carries (all but push and pop)."""

    __slots__ = ("name", "params", "type", "data", "group")


_MARKS = (PUSH, POP)
_new = object.__new__


def transform_matrix(r: Record) -> np.ndarray:
    """A transform record's matrix, read-only: the one it holds, else computed from its parameters
    (without keeping it: the kernel reads the matrices of constant statements once a traversal)."""
    m = r.data
    if m is None:
        m = r.type.matrix(r.params)
        m.setflags(write=False)
    return m


def mark(kind: str, item: Any) -> Record:
    """A push or pop record (what `Record(PUSH, item=item)` makes, without its dispatch)."""
    r = _new(Record)
    r.kind, r.item = _KINDS[kind], item
    return r


def made_record(kind: str, name: str, params: tuple, item: Any, stype: Any, data: Any) -> Record:
    """A transform, attribute or primitive record from what its kind carries (`data`: the matrix,
    the (key, value) pair, the geometry), without the constructor's dispatch: the kernel makes
    millions."""
    r = _new(_Record)
    r.kind, r.name, r.params, r.item, r.type, r.data, r.group = kind, name, params, item, stype, data, 1
    return r


def format_value(v: Any) -> str:
    """A parameter as the listing shows it: shortest numbers, `<x,y,z>` points, quoted strings."""
    t = type(v)
    if t is float or t is int:
        return fmt_number(float(v))
    if t is tuple:
        return "<" + ",".join(fmt_number(float(x)) for x in v) + ">"
    if t is str:
        return quote(v)
    return repr(v)


class Placed:
    """A camera or light record together with its world matrix."""

    __slots__ = ("record", "world_matrix", "attributes")

    def __init__(self, record: Record, world_matrix: np.ndarray, attributes) -> None:
        self.record = record
        self.world_matrix = world_matrix
        self.attributes = attributes

    def __getattr__(self, name: str):
        return getattr(self.record, name)

    def __repr__(self) -> str:
        return f"<placed {self.record.text()} at {self.world_matrix[:3, 3].round(6).tolist()}>"


@dataclass(frozen=True, slots=True)
class Changes:
    """What an update changed, by primitive (index into `Realisation.prims`), as Hydra reports it.

    rebuilt: False when the update patched the realisation in place (the
    primitives are the same ones, at the same indices); True when it was
    rebuilt, so indices may have moved. dirtied: new index -> the aspects that
    changed ("transform", "geometry", "attributes"). added: new indices with
    no counterpart before; removed: old indices with none now. "geometry" and
    "transform" are exact; "attributes" is conservative after an in-place
    patch (a changed attribute record is reported even if a later one of the
    same kind hides it).
    """

    rebuilt: bool
    dirtied: Mapping[int, frozenset] = field(default_factory=dict)
    added: tuple[int, ...] = ()
    removed: tuple[int, ...] = ()

    @property
    def empty(self) -> bool:
        return not (self.dirtied or self.added or self.removed)


def diff(old: "Realisation | None", new: "Realisation") -> Changes:
    """Changes from one realisation to a rebuilt one, matching primitives by their records."""
    if old is None:
        return Changes(True, {}, tuple(range(len(new.prims))), ())
    old_attrs, new_attrs = old.attributes(), new.attributes()
    dirtied: dict[int, frozenset] = {}
    added: list[int] = []
    removed: list[int] = []

    def compare(i0: int, j0: int, n: int) -> None:
        if n == 0:
            return
        moved = (old.world[i0:i0 + n] != new.world[j0:j0 + n]).any(axis=(1, 2))
        for k in range(n):
            aspects = set()
            if old.prims[i0 + k] is not new.prims[j0 + k]:
                aspects.add("geometry")
            if moved[k]:
                aspects.add("transform")
            if old_attrs[i0 + k] != new_attrs[j0 + k]:
                aspects.add("attributes")
            if aspects:
                dirtied[j0 + k] = frozenset(aspects)

    if len(old.prims) == len(new.prims):
        compare(0, 0, len(new.prims))
    else:
        a = [id(r) for r in old.prims]
        b = [id(r) for r in new.prims]
        for tag, i1, i2, j1, j2 in SequenceMatcher(None, a, b, autojunk=False).get_opcodes():
            if tag == "equal":
                compare(i1, j1, i2 - i1)
            else:
                removed.extend(range(i1, i2))
                added.extend(range(j1, j2))
    return Changes(True, dirtied, tuple(added), tuple(removed))


def attributes_of(records: list) -> list:
    """The attributes in force at each primitive record: a walk keeping a stack across push and pop.

    The same attribute set on the same attributes gives the same mapping (a field of cubes in
    seven colours holds seven mappings, not one a cube).
    """
    out = []
    attrs: Any = _EMPTY_ATTRS
    stack = []
    made: dict = {}
    for r in records:
        k = r.kind
        if k is PRIMITIVE:
            out.append(attrs)
        elif k is PUSH:
            stack.append(attrs)
        elif k is POP:
            attrs = stack.pop()
        elif k is ATTRIBUTE:
            key, value = r.data
            try:
                hit = made.get((id(attrs), key, value))
            except TypeError:  # an unhashable value: not shared
                attrs = MappingProxyType({**attrs, key: value})
                continue
            if hit is None or hit[0] is not attrs:
                hit = made[(id(attrs), key, value)] = (attrs, MappingProxyType({**attrs, key: value}))
            attrs = hit[1]
    return out


class Realisation:
    """The flat realisation of one instant; iterate it for the records in order.

    A kernel updates its realisation in place when it can (the lists and the
    world array are patched), so a `Realisation` describes the kernel's current
    instant; copy what you need to keep. `changes` tells what the last update
    changed.

    What is read off the records is computed on first use and, after an
    in-place update, carried over from the previous realisation when the
    change report says it cannot have changed: the attributes of every
    primitive when no primitive's shape or look changed, which primitives
    are cameras and lights when no shape changed. A scene without attribute
    records has empty attributes everywhere, found without walking them.
    """

    def __init__(self, records: list[Record], prims: list[Record], world: np.ndarray,
                 previous: "Realisation | None" = None, dirty: dict | None = None,
                 changes: "Changes | None" = None) -> None:
        self.records = records
        self.prims = prims          # every primitive record, in order
        self.world = world          # (len(prims), 4, 4): the world matrix of each
        self._attrs: list | None = None
        self._roles: dict | None = None
        self._cameras: list | None = None
        self._lights: list | None = None
        self._changes: Changes | None = None
        self.update: int | None = None  # the kernel's count of updates when this one was made
        self.instant = None             # the `Instant` it realises (set by the kernel)
        if changes is not None:  # known without a diff (a patch that spliced blocks in and out)
            self._changes = changes
            previous = None
        elif dirty is not None:
            self._changes = Changes(False, {i: frozenset(a) for i, a in dirty.items()})
            if previous is not None and previous.records is records and previous.prims is prims:
                self._carry(previous, dirty)
            previous = None  # (a patch's changes are known: no diff against it)
        self._previous = previous

    def _carry(self, previous: "Realisation", dirty: dict) -> None:
        """Take over from the realisation this one patched what the patch did not change."""
        shape = look = False
        for aspects in dirty.values():
            if "geometry" in aspects:
                shape = True
                break
            if "attributes" in aspects:
                look = True
        if not shape:
            self._roles = previous._roles
            if not look:
                self._attrs = previous._attrs

    def known_changes(self) -> Changes | None:
        """`changes` when they are known without computing a diff (an in-place update), else None."""
        return self._changes

    @property
    def changes(self) -> Changes:
        """What changed since the previous update (computed on first use after a rebuild)."""
        if self._changes is None:
            self._changes = diff(self._previous, self)
            self._previous = None
        return self._changes

    def __iter__(self) -> Iterator[Record]:
        return iter(self.records)

    def __len__(self) -> int:
        return len(self.records)

    def __getitem__(self, i):
        return self.records[i]

    def attributes(self) -> list:
        """The attributes in force at each primitive (read-only mappings), in order."""
        if self._attrs is None:
            if ATTRIBUTE not in map(_kind, self.records):  # (a scan in C: no record sets one)
                self._attrs = [_EMPTY_ATTRS] * len(self.prims)
            else:
                with paused_collector():
                    self._attrs = attributes_of(self.records)
        return self._attrs

    def primitives(self, roles=("surface", "line")) -> Iterator[tuple[Record, np.ndarray, Any]]:
        """(record, world matrix, attributes) for each drawable primitive, in order."""
        attrs = self.attributes()
        world = self.world
        for i, r in enumerate(self.prims):
            if r.role in roles:
                yield r, world[i], attrs[i]

    def roles(self) -> dict[str, list[int]]:
        """The indices (in `prims`) of the cameras and of the lights: {"camera": [...], "light": [...]}."""
        if self._roles is None:
            found: dict[str, list[int]] = {"camera": [], "light": []}
            types = set(map(_type, self.prims))
            if any(getattr(t, "role", None) in found for t in types):
                for i, r in enumerate(self.prims):
                    role = r.role
                    if role in found:
                        found[role].append(i)
            self._roles = found
        return self._roles

    def _placed(self, role: str) -> list[Placed]:
        at = self.roles()[role]
        if not at:
            return []
        attrs = self.attributes()
        return [Placed(self.prims[i], self.world[i], attrs[i]) for i in at]

    @property
    def cameras(self) -> list[Placed]:
        if self._cameras is None:
            self._cameras = self._placed("camera")
        return self._cameras

    @property
    def lights(self) -> list[Placed]:
        if self._lights is None:
            self._lights = self._placed("light")
        return self._lights

    def listing(self) -> str:
        """The realisation as text, as figure 3.5: one record a line, two spaces per open push."""
        lines = []
        depth = 0
        for r in self.records:
            k = r.kind
            if k is POP:
                depth -= 1
            lines.append("  " * depth + r.text())
            if k is PUSH:
                depth += 1
        return "\n".join(lines) + ("\n" if lines else "")

    def count(self, kind: str | None = None, name: str | None = None) -> int:
        """How many records have this kind and/or name."""
        return sum(1 for r in self.records if (kind is None or r.kind == kind)
                   and (name is None or r.name == name))

    def instance_paths(self) -> list[str]:
        """The instance path of each primitive: `body/upper_body/arm#2/lower_arm`.

        Each step is a model's name; `#n` numbers the instances of one model
        within the same parent (from 1) when there are several.
        """
        paths = []
        stack: list[tuple[str, dict]] = [("", {})]
        for r in self.records:
            k = r.kind
            if k is PUSH:
                item = r.item
                name = getattr(item, "name", None) if getattr(item, "model", None) is not None else None
                parent_path, counts = stack[-1]
                if name is not None:
                    counts[name] = counts.get(name, 0) + 1
                    step = name if counts[name] == 1 else f"{name}#{counts[name]}"
                    stack.append((f"{parent_path}/{step}" if parent_path else step, {}))
                else:
                    stack.append((parent_path, counts))
            elif k is POP:
                stack.pop()
            elif k is PRIMITIVE:
                paths.append(stack[-1][0])
        return paths

    def instance_frame(self, path: str) -> tuple[np.ndarray, list] | None:
        """(world matrix, the items of each step) of the instance at `path`, or None if there is none.

        The matrix is the instance's own frame: the transforms written after
        its statement applied, its body's not yet. Paths are those of
        `instance_paths()`; found in one pass over the records.
        """
        want = path.strip("/")
        stack: list[tuple[str, dict, np.ndarray, list]] = [("", {}, np.eye(4), [])]
        target_item = None
        for r in self.records:
            k = r.kind
            if target_item is not None:  # past the target's push: only its own transforms still apply
                if k is TRANSFORM and r.item is target_item:
                    p, counts, ctm, items = stack[-1]
                    stack[-1] = (p, counts, ctm @ r.matrix, items)
                    continue
                return stack[-1][2], stack[-1][3]
            if k is PUSH:
                item = r.item
                parent_path, counts, ctm, items = stack[-1]
                name = getattr(item, "name", None) if getattr(item, "model", None) is not None else None
                if name is not None and parent_path is not None:
                    counts[name] = counts.get(name, 0) + 1
                    step = name if counts[name] == 1 else f"{name}#{counts[name]}"
                    p = f"{parent_path}/{step}" if parent_path else step
                    if not want.startswith(p) or (len(want) > len(p) and want[len(p)] != "/"):
                        p = None  # not on the way: still walked, for the counts of its siblings
                    stack.append((p, {}, ctm, items + [item]) if p is not None else (None, {}, ctm, items))
                    if p == want:
                        target_item = item
                else:
                    stack.append((parent_path, counts, ctm, items))
            elif k is POP:
                stack.pop()
            elif k is TRANSFORM:
                p, counts, ctm, items = stack[-1]
                if p is not None:
                    stack[-1] = (p, counts, ctm @ r.matrix, items)
        if target_item is not None:
            return stack[-1][2], stack[-1][3]
        return None
