"""Mass–spring chains: the thesis's whip (§3.4.2), held at one end by an animated hand.

In: `SpringParameters` and, each step, a time step and the anchor's world
position (the hand). Out: the chain's point masses — position (n, 3) and
velocity (n, 3) — mass 0 pinned to the anchor, and `energy()`.

The chain: `count` equal point masses laid out straight along `direction`
from the anchor, `length` long in all; a structural spring between neighbours
(stiffness `stiffness`) and, when `bending` > 0, a bending spring between
masses two apart, which resists folding. Each spring has a dashpot along it
(`damping`, force per unit of relative speed); `drag` slows every mass
(force −drag · mass · velocity); gravity pulls every mass.

**Integrator**: velocity Verlet (kick–drift–kick), symplectic for the
undamped chain, so with damping 0 and a still anchor the energy oscillates
about its start instead of drifting; damping and drag act through the
half-step velocity. The anchored mass moves with the anchor, its velocity the
anchor's displacement over the step.

**Stability bound**: for one linear mode of angular frequency ω and damping
rate γ the scheme is stable iff dt < (√(γ² + 4ω²) − γ) / ω² (2/ω undamped;
checked against the eigenvalues of the step's matrix). For the chain, ω² ≤
4 (stiffness + bending) / mass and γ ≤ 4 · damping · (1 or 2 with bending) / mass + drag
(Gershgorin's bound on the stiffness and damping matrices of a stretched
chain); `max_stable_dt()` is the bound at those maxima. `step` refuses a
longer dt; `substeps_for(frame_dt)` gives steps no longer than `SAFETY` (an
eighth) of it, so the fastest mode turns by at most a quarter radian a step:
the margin covers the nonlinearity of large stretches, and accuracy needs it
(the default 20-mass chain released horizontal, 10 s at 24 frames/s: the
energy's largest excursion is 0.17 % of the energy the fall releases at an
eighth, 0.58 % at a quarter, 2.3 % at a half).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike

from ._common import check_state, copy_state, fail, integer, real, time_step, vector

__all__ = ["SpringParameters", "SpringState", "SpringChain", "SAFETY"]

_OWNER = "springs"

SAFETY = 0.125   # substeps are at most this fraction of the stability bound (see above)


@dataclass(frozen=True, slots=True)
class SpringParameters:
    """A chain of point masses joined by springs: sizes, stiffnesses, losses and gravity."""

    count: int = 20                      # point masses, the anchored one included
    length: float = 2.0                  # rest length of the whole chain
    mass: float = 0.02                   # of each point mass
    stiffness: float = 200.0             # structural springs, force per unit of stretch
    bending: float = 0.0                 # springs between masses two apart; 0 for none
    damping: float = 0.0                 # dashpot of every spring, force per unit of relative speed
    drag: float = 0.0                    # per second, on every mass's velocity
    gravity: tuple[float, float, float] = (0.0, -9.81, 0.0)
    direction: tuple[float, float, float] = (1.0, 0.0, 0.0)   # of the chain's rest layout from the anchor
    anchor: tuple[float, float, float] = (0.0, 0.0, 0.0)      # where reset() puts the anchor

    def __post_init__(self) -> None:
        put = object.__setattr__
        put(self, "count", integer(_OWNER, "count", self.count, minimum=2, maximum=100_000))
        for name in ("length", "mass", "stiffness"):
            put(self, name, real(_OWNER, name, getattr(self, name), minimum=0.0, strict=True))
        for name in ("bending", "damping", "drag"):
            put(self, name, real(_OWNER, name, getattr(self, name), minimum=0.0))
        put(self, "gravity", vector(_OWNER, "gravity", self.gravity))
        put(self, "direction", vector(_OWNER, "direction", self.direction, nonzero=True))
        put(self, "anchor", vector(_OWNER, "anchor", self.anchor))
        omega2 = 4.0 * (self.stiffness + self.bending) / self.mass
        gamma = 4.0 * self.damping * (2.0 if self.bending > 0 else 1.0) / self.mass + self.drag
        bound = 4.0 / (math.hypot(gamma, 2.0 * math.sqrt(omega2)) + gamma) if math.isfinite(omega2 + gamma) else 0.0
        if not bound >= MIN_STABLE_DT:
            raise fail(_OWNER, f"stiffness, bending, damping and drag this large for a mass of {self.mass:g} "
                               f"need steps shorter than {MIN_STABLE_DT:g} s to stay stable: make them smaller "
                               "or the masses heavier")


MIN_STABLE_DT = 1e-9
"""The shortest stability bound accepted: a chain stiffer than this would need a billion steps a second."""


@dataclass(slots=True)
class SpringState:
    """The chain's mutable state: positions, velocities, and the accelerations of the last step."""

    position: np.ndarray       # (n, 3)
    velocity: np.ndarray       # (n, 3)
    acceleration: np.ndarray   # (n, 3), at the positions and half-step velocities of the last step
    time: float = 0.0


