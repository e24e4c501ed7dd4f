"""Attachment switching (Ostby; thesis §2.1.1 and §5.4): an object that changes parent at given times.

The cup stands on the table until the hand picks it up at 2 s, then goes
where the hand goes::

    control carry = attachment("table/top", 2, "hand/palm");
    cup rotate(carry.angle, <carry.ax, carry.ay, carry.az>)
        translate(carry.x, carry.y, carry.z);

Mechanism: the controller writes the frame of the object's *holder*. Before
the first switch the holder is the first parent's frame, W₁(t) (the world
matrix of the instance at that path). At a switch time s it records the
offset O = W₂(s)⁻¹ · H(s), where H(s) is the holder frame just then, and from
then on the holder frame is W₂(t) · O. At s the new frame equals the old one
(the object's world position is continuous, up to rounding), and afterwards
the object keeps its place relative to the new parent. A switch is an event
notice of its own at exactly s, between frames if s is not a frame time; it
runs before the frame notice of the same instant. Up to three switches.

Channels: the translation `x, y, z` and the rotation as an angle in degrees
about the unit axis `ax, ay, az` (for `rotate(angle, <axis>)`, applied before
the translation), and `holder`, the number (from 1) of the parent holding it.
Parents are taken as rigid: a scale in a parent's frame is not carried (its
rotation is the nearest rotation to the parent's matrix).
"""

from __future__ import annotations

import math

import numpy as np

from ...errors import CharliEvaluationError
from ...types.base import Param
from ..controller import Controller

_NEVER = -1.0
SWITCH_PRIORITY = -10
"""Switch notices run before the controller's update and the frame notice at the same time."""


class Attachment(Controller):
    """Attachment switching: an object that changes parent at given times, without a jump (Ostby).

    attachment(parent, at, parent2, at2, parent3, at3, parent4): the instance
    path of the first parent, the time of the switch to the second, and so
    on for up to three switches. Channels: the holder frame's translation
    `x, y, z` and rotation as an angle in degrees about the axis `ax, ay, az`
    (for `rotate(angle, <axis>) translate(x, y, z)`), and `holder`, the
    number (from 1) of the parent holding it.
    """

    name = "attachment"
    thesis = "§2.1.1"
    example = """\
control carry = attachment("table", 1, "hand");
def table cube(1) scale(2, 0.1, 1); end;
def hand sphere(0.1); end;
table translatex({ 0 at 0 sec linear 1 at 2 sec });
hand translate(-1, { 1 at 0 sec ease 2 at 2 sec }, 0);
cube(0.2) rotate(carry.angle, <carry.ax, carry.ay, carry.az>) translate(carry.x, carry.y + 0.15, carry.z);
"""
    params = (Param("parent", "string"), Param("at", unit="seconds"), Param("parent2", "string"),
              Param("at2", default=_NEVER, unit="seconds"), Param("parent3", "string", ""),
              Param("at3", default=_NEVER, unit="seconds"), Param("parent4", "string", ""))
    channels = {"x": False, "y": False, "z": False, "angle": False, "ax": False, "ay": False, "az": False,
                "holder": False}

    def __init__(self, declared: str) -> None:
        super().__init__(declared)
        self.matrix = np.eye(4)
        self.holder = 0
        self.offset = np.eye(4)
        self.parents: list[str] = []
        self.switches: list[float] = []

    def start(self, ctx) -> None:
        self.ctx = ctx
        p1, t1, p2, t2, p3, t3, p4 = ctx.args()
        parents, times = [p1, p2], [t1]
        for t, p in ((t2, p3), (t3, p4)):
            if t == _NEVER:
                break
            if not p:
                raise CharliEvaluationError(f"`attachment` switches again at {t:g} s but names no parent "
                                            "to switch to")
            parents.append(p)
            times.append(t)
        for a, b in zip(times, times[1:]):
            if not b > a:
                raise CharliEvaluationError(f"`attachment` switches must come in order of time: {b:g} s "
                                            f"comes after {a:g} s")
        if times[0] < ctx.time:
            raise CharliEvaluationError(f"`attachment` cannot switch at {times[0]:g} s, before it starts")
        self.parents, self.switches = parents, times
        for k, t in enumerate(times):
            ctx.schedule(t, lambda k=k: self.switch(k + 1), SWITCH_PRIORITY, label=f"switch to {parents[k + 1]}")
        self.update()
        ctx.every(ctx.frame_dt, self.update, label="attachment")

    def holder_frame(self) -> np.ndarray:
        """The holder's frame now: the current parent's world matrix times the offset taken at the switch."""
        return self.ctx.world_matrix(self.parents[self.holder]) @ self.offset

    def switch(self, k: int) -> None:
        frame = self.holder_frame()
        self.offset = np.linalg.inv(self.ctx.world_matrix(self.parents[k])) @ frame
        self.holder = k
        self.matrix = self.holder_frame()

    def update(self) -> None:
        self.matrix = self.holder_frame()

    def values(self):
        from scipy.spatial.transform import Rotation  # (deferred: loading a script needs no scipy)

        m = self.matrix
        rotvec = Rotation.from_matrix(m[:3, :3]).as_rotvec()
        angle = float(np.linalg.norm(rotvec))
        axis = rotvec / angle if angle > 1e-15 else np.array([0.0, 1.0, 0.0])
        return {"x": m[0, 3], "y": m[1, 3], "z": m[2, 3], "angle": math.degrees(angle),
                "ax": axis[0], "ay": axis[1], "az": axis[2], "holder": float(self.holder + 1)}
