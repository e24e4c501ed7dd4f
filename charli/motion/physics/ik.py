"""Inverse kinematics by cyclic coordinate descent (CCD): the joint angles that put a chain's end on a target.

In: `IKParameters` (segment lengths, each joint's axis and limits) and a
target point, with the world matrix of the chain's root. Out: one angle per
joint, in degrees, relative to its parent — the arguments of a chain of
`rotatez(...)` (or `rotate(angle, <axis>)`) statements — and the joints'
positions.

**The chain's convention**: joint i sits at the end of segment i − 1 (joint 0
at the root); it rotates about its `axes[i]`, given in its parent's frame
(counter-clockwise looking down the axis, DESIGN §2), by `angle[i]`; segment
i then runs `lengths[i]` along the rotated local +X. So the frame of segment
i is base · R(axes[0], a0) · T(L0, 0, 0) · R(axes[1], a1) · … · R(axes[i], ai)
and a script draws the chain as written, e.g. with every axis Z::

    rotatez(a0); segment(L0); translatex(L0);
    rotatez(a1); segment(L1); translatex(L1);
    rotatez(a2); segment(L2);

With all angles 0 the chain lies straight along the root's +X.

**Why CCD** (Wang and Chen 1991) rather than FABRIK: CCD moves one joint at a
time about its own axis, so hinge axes in 3D and per-joint angle limits are a
clamp of that joint's angle, and the answer is the angles themselves; FABRIK
moves positions and has to turn them back into angles and enforce limits
afterwards. A sweep visits the joints from the end to the root, turning each
so that the end effector lies as near the target as that joint can bring it
(in the plane normal to the joint's axis), then clamps it to its limits.
CCD alone converges linearly and crawls where joints must move together (on
random reachable targets, up to 500 sweeps, and 1 to 8 in 200 missed by more
than 1e-4), so
each sweep is followed by one Levenberg–Marquardt step on all the joints,
kept only when it brings the end nearer; with it the same targets take at
most 20 sweeps, about a millisecond. Sweeps repeat until the end is within
`tolerance` of the target, a sweep no longer brings it nearer (an unreachable
target: the chain then lies straight towards it, as far as the limits
allow), or `max_sweeps` have run; `state().error` says how near it got. Like
any local method it can stop in a local minimum (seen for chains with a roll
joint started straight); a warm start from a nearby pose makes it unlikely.

**Warm start**: each `solve` starts from the previous solution (the state), so
a target that moves a little moves the joints a little and an elbow does not
flip from one side to the other between frames.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike

from ._common import check_state, copy_state, fail, integer, real, vector

__all__ = ["IKParameters", "IKState", "IKChain"]

_OWNER = "ik"


@dataclass(frozen=True, slots=True)
class IKParameters:
    """A joint chain: segment lengths, joint axes (parent frame) and angle limits in degrees."""

    lengths: tuple[float, ...]
    axes: tuple[tuple[float, float, float], ...] | None = None   # None: every joint about Z (a planar arm)
    minimum: tuple[float, ...] | None = None                      # None: no lower limits
    maximum: tuple[float, ...] | None = None                      # None: no upper limits
    rest: tuple[float, ...] | None = None                         # angles after reset(); None: all 0
    tolerance: float = 1e-6                                       # distance from the target that counts as reached
    max_sweeps: int = 500

    def __post_init__(self) -> None:
        put = object.__setattr__
        if isinstance(self.lengths, (str, bytes)) or not hasattr(self.lengths, "__len__") or not self.lengths:
            raise fail(_OWNER, f"`lengths` must be a non-empty list of segment lengths, not {self.lengths!r}")
        lengths = tuple(real(_OWNER, f"lengths[{i + 1}]", v, minimum=0.0, strict=True)
                        for i, v in enumerate(self.lengths))
        n = len(lengths)
        put(self, "lengths", lengths)
        axes = self.axes if self.axes is not None else [(0.0, 0.0, 1.0)] * n
        if isinstance(axes, (str, bytes)) or not hasattr(axes, "__len__") or len(axes) != n:
            raise fail(_OWNER, f"`axes` must give one axis for each of the {n} joints, not {axes!r}")
        put(self, "axes", tuple(vector(_OWNER, f"axes[{i + 1}]", a, nonzero=True) for i, a in enumerate(axes)))
        low = self._angles("minimum", self.minimum, -math.inf)
        high = self._angles("maximum", self.maximum, math.inf)
        for i, (lo, hi) in enumerate(zip(low, high)):
            if lo > hi:
                raise fail(_OWNER, f"joint {i + 1}: `minimum` {lo:g} is greater than `maximum` {hi:g}")
        put(self, "minimum", low)
        put(self, "maximum", high)
        rest = self._angles("rest", self.rest, 0.0)
        for i, (r, lo, hi) in enumerate(zip(rest, low, high)):
            if not lo <= r <= hi:
                raise fail(_OWNER, f"joint {i + 1}: the rest angle {r:g} lies outside its limits [{lo:g}, {hi:g}]")
        put(self, "rest", rest)
        put(self, "tolerance", real(_OWNER, "tolerance", self.tolerance, minimum=0.0, strict=True))
        put(self, "max_sweeps", integer(_OWNER, "max_sweeps", self.max_sweeps, minimum=1, maximum=1_000_000))

    def _angles(self, name: str, values, default: float) -> tuple[float, ...]:
        n = len(self.lengths)
        if values is None:
            return (default,) * n
        if isinstance(values, (str, bytes)) or not hasattr(values, "__len__") or len(values) != n:
            raise fail(_OWNER, f"`{name}` must give one angle for each of the {n} joints, not {values!r}")
        return tuple(real(_OWNER, f"{name}[{i + 1}]", v, minimum=-360.0, maximum=360.0)
                     for i, v in enumerate(values))


@dataclass(slots=True)
class IKState:
    """The chain's pose: its joint angles (degrees), and how the last solve ended."""

    angles: np.ndarray       # (n,)
    error: float = 0.0       # distance from the end effector to the last target
    sweeps: int = 0          # sweeps the last solve ran


