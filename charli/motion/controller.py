"""High-level motion controllers (thesis §3.4.2, §4.2): the interface between a controller and the kernel.

A script declares a controller at its top and reads what it writes anywhere a
number goes::

    control whip = springs("hand", 12, 0.08);
    ...
    for i = 1 to 12  link translate(whip.x[i], whip.y[i], whip.z[i]);  end;

Each read (`whip.x[i]`) is a *controller track* (`ControllerTrack`). The
kernel captures every channel once per frame, replays a frame shown again
from the capture without waking the controller, and writes the captures back
into the script as keyframes (`charli bake`).

A controller is a class with a `name`, the `params` of its declaration (the
same `Param` signatures as the scene types, checked at load), its `channels`
(name -> indexed?) and two methods:

- `start(ctx)`: set the state at the start time (`ctx.time`) and schedule
  the first event notices (`ctx.schedule(time, action)`);
- `values()`: the current value of every channel — a float, or for an
  indexed channel a sequence of floats (read from 1 in scripts). It may be
  asked before `start` (the realisation a controller reads while starting
  shows its initial values), so a new controller must already have values.

Its actions run when the event list reaches their notices; through `ctx` they
read the realisation at that instant (`ctx.world_matrix("body/arm#2")`,
`ctx.position(...)`, `ctx.realisation`) and the declaration's arguments
evaluated at that instant (`ctx.args()`, so controller parameters are
animatable). What a controller reads is recorded: an edit that can change
it makes the capture *stale* (the kernel says so and re-runs on request).
"""

from __future__ import annotations

import math
from abc import ABC, abstractmethod
from typing import Any, Callable, ClassVar, Protocol, Sequence

import numpy as np

from ..errors import CharliEvaluationError
from ..types.base import Param


class ControlContext(Protocol):
    """What a controller sees of the kernel: the event list's time, its arguments, the realisation."""

    time: float          # the current animation time (seconds)
    fps: float
    frame_dt: float      # 1 / fps

    def args(self) -> tuple: ...
    def schedule(self, time: float, action: Callable[[], Any], priority: int = 0, label: str = "") -> None: ...
    def every(self, interval: float, action: Callable[[], Any], label: str = "") -> None: ...
    def world_matrix(self, path: str) -> np.ndarray: ...
    def position(self, path: str) -> np.ndarray: ...

    @property
    def realisation(self) -> Any: ...


class Controller(ABC):
    """Base of high-level motion controllers; subclass, set the class attributes, register the class.

    The docstring, `thesis` and `example` make its entry in the language
    reference (as for `charli.types.base.SceneType`).
    """

    category: ClassVar[str] = "controller"
    name: ClassVar[str]
    params: ClassVar[tuple[Param, ...]] = ()
    thesis: ClassVar[str] = ""
    example: ClassVar[str] = ""
    channels: ClassVar[dict[str, bool]] = {}   # channel name -> indexed (one value per item)
    item_noun: ClassVar[str] = "item"           # what an index counts, for messages
    # the parameter that sets how many items it holds (every item's channels are captured at every
    # frame): the kernel refuses more than its `max_records` before the controller is sized
    count: ClassVar[str | None] = None

    def __init__(self, declared: str) -> None:
        self.declared = declared  # the name the script gave it

    def prepare(self, args: tuple) -> None:
        """Size the state from the arguments at the start time, before any controller starts.

        A controller that starts may read the realisation, which reads every
        controller's channels: so each must already have its initial values.
        """

    @abstractmethod
    def start(self, ctx: ControlContext) -> None:
        """Set the state at `ctx.time` and schedule the first event notices."""

    @abstractmethod
    def values(self) -> dict[str, float | Sequence[float] | np.ndarray]:
        """The current value of every channel."""


MAX_SUBSTEPS = 1000
"""The most steps a controller takes between two frames."""


def check_arguments(kind: type[Controller], args: tuple) -> tuple:
    """A declaration's evaluated arguments, refused unless every number is finite and within its
    parameter's `low` and `high` (for a controller they bind: they keep its arithmetic in range)."""
    params = kind.params
    for i, v in enumerate(args):
        if not params:
            break
        p = params[min(i, len(params) - 1)]
        values = v if type(v) is tuple else (v,) if type(v) is float else ()
        for x in values:
            if not math.isfinite(x):
                raise CharliEvaluationError(f"argument {i + 1} of `{kind.name}` ({p.name}) is not finite: {x!r}")
        if type(v) is float:
            if p.low is not None and v < p.low:
                raise CharliEvaluationError(f"argument {i + 1} of `{kind.name}` ({p.name}) must be at least "
                                            f"{p.low:g}, not {v:g}")
            if p.high is not None and v > p.high:
                raise CharliEvaluationError(f"argument {i + 1} of `{kind.name}` ({p.name}) must be at most "
                                            f"{p.high:g}, not {v:g}")
    return args


def snapshot(values: dict) -> dict[str, float | list[float]]:
    """A capture of channel values: floats, and lists of floats for indexed channels (owned copies).

    A value that is not finite is refused (DESIGN.md §8): it would reach the realisation."""
    out: dict[str, float | list[float]] = {}
    for k, v in values.items():
        if isinstance(v, np.ndarray):
            a = v.astype(float).ravel()
            if not np.isfinite(a).all():
                bad = int(np.argmin(np.isfinite(a)))
                raise CharliEvaluationError(f"the controller wrote a value that is not finite to `{k}[{bad + 1}]`: "
                                            f"{a[bad]!r} (its numbers overflowed)")
            out[k] = a.tolist()
        elif isinstance(v, (list, tuple)):
            out[k] = [float(x) for x in v]
            if not all(map(math.isfinite, out[k])):
                raise CharliEvaluationError(f"the controller wrote a value that is not finite to `{k}`")
        else:
            out[k] = float(v)
            if not math.isfinite(out[k]):
                raise CharliEvaluationError(f"the controller wrote a value that is not finite to `{k}`: "
                                            f"{out[k]!r} (its numbers overflowed)")
    return out
