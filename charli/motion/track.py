"""Tracks (thesis §4.2): the sources of time-varying numbers in a description.

Any number of a scene description may be replaced by a track. A track stands
in an expression tree as a leaf whose value depends on the instant: the
kernel asks it for its value at a time. This module holds the base class and
the interpolator track, which the `{ v at t fn v at t ... }` specifications
become; and the controller track, which reads a value a high-level
controller writes (`sparks.x[i]`).
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

from ..lang.syntax import Cue, Expr


@dataclass(slots=True, repr=False)
class Track(Expr):
    """Base of tracks: an expression leaf whose value varies with time."""


@dataclass(slots=True, repr=False)
class InterpFn:
    """The interpolation function governing one segment, resolved, with its argument expressions."""

    name: str
    function: Any = field(compare=False)  # charli.motion.interpolation.Interpolation
    args: tuple[Expr, ...] = ()
    start: int = field(default=-1, compare=False)
    end: int = field(default=-1, compare=False)


@dataclass(slots=True, repr=False)
class InterpolatorTrack(Track):
    """An interpolation specification: cues (time and value expressions) and the functions between them.

    `fns[i]` governs the segment that ends at `cues[i + 1]`.
    """

    cues: list[Cue]
    fns: list[InterpFn]
    start: int = field(default=-1, compare=False)
    end: int = field(default=-1, compare=False)
    # every cue's time and value a plain number (set by whoever makes the track knowing it, as the
    # resolver does; a copy made with `dataclasses.replace` starts again from False, which is safe):
    # what walks and compiles a baked track's thousands of cues skips looking at each
    plain: bool = field(default=False, init=False, compare=False, repr=False)


@dataclass(slots=True, repr=False)
class ControllerTrack(Track):
    """`name.channel` or `name.channel[index]`: a value written by a high-level controller.

    `control` is the declaration (`charli.scene.description.Control`); the
    kernel supplies, at each instant, the value the controller captured for
    that frame (or its live value while the controller runs). `index` is an
    expression counted from 1, present exactly when the channel is indexed.
    """

    control: Any = field(compare=False)
    name: str
    channel: str
    index: Expr | None = None
    start: int = field(default=-1, compare=False)
    end: int = field(default=-1, compare=False)


# ---------------------------------------------------------------------------- valuator tracks


@dataclass(slots=True, repr=False, eq=False)
class ValuatorTrack(Track):
    """A number an interactive user is controlling (thesis §3.4.2 "User Interaction").

    Its value changes in real time, not in animation time: a UI sets `value`
    while the animation's instant stands still, and the kernel re-realises that
    instant. It stands where a number stood in the description; the writer
    writes its current value, and releasing it puts that value back as a number
    (`charli.kernel.editing`). Compared by identity: two valuators are never
    the same one.
    """

    value: float
    start: int = field(default=-1, compare=False)
    end: int = field(default=-1, compare=False)

    def __eq__(self, other: object) -> bool:
        return self is other

    __hash__ = object.__hash__

    def as_charli(self) -> Expr:
        """The number it stands for now, as written in a script."""
        from ..lang.syntax import Number

        return Number(self.value, self.start, self.end)