def _rotation(axis: np.ndarray, radians: float) -> np.ndarray:
    """The 3×3 rotation by `radians` about the unit `axis` (Rodrigues)."""
    x, y, z = axis
    c, s = math.cos(radians), math.sin(radians)
    t = 1.0 - c
    return np.array([[t * x * x + c, t * x * y - s * z, t * x * z + s * y],
                     [t * x * y + s * z, t * y * y + c, t * y * z - s * x],
                     [t * x * z - s * y, t * y * z + s * x, t * z * z + c]])


class IKChain:
    """A joint chain posed by CCD; `solve(target)` updates and returns its angles."""

    def __init__(self, params: IKParameters) -> None:
        if not isinstance(params, IKParameters):
            raise fail(_OWNER, f"IKChain needs IKParameters, not {type(params).__name__}")
        self.params = params
        self._axes = [np.array(a) / np.linalg.norm(a) for a in params.axes]
        self._low = np.radians(params.minimum)
        self._high = np.radians(params.maximum)
        self._limited = np.isfinite(self._low) | np.isfinite(self._high)
        self.reach = float(sum(params.lengths))
        self.reset()

    # -- state ---------------------------------------------------------------------------------

    def reset(self) -> None:
        """The rest pose."""
        self._s = IKState(np.array(self.params.rest, dtype=float))

    def state(self) -> IKState:
        return copy_state(self._s)

    def set_state(self, state: IKState) -> None:
        check_state(_OWNER, state, self._s)
        if not np.all(np.isfinite(state.angles)):
            raise fail(_OWNER, "set_state: the angles must be finite")
        self._s = copy_state(state)

    @property
    def angles(self) -> np.ndarray:
        """The joint angles in degrees (a copy)."""
        return self._s.angles.copy()

    # -- kinematics ----------------------------------------------------------------------------

    def _forward(self, radians: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Joint positions (n + 1, 3; the last is the end effector) and world joint axes (n, 3), root frame."""
        n = len(radians)
        positions = np.zeros((n + 1, 3))
        axes = np.zeros((n, 3))
        frame = np.eye(3)
        for i, (axis, length) in enumerate(zip(self._axes, self.params.lengths)):
            axes[i] = frame @ axis
            frame = frame @ _rotation(axis, radians[i])
            positions[i + 1] = positions[i] + frame[:, 0] * length
        return positions, axes

    def positions(self, base: ArrayLike | None = None) -> np.ndarray:
        """(n + 1, 3) world positions of the joints and, last, of the end effector, for the current angles."""
        matrix = self._base(base)
        local, _ = self._forward(np.radians(self._s.angles))
        return local @ matrix[:3, :3].T + matrix[:3, 3]

    @staticmethod
    def _base(base) -> np.ndarray:
        if base is None:
            return np.eye(4)
        try:
            matrix = np.array(base, dtype=float)
        except (TypeError, ValueError):
            raise fail(_OWNER, f"`base` must be a 4×4 matrix, not {base!r}") from None
        if matrix.shape != (4, 4) or not np.all(np.isfinite(matrix)):
            raise fail(_OWNER, f"`base` must be a finite 4×4 matrix, not shape {matrix.shape}")
        if abs(np.linalg.det(matrix[:3, :3])) < 1e-12:
            raise fail(_OWNER, "`base` must be invertible (it scales a direction to nothing)")
        return matrix

    # -- solving -------------------------------------------------------------------------------

    def solve(self, target: ArrayLike, base: ArrayLike | None = None) -> np.ndarray:
        """The angles (degrees) putting the end effector on `target` (world), starting from the current pose."""
        target = np.asarray(vector(_OWNER, "target", target))
        matrix = self._base(base)
        goal = np.linalg.solve(matrix[:3, :3], target - matrix[:3, 3])    # into the root's frame
        p = self.params
        radians = np.radians(self._s.angles)
        positions, axes = self._forward(radians)
        error = float(np.linalg.norm(positions[-1] - goal))
        damping = 0.1 * self.reach / len(radians)
        sweeps = 0
        while error > p.tolerance and sweeps < p.max_sweeps:
            sweeps += 1
            end = positions[-1].copy()
            for i in range(len(radians) - 1, -1, -1):
                end = self._turn(i, radians, positions[i], axes[i], end, goal)
            positions, axes = self._forward(radians)
            reached = float(np.linalg.norm(positions[-1] - goal))
            if reached > p.tolerance:
                radians, positions, axes, reached, damping = self._polish(radians, positions, axes, reached,
                                                                         goal, damping)
            stalled = reached > error - 1e-12 * self.reach
            error = reached
            if stalled:
                break
        self._s.angles = np.degrees(radians)
        self._s.error, self._s.sweeps = error, sweeps
        return self._s.angles.copy()

    def _polish(self, radians: np.ndarray, positions: np.ndarray, axes: np.ndarray, error: float,
                goal: np.ndarray, damping: float):
        """One Levenberg–Marquardt step on all the joints at once, kept only if it brings the end nearer.

        CCD converges linearly and crawls where the joints must move together;
        this damped least-squares step (Jacobian column i = axis_i × (end − joint_i))
        converges quadratically near the target. Joints at a limit that the step
        would push past it are held, and the damping adapts: halved after a step
        that helps, quadrupled after one that does not.
        """
        end = positions[-1]
        jacobian = np.cross(axes, end - positions[:-1]).T          # (3, n)
        residual = goal - end
        free = np.ones(len(radians), dtype=bool)
        for _ in range(2):
            j = jacobian * free
            step = j.T @ np.linalg.solve(j @ j.T + damping * damping * np.eye(3), residual)
            trial = np.clip(radians + step, self._low, self._high)
            pinned = (trial != radians + step) & free
            if not pinned.any():
                break
            free &= ~pinned
        trial = np.where(self._limited, trial, np.remainder(trial + math.pi, 2.0 * math.pi) - math.pi)
        moved, moved_axes = self._forward(trial)
        reached = float(np.linalg.norm(moved[-1] - goal))
        if reached < error:
            return trial, moved, moved_axes, reached, max(damping * 0.5, 1e-9 * self.reach)
        return radians, positions, axes, error, min(damping * 4.0, self.reach)

    def _turn(self, i: int, radians: np.ndarray, joint: np.ndarray, axis: np.ndarray, end: np.ndarray,
              goal: np.ndarray) -> np.ndarray:
        """Turn joint i (clamped) to bring `end` nearest `goal`; the end effector's new position."""
        to_end, to_goal = end - joint, goal - joint
        to_end = to_end - (to_end @ axis) * axis          # both in the plane the joint turns in
        to_goal = to_goal - (to_goal @ axis) * axis
        if to_end @ to_end < 1e-24 or to_goal @ to_goal < 1e-24:
            return end                                    # the end or the goal lies on this joint's axis
        turn = math.atan2(float(np.cross(to_end, to_goal) @ axis), float(to_end @ to_goal))
        wanted = radians[i] + turn
        if self._limited[i]:
            wanted = min(max(wanted, self._low[i]), self._high[i])
        else:
            wanted = math.remainder(wanted, 2.0 * math.pi)   # free joints stay within (-180, 180]
        applied = wanted - radians[i]
        radians[i] = wanted
        return joint + _rotation(axis, applied) @ (end - joint)
