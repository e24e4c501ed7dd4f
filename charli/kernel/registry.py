"""Registries: the named types a script may use, owned by each kernel.

In: the shipped types (`charli.types`, `charli.motion.interpolation`) and
whatever packages register through the `charli.plugins` entry-point group.
Out: look-ups by name for the resolver (what is `rotatey`?) and the traversal
(how is it evaluated?), controller classes for `control` declarations, and
plug-ins' renderer classes for `charli.render.renderer_for`. There is no module-level registry: each kernel holds
its own, so a plug-in or a test can change one without touching another.

Statement names (primitives, transforms, attributes, operations) share one
name space; builtins (`sin`, `noise(x)`) and interpolation functions
(`ease`, `noise(amplitude, hz)`) each have their own.
"""

from __future__ import annotations

import functools
import os
import stat
import sys
import time
from typing import Any

from ..errors import CharliError
from ..motion.controller import Controller
from ..types.base import Attribute, Builtin, Conversion, Operation, Primitive, SceneType, Transform

ENTRY_POINT_GROUP = "charli.plugins"

__all__ = ["Builtin", "Conversion", "ENTRY_POINT_GROUP", "Registry", "plugin_entry_points"]  # Builtin, Conversion: types.base


def plugin_entry_points():
    """The installed `charli.plugins` entry points (`importlib.metadata`).

    Importing importlib.metadata costs a process about 50 ms (a sixth of a
    `charli check`), so when it is not imported yet and no distribution on
    `sys.path` mentions the group, there are none and it is not imported.
    """
    if "importlib.metadata" not in sys.modules and not _may_declare_plugins():
        return ()
    from importlib import metadata

    return metadata.entry_points(group=ENTRY_POINT_GROUP)


def _may_declare_plugins() -> bool:
    """False when no `*.dist-info` or `*.egg-info` folder on `sys.path` has an entry_points.txt naming
    the group and nothing else finds distributions (a zip or an .egg on the path, another finder):
    then importlib.metadata would find no entry point of the group either."""
    import importlib.machinery

    for finder in sys.meta_path:
        if finder is not importlib.machinery.PathFinder and hasattr(finder, "find_distributions"):
            return True
    for entry in sys.path:
        folder = os.fspath(entry) or "."
        if folder.endswith(".egg"):
            return True
        try:
            st = os.stat(folder)
        except OSError:
            continue  # (a folder that is not there: the library passes over it too)
        if not stat.S_ISDIR(st.st_mode):
            return True  # a zip file: let the library read it
        # a folder changed in the last two seconds is read afresh: the clock that stamps it is coarse,
        # and a change in the same tick as a kept reading would leave its time the same ("racy git")
        if time.time_ns() - st.st_mtime_ns < 2_000_000_000:
            if _folder_declares.__wrapped__(folder, st.st_mtime_ns):
                return True
        elif _folder_declares(folder, st.st_mtime_ns):
            return True
    return False


@functools.lru_cache(maxsize=256)
def _folder_declares(folder: str, mtime_ns: int) -> bool:
    """Whether a distribution in `folder` names the group. Kept per folder and modification time,
    as Python's own path finder keeps a folder's listing: installing or removing a distribution
    adds or removes its `*-info` folder and so changes the time, and every `charli.loads` would
    otherwise open every entry_points.txt on the path (about 160 files here; a third of a small
    script's load)."""
    group = ENTRY_POINT_GROUP.encode()
    try:
        with os.scandir(folder) as found:
            infos = [e.name for e in found if e.name.endswith((".dist-info", ".egg-info"))]
    except OSError:
        return False
    for name in infos:
        try:
            with open(os.path.join(folder, name, "entry_points.txt"), "rb") as f:
                if group in f.read():
                    return True
        except OSError:
            pass
    return False


_CATEGORY = {Primitive: "primitives", Transform: "transforms", Attribute: "attributes", Operation: "operations"}


def _fill_shipped(reg: "Registry") -> "Registry":
    """`reg` with the types, interpolations, builtins, conversions and controllers Charli ships."""
    from ..motion.controllers import SHIPPED as CONTROLLERS
    from ..motion.interpolation import SHIPPED as INTERPOLATIONS
    from ..types import SHIPPED as TYPES
    from ..types.builtins import SHIPPED as BUILTINS
    from ..types.casting import SHIPPED_CONVERSIONS

    for entry in (*TYPES, *INTERPOLATIONS, *BUILTINS, *SHIPPED_CONVERSIONS, *CONTROLLERS):
        reg.register(entry)
    return reg


