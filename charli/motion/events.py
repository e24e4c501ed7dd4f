"""The event list (thesis §3.4.2 "Synchronising Motion Control"): event notices ordered by time.

As in discrete-event simulation (Birtwistle 1979), the list holds *event
notices* — a time, a priority and an action — and is stepped in order of
time, then priority (lower first), then the order they were scheduled. The
time of the notice being processed is the current animation time. The kernel
places one frame notice per frame; controllers place their own, also between
frames (sub-frame integration steps, a switch of parent at 2.25 s).

A notice for a time earlier than the current one is refused with a
`CharliEvaluationError`: the past has been shown already.
"""

from __future__ import annotations

import heapq
import math
from dataclasses import dataclass, field
from typing import Any, Callable

from ..errors import CharliEvaluationError

CONTROLLER = 0
"""Default priority of a controller's notices: before the frame notice of the same instant."""

FRAME = 100
"""Priority of the kernel's frame notices: a frame is realised after every controller step at its time."""


@dataclass(order=True, slots=True)
class EventNotice:
    """One notice: run `action()` at `time`; ties broken by `priority`, then by `seq` (scheduling order)."""

    time: float
    priority: int
    seq: int
    action: Callable[[], Any] = field(compare=False)
    owner: Any = field(default=None, compare=False)   # the controller that scheduled it, or None
    label: str = field(default="", compare=False)


class EventList:
    """A priority queue of event notices and the current animation time."""

    def __init__(self, start: float = 0.0) -> None:
        self.now = float(start)
        self._heap: list[EventNotice] = []
        self._seq = 0
        self.processed = 0

    def __len__(self) -> int:
        return len(self._heap)

    def schedule(self, time: float, action: Callable[[], Any], priority: int = CONTROLLER, *,
                 owner: Any = None, label: str = "") -> EventNotice:
        """Place a notice; a time earlier than the current one, or not finite, is refused."""
        time = float(time)
        if not math.isfinite(time):
            raise CharliEvaluationError(f"an event notice needs a finite time, not {time!r}")
        if time < self.now - 1e-12:
            what = f" ({label})" if label else ""
            raise CharliEvaluationError(f"an event notice{what} for {time:g} s is earlier than the current "
                                        f"time, {self.now:g} s: the event list only goes forward")
        self._seq += 1
        notice = EventNotice(max(time, self.now), int(priority), self._seq, action, owner, label)
        heapq.heappush(self._heap, notice)
        return notice

    def peek(self) -> EventNotice | None:
        return self._heap[0] if self._heap else None

    def step(self) -> EventNotice | None:
        """Process the next notice: the current time becomes its time, then its action runs."""
        if not self._heap:
            return None
        notice = heapq.heappop(self._heap)
        self.now = notice.time
        self.processed += 1
        notice.action()
        return notice

    def run_until(self, time: float, priority: int = FRAME) -> int:
        """Process every notice up to `time` (those at `time` with a priority up to `priority`)."""
        n = 0
        heap = self._heap
        while heap and (heap[0].time < time or (heap[0].time == time and heap[0].priority <= priority)):
            self.step()
            n += 1
        return n

    def cancel(self, owner: Any) -> None:
        """Drop every notice an owner scheduled (a controller being reset)."""
        self._heap = [n for n in self._heap if n.owner is not owner]
        heapq.heapify(self._heap)
