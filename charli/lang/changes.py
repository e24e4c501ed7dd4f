"""Reversible changes of a scene description: `Change`s in, the description changed (and back) out.

An edit (`charli.lang.edit`, `charli.lang.declare`) is a list of these, made only once the whole
edit is valid; each knows the node and items it touches (compiled afresh) and can be reverted,
which is what undo is (`charli.kernel.editing`).
"""

from __future__ import annotations

from abc import ABC, abstractmethod
from dataclasses import dataclass
from typing import Any

from ..scene import description as D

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