@functools.lru_cache(maxsize=1)
def _shipped() -> "Registry":
    """The shipped entries registered once a process, never handed out: `Registry.default` gives
    each kernel a copy (its own tables; the shipped type objects hold no state, so copies share
    them as `Registry.copy` always has). Registering them anew made 93 registrations and 58 type
    objects, a sixth of a small script's load."""
    return _fill_shipped(Registry())


class Registry:
    """The named types one kernel knows, by category."""

    def __init__(self) -> None:
        self.primitives: dict[str, Primitive] = {}
        self.transforms: dict[str, Transform] = {}
        self.attributes: dict[str, Attribute] = {}
        self.operations: dict[str, Operation] = {}
        self.interpolations: dict[str, Any] = {}
        self.builtins: dict[str, Builtin] = {}
        self.conversions: list[Conversion] = []
        self.controllers: dict[str, type] = {}  # controller classes: each declaration makes its own
        self.renderers: dict[str, type] = {}    # plug-ins' renderer classes (charli.render has the shipped)
        self.version = 0  # bumped on every change, so caches keyed on it drop stale entries

    # -- filling ------------------------------------------------------------------------
    def register(self, entry: Any) -> Any:
        """Register a type class (or instance), a `Builtin`, an interpolation or a `Conversion`."""
        self.version += 1
        if isinstance(entry, Builtin):
            self.builtins[entry.name] = entry
            return entry
        if isinstance(entry, Conversion):
            self.conversions.append(entry)
            return entry
        if isinstance(entry, type) and issubclass(entry, Controller):
            self.controllers[entry.name] = entry
            return entry
        if isinstance(entry, type) and getattr(entry, "category", None) == "renderer":
            self.renderers[entry.name] = entry   # a class: each renderer_for makes its own
            return entry
        obj = entry() if isinstance(entry, type) else entry
        if getattr(obj, "category", None) == "interpolation":
            self.interpolations[obj.name] = obj
            return entry
        for base, attr in _CATEGORY.items():
            if isinstance(obj, base):
                table = getattr(self, attr)
                for name in (obj.name, *obj.aliases):
                    clash = self.statement_type(name)
                    if clash is not None and clash.category != obj.category:
                        raise CharliError(f"cannot register {obj.category} `{name}`: "
                                          f"it is already a {clash.category}")
                    table[name] = obj
                return entry
        raise CharliError(f"cannot register {entry!r}: not a Charli type, builtin or conversion")

    def unregister(self, name: str) -> None:
        """Remove a statement type, builtin or interpolation function by name."""
        self.version += 1
        for table in (self.primitives, self.transforms, self.attributes, self.operations,
                      self.builtins, self.interpolations, self.controllers, self.renderers):
            table.pop(name, None)

    # -- looking up ---------------------------------------------------------------------
    def statement_type(self, name: str) -> SceneType | None:
        """The primitive, transform, attribute or operation called `name`, if any."""
        return (self.primitives.get(name) or self.transforms.get(name)
                or self.attributes.get(name) or self.operations.get(name))

    def statement_names(self) -> list[str]:
        return [*self.primitives, *self.transforms, *self.attributes, *self.operations]

    def all_types(self) -> list[SceneType]:
        """Every registered statement type once (aliases folded)."""
        seen: dict[int, SceneType] = {}
        for table in (self.primitives, self.transforms, self.attributes, self.operations):
            for obj in table.values():
                seen.setdefault(id(obj), obj)
        return list(seen.values())

    def copy(self) -> "Registry":
        other = Registry()
        for attr in ("primitives", "transforms", "attributes", "operations", "interpolations", "builtins",
                     "controllers", "renderers"):
            setattr(other, attr, dict(getattr(self, attr)))
        other.conversions = list(self.conversions)
        return other

    @classmethod
    def default(cls, plugins: bool = True) -> "Registry":
        """The shipped types, then those of every installed `charli.plugins` entry point.

        An entry point names a callable taking the registry (it registers what it
        brings) or a list of entries to register.
        """
        reg = _shipped().copy() if cls is Registry else _fill_shipped(cls())
        if plugins:
            for ep in plugin_entry_points():
                try:
                    loaded = ep.load()
                except Exception as exc:  # a broken plug-in is the user's input, not our crash
                    raise CharliError(f"plug-in `{ep.name}` ({ep.value}) failed to load: {exc}") from exc
                if callable(loaded) and not isinstance(loaded, type):
                    loaded(reg)
                else:
                    for entry in loaded:
                        reg.register(entry)
        return reg