class SpringChain:
    """A mass–spring chain stepped by velocity Verlet, its first mass following an anchor."""

    def __init__(self, params: SpringParameters | None = None) -> None:
        self.params = params if params is not None else SpringParameters()
        p = self.params
        self.rest = p.length / (p.count - 1)
        self._gravity = np.array(p.gravity)
        self.reset()

    # -- state ---------------------------------------------------------------------------------

    def reset(self) -> None:
        """The chain straight along `direction` from `anchor`, at rest."""
        p = self.params
        direction = np.array(p.direction) / np.linalg.norm(p.direction)
        position = np.array(p.anchor) + np.outer(np.arange(p.count) * self.rest, direction)
        velocity = np.zeros_like(position)
        self._s = SpringState(position, velocity, self._acceleration(position, velocity))

    def state(self) -> SpringState:
        """A snapshot (copied arrays) that `set_state` restores."""
        return copy_state(self._s)

    def set_state(self, state: SpringState) -> None:
        check_state(_OWNER, state, self._s)
        self._s = copy_state(state)

    @property
    def position(self) -> np.ndarray:
        """(n, 3) live positions; mass 0 is the anchor."""
        return self._s.position

    @property
    def velocity(self) -> np.ndarray:
        return self._s.velocity

    @property
    def time(self) -> float:
        return self._s.time

    # -- stability -----------------------------------------------------------------------------

    def max_stable_dt(self) -> float:
        """The longest stable step: (√(γ² + 4ω²) − γ) / ω² at the chain's largest ω and γ."""
        p = self.params
        omega2 = 4.0 * (p.stiffness + p.bending) / p.mass
        gamma = 4.0 * p.damping * (2.0 if p.bending > 0 else 1.0) / p.mass + p.drag
        return 4.0 / (math.hypot(gamma, 2.0 * math.sqrt(omega2)) + gamma)   # the same, without cancellation

    def substeps_for(self, frame_dt: float) -> int:
        """How many equal steps to cut frame_dt into so each is at most SAFETY of the bound."""
        frame_dt = time_step(_OWNER, frame_dt)
        return max(1, math.ceil(frame_dt / (SAFETY * self.max_stable_dt()) - 1e-9))

    # -- stepping ------------------------------------------------------------------------------

    def step(self, dt: float, anchor_position: ArrayLike) -> None:
        """One velocity Verlet step of dt seconds, ending with mass 0 at anchor_position."""
        dt = time_step(_OWNER, dt)
        bound = self.max_stable_dt()
        if dt > bound:
            raise fail(_OWNER, f"a step of {dt:g} s is longer than the stable bound {bound:.3g} s; "
                               f"cut it into substeps_for(dt) = {math.ceil(dt / (SAFETY * bound))} steps")
        anchor = np.asarray(vector(_OWNER, "anchor_position", anchor_position))
        s = self._s
        anchor_velocity = (anchor - s.position[0]) / dt
        half = s.velocity + 0.5 * dt * s.acceleration
        half[0] = anchor_velocity
        s.position += dt * half
        s.position[0] = anchor
        s.acceleration = self._acceleration(s.position, half)
        s.velocity = half + 0.5 * dt * s.acceleration
        s.velocity[0] = anchor_velocity
        s.time += dt

    def advance(self, frame_dt: float, anchor_position: ArrayLike) -> int:
        """frame_dt in substeps_for(frame_dt) steps, the anchor moved linearly to anchor_position."""
        n = self.substeps_for(frame_dt)
        start = self._s.position[0].copy()
        end = np.asarray(vector(_OWNER, "anchor_position", anchor_position))
        for i in range(1, n + 1):
            self.step(frame_dt / n, start + (end - start) * (i / n))
        return n

    # -- forces and energy ---------------------------------------------------------------------

    def _springs(self, x: np.ndarray, v: np.ndarray, gap: int, k: float, rest: float) -> np.ndarray:
        """Forces (n - gap, 3) on the first mass of each pair (i, i + gap); the second gets minus it."""
        d = x[gap:] - x[:-gap]
        span = np.linalg.norm(d, axis=1)
        u = d / np.maximum(span, 1e-12)[:, None]
        tension = k * (span - rest)
        if self.params.damping:
            tension += self.params.damping * np.einsum("ij,ij->i", v[gap:] - v[:-gap], u)
        return u * tension[:, None]

    def _acceleration(self, x: np.ndarray, v: np.ndarray) -> np.ndarray:
        p = self.params
        force = np.zeros_like(x)
        f = self._springs(x, v, 1, p.stiffness, self.rest)
        force[:-1] += f
        force[1:] -= f
        if p.bending > 0 and p.count > 2:
            f = self._springs(x, v, 2, p.bending, 2.0 * self.rest)
            force[:-2] += f
            force[2:] -= f
        acceleration = force / p.mass + self._gravity
        if p.drag:
            acceleration -= p.drag * v
        acceleration[0] = 0.0
        return acceleration

    def energy(self) -> float:
        """Kinetic + spring + gravitational energy (gravitational zero at the origin), in joules."""
        p, x, v = self.params, self._s.position, self._s.velocity
        kinetic = 0.5 * p.mass * float(np.sum(v * v))
        stretch = np.linalg.norm(x[1:] - x[:-1], axis=1) - self.rest
        spring = 0.5 * p.stiffness * float(stretch @ stretch)
        if p.bending > 0 and p.count > 2:
            bend = np.linalg.norm(x[2:] - x[:-2], axis=1) - 2.0 * self.rest
            spring += 0.5 * p.bending * float(bend @ bend)
        gravitational = -p.mass * float(np.sum(x @ self._gravity))
        return kinetic + spring + gravitational
