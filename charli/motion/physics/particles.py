"""Particle systems (Reeves 1983): sparks born at an emitter, flying, fading and dying.

In: `ParticleParameters` and, each step, a time step and the emitter's world
position and velocity. Out: a fixed pool of `capacity` slots held as arrays —
position (N, 3), velocity (N, 3), age (N,), lifetime (N,), alive (N,) bool,
colour (N, 3), opacity (N,), size (N,) — where only the `alive` slots mean
anything; a dead slot is recycled by the next particle born.

Reeves's stochastic sampling: every initial value is `mean + U(-1, 1) · variance`
with U uniform, drawn independently per particle (lifetime, speed, colour,
opacity, size) — or, for the emission rate, per step. Choices made here:

- **Emission rate**: Reeves's form, `rate + U(-1, 1) · rate_variance` particles
  per second (clipped at 0), drawn once a step; the step emits
  `floor(carry + rate · dt)` and carries the fraction to the next step, so the
  expected count over a stretch of time is `rate · T` whatever the step length
  (a Poisson process would also be step-independent but has no variance to set).
- **Birth times** are spread uniformly inside the step, so an emitter moving
  during the step leaves a stream, not clumps: a particle born a time `a` before
  the end of the step starts at `emitter_position - emitter_velocity · a` (plus
  its place on a spherical emitter of `emitter_radius`) and has flown for `a`.
- **Direction** is uniform over the spherical cap of half-angle `cone_angle`
  (degrees, Reeves's ejection angle) around `axis`; the initial velocity is
  `speed · direction + inherit · emitter_velocity`.
- **Flight** is integrated exactly for constant gravity and linear drag
  (`dv/dt = gravity - drag · v`), so the trajectory does not depend on the step.
- **Ground** (`ground` = the height of the plane y = ground, Y up; None for no
  ground): a particle below it after a step is reflected above it, its normal
  velocity reversed and scaled by `restitution` and its tangential velocity by
  `1 - friction` (the moment of impact inside the step is not solved for).
- **Ageing**, as Reeves's per-frame rates of change, per second here:
  colour = birth colour + age · colour_rate (clipped to [0, 1]), likewise opacity,
  and size = birth size + age · size_rate (at least 0). A particle dies when its
  age reaches its lifetime or, when opacity_rate < 0, its opacity reaches 0.
- **Full pool**: particles that find no free slot are not born; `dropped` counts them.

Deterministic for a seed: the one random source is a `numpy.random.Generator`
whose state is part of the snapshot that `state()` returns.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np
from numpy.typing import ArrayLike

from ._common import check_state, copy_state, integer, orthonormal_basis, real, time_step, vector

__all__ = ["ParticleParameters", "ParticleState", "ParticleSystem"]

_OWNER = "particles"


@dataclass(frozen=True, slots=True)
class ParticleParameters:
    """A particle system's parameters: means and variances of Reeves's stochastic attributes."""

    capacity: int = 1000
    rate: float = 100.0                  # particles per second, mean
    rate_variance: float = 0.0
    lifetime: float = 1.0                # seconds
    lifetime_variance: float = 0.0
    speed: float = 1.0                   # units per second
    speed_variance: float = 0.0
    axis: tuple[float, float, float] = (0.0, 1.0, 0.0)
    cone_angle: float = 30.0             # degrees, half-angle of the ejection cone
    emitter_radius: float = 0.0          # 0: a point emitter; else births are uniform in this ball
    inherit: float = 1.0                 # fraction of the emitter's velocity a particle starts with
    gravity: tuple[float, float, float] = (0.0, -9.81, 0.0)
    drag: float = 0.0                    # linear drag, per second
    ground: float | None = None          # height of the plane y = ground that particles bounce on
    restitution: float = 0.5
    friction: float = 0.0
    colour: tuple[float, float, float] = (1.0, 1.0, 1.0)
    colour_variance: tuple[float, float, float] = (0.0, 0.0, 0.0)
    colour_rate: tuple[float, float, float] = (0.0, 0.0, 0.0)   # change per second
    opacity: float = 1.0
    opacity_variance: float = 0.0
    opacity_rate: float = 0.0
    size: float = 0.05
    size_variance: float = 0.0
    size_rate: float = 0.0
    seed: int = 0

    def __post_init__(self) -> None:
        put = object.__setattr__
        put(self, "capacity", integer(_OWNER, "capacity", self.capacity, minimum=1, maximum=10_000_000))
        for name in ("rate", "rate_variance", "lifetime_variance", "speed", "speed_variance",
                     "emitter_radius", "drag", "opacity_variance", "size", "size_variance"):
            put(self, name, real(_OWNER, name, getattr(self, name), minimum=0.0))
        put(self, "lifetime", real(_OWNER, "lifetime", self.lifetime, minimum=0.0, strict=True))
        put(self, "cone_angle", real(_OWNER, "cone_angle", self.cone_angle, minimum=0.0, maximum=180.0))
        for name in ("inherit", "opacity_rate", "size_rate"):
            put(self, name, real(_OWNER, name, getattr(self, name)))
        for name in ("restitution", "friction", "opacity"):
            put(self, name, real(_OWNER, name, getattr(self, name), minimum=0.0, maximum=1.0))
        put(self, "axis", vector(_OWNER, "axis", self.axis, nonzero=True))
        put(self, "gravity", vector(_OWNER, "gravity", self.gravity))
        put(self, "colour", vector(_OWNER, "colour", self.colour, minimum=0.0, maximum=1.0))
        put(self, "colour_variance", vector(_OWNER, "colour_variance", self.colour_variance, minimum=0.0))
        put(self, "colour_rate", vector(_OWNER, "colour_rate", self.colour_rate))
        if self.ground is not None:
            put(self, "ground", real(_OWNER, "ground", self.ground))
        put(self, "seed", integer(_OWNER, "seed", self.seed, minimum=0))


@dataclass(slots=True)
class ParticleState:
    """The mutable state of a particle system: the pool's arrays and the emission bookkeeping."""

    position: np.ndarray          # (N, 3)
    velocity: np.ndarray          # (N, 3)
    age: np.ndarray               # (N,) seconds since birth
    lifetime: np.ndarray          # (N,)
    alive: np.ndarray             # (N,) bool
    birth_colour: np.ndarray      # (N, 3)
    birth_opacity: np.ndarray     # (N,)
    birth_size: np.ndarray        # (N,)
    colour: np.ndarray            # (N, 3) current
    opacity: np.ndarray           # (N,) current
    size: np.ndarray              # (N,) current
    time: float = 0.0             # seconds simulated since reset
    carry: float = 0.0            # fraction of a particle owed to the next step
    emitted: int = 0
    dropped: int = 0
    rng: dict = field(default_factory=dict)   # the generator's bit_generator.state

    @classmethod
    def empty(cls, capacity: int) -> "ParticleState":
        n = capacity
        return cls(np.zeros((n, 3)), np.zeros((n, 3)), np.zeros(n), np.ones(n), np.zeros(n, dtype=bool),
                   np.zeros((n, 3)), np.zeros(n), np.zeros(n), np.zeros((n, 3)), np.zeros(n), np.zeros(n))


def _live(name: str) -> property:
    return property(lambda self: getattr(self._s, name),
                    doc=f"The live `{name}` of the pool (copy it to keep it past the next step).")


class ParticleSystem:
    """A pool of particles stepped through time; `step` emits, flies, bounces, ages and kills."""

    def __init__(self, params: ParticleParameters | None = None) -> None:
        self.params = params if params is not None else ParticleParameters()
        p = self.params
        self._basis = orthonormal_basis(np.array(p.axis))
        self._cos_cone = math.cos(math.radians(p.cone_angle))
        self._gravity = np.array(p.gravity)
        self._rates = (np.array(p.colour_rate), p.opacity_rate, p.size_rate)
        self.reset()

    # -- state ---------------------------------------------------------------------------------

    def reset(self) -> None:
        """Every slot dead, time 0, the random generator back at its seed."""
        self._rng = np.random.default_rng(self.params.seed)
        self._s = ParticleState.empty(self.params.capacity)

    def state(self) -> ParticleState:
        """A snapshot (copied arrays and generator state) that `set_state` restores."""
        self._s.rng = self._rng.bit_generator.state
        return copy_state(self._s)

    def set_state(self, state: ParticleState) -> None:
        check_state(_OWNER, state, self._s)
        self._s = copy_state(state)
        self._rng = np.random.default_rng(self.params.seed)
        if state.rng:
            self._rng.bit_generator.state = state.rng

    position = _live("position")
    velocity = _live("velocity")
    age = _live("age")
    lifetime = _live("lifetime")
    alive = _live("alive")
    colour = _live("colour")
    opacity = _live("opacity")
    size = _live("size")
    time = _live("time")

    @property
    def count(self) -> int:
        """The number of particles alive."""
        return int(np.count_nonzero(self._s.alive))

    # -- stepping ------------------------------------------------------------------------------

    def step(self, dt: float, emitter_position: ArrayLike = (0.0, 0.0, 0.0),
             emitter_velocity: ArrayLike = (0.0, 0.0, 0.0)) -> None:
        """Advance by dt seconds: the living fly for dt, and new particles are born during it."""
        dt = time_step(_OWNER, dt)
        where = np.asarray(vector(_OWNER, "emitter_position", emitter_position))
        moving = np.asarray(vector(_OWNER, "emitter_velocity", emitter_velocity))
        p, s = self.params, self._s
        rate = max(0.0, p.rate + self._rng.uniform(-1.0, 1.0) * p.rate_variance)
        owed = s.carry + rate * dt
        count = int(owed)
        s.carry = owed - count
        flying = s.alive.copy()
        born = self._emit(count, where, moving, dt)
        s.age[flying] += dt
        flight = np.where(flying, dt, 0.0)
        flight[born] = s.age[born]
        self._fly(flight)
        self._age()
        s.time += dt

    def burst(self, count: int, emitter_position: ArrayLike = (0.0, 0.0, 0.0),
              emitter_velocity: ArrayLike = (0.0, 0.0, 0.0)) -> None:
        """Emit `count` particles at once, all at the present instant (a firework's explosion)."""
        count = integer(_OWNER, "count", count)
        where = np.asarray(vector(_OWNER, "emitter_position", emitter_position))
        moving = np.asarray(vector(_OWNER, "emitter_velocity", emitter_velocity))
        self._emit(count, where, moving, 0.0)
        self._age()

    def _emit(self, count: int, where: np.ndarray, moving: np.ndarray, dt: float) -> np.ndarray:
        """Fill free slots with `count` new particles born during the last dt; their slot indices."""
        p, s, rng = self.params, self._s, self._rng
        if count <= 0:
            return np.empty(0, dtype=np.intp)
        free = np.flatnonzero(~s.alive)
        if len(free) < count:
            s.dropped += count - len(free)
        slots = free[:count]
        n = len(slots)
        s.emitted += n
        if n == 0:
            return slots
        u, v, w = self._basis
        cos_t = rng.uniform(self._cos_cone, 1.0, n)     # uniform over the cap's area
        sin_t = np.sqrt(np.maximum(0.0, 1.0 - cos_t * cos_t))
        phi = rng.uniform(0.0, 2.0 * math.pi, n)
        direction = (np.outer(sin_t * np.cos(phi), u) + np.outer(sin_t * np.sin(phi), v)
                     + np.outer(cos_t, w))
        speed = np.maximum(0.0, p.speed + rng.uniform(-1.0, 1.0, n) * p.speed_variance)
        age = rng.uniform(0.0, dt, n) if dt > 0 else np.zeros(n)
        start = where - np.outer(age, moving)
        if p.emitter_radius > 0:
            ball = rng.normal(size=(n, 3))
            ball /= np.linalg.norm(ball, axis=1, keepdims=True)
            start += ball * (p.emitter_radius * rng.uniform(0.0, 1.0, n) ** (1.0 / 3.0))[:, None]
        s.position[slots] = start
        s.velocity[slots] = direction * speed[:, None] + p.inherit * moving
        s.age[slots] = age
        s.lifetime[slots] = np.maximum(1e-9, p.lifetime + rng.uniform(-1.0, 1.0, n) * p.lifetime_variance)
        s.birth_colour[slots] = np.clip(
            np.array(p.colour) + rng.uniform(-1.0, 1.0, (n, 3)) * np.array(p.colour_variance), 0.0, 1.0)
        s.birth_opacity[slots] = np.clip(p.opacity + rng.uniform(-1.0, 1.0, n) * p.opacity_variance, 0.0, 1.0)
        s.birth_size[slots] = np.maximum(0.0, p.size + rng.uniform(-1.0, 1.0, n) * p.size_variance)
        s.alive[slots] = True
        return slots

    def _fly(self, h: np.ndarray) -> None:
        """Move every particle by its own flight time h (0 for the dead): exact under gravity and drag."""
        p, s, g = self.params, self._s, self._gravity
        h = h[:, None]
        if p.drag > 0:
            k = p.drag
            decay = np.exp(-k * h)
            terminal = g / k
            s.position += terminal * h + (s.velocity - terminal) * ((1.0 - decay) / k)
            s.velocity[:] = terminal + (s.velocity - terminal) * decay
        else:
            s.position += s.velocity * h + 0.5 * g * (h * h)
            s.velocity += g * h
        if p.ground is not None:
            below = s.alive & (s.position[:, 1] < p.ground)
            if below.any():
                s.position[below, 1] = p.ground + p.restitution * (p.ground - s.position[below, 1])
                s.velocity[below, 1] = -p.restitution * s.velocity[below, 1]
                s.velocity[below, 0] *= 1.0 - p.friction
                s.velocity[below, 2] *= 1.0 - p.friction

    def _age(self) -> None:
        """Colour, opacity and size from the birth values and age; the old and the faded die."""
        s = self._s
        colour_rate, opacity_rate, size_rate = self._rates
        age = s.age
        np.clip(s.birth_colour + age[:, None] * colour_rate, 0.0, 1.0, out=s.colour)
        np.clip(s.birth_opacity + age * opacity_rate, 0.0, 1.0, out=s.opacity)
        np.maximum(s.birth_size + age * size_rate, 0.0, out=s.size)
        dead = s.age >= s.lifetime
        if opacity_rate < 0:
            dead |= s.opacity <= 0.0
        s.alive &= ~dead

