"""Flocking (Reynolds 1987): boids that keep apart, match their neighbours' velocity and stay together.

In: `FlockParameters` and, each step, a time step (and optionally a goal that
moves). Out: the flock's position (N, 3) and velocity (N, 3) arrays.

Each boid sees the boids within `radius` of it (its neighbourhood; no field
of view) and asks for an acceleration from each of Reynolds's rules:

- **separation** (collision avoidance): Σ (x_i − x_j) / |x_i − x_j|² over the
  neighbours nearer than `separation_distance`, times the weight;
- **alignment** (velocity matching): the neighbours' mean velocity minus its own,
  times the weight (per second);
- **cohesion** (flock centring): the neighbours' centroid minus its position,
  times the weight (per second squared);
- **bounds** (optional box): for each axis it is outside of, the distance back
  in, times `bounds_weight`; **goal** (optional): a pull of `goal_weight` towards
  the goal point, whatever its distance.

The requests are combined by Reynolds's *prioritised acceleration allocation*:
in the order bounds, separation, alignment, cohesion, goal, each takes what it
asks of the `max_force` budget (an acceleration) until the budget is spent,
the last one scaled to fit; so in a crowd, avoiding collisions wins over
centring. Velocities are then integrated (semi-implicit Euler) and held
between `min_speed` and `max_speed`.

**Neighbour search**: a dense pairwise computation (matrix products over an
N × N mask) or `scipy.spatial.cKDTree.query_pairs` with sums by `bincount`;
they give the same result. `neighbours="auto"` takes the dense one up to
`DENSE_UP_TO` boids, where it measured faster (a step, each boid with about 10
neighbours; `python bench/physics.py` prints both, and docs/motion.md the figures).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike

from ._common import check_state, choice, copy_state, fail, integer, real, time_step, vector

__all__ = ["FlockParameters", "FlockState", "Flock", "DENSE_UP_TO"]

_OWNER = "flocking"

DENSE_UP_TO = 120   # boids; above this "auto" uses the KD-tree (bench/physics.py)


@dataclass(frozen=True, slots=True)
class FlockParameters:
    """A flock's rules (weights, neighbourhood, limits), its optional goal and bounds, and its start."""

    count: int = 50
    radius: float = 2.0                  # neighbourhood radius
    separation_distance: float = 0.8     # separation acts on neighbours nearer than this
    separation: float = 1.5
    alignment: float = 1.0
    cohesion: float = 1.0
    max_speed: float = 2.0
    min_speed: float = 0.0
    max_force: float = 4.0               # the acceleration budget of the allocation
    goal: tuple[float, float, float] | None = None
    goal_weight: float = 0.0
    bounds: tuple[tuple[float, float, float], tuple[float, float, float]] | None = None   # (low corner, high corner)
    bounds_weight: float = 2.0
    spread: float = 3.0                  # reset(): positions uniform in a ball of this radius around `centre`
    centre: tuple[float, float, float] = (0.0, 0.0, 0.0)
    speed: float = 1.0                   # reset(): speed in a random direction
    neighbours: str = "auto"             # "auto", "dense" or "kdtree"
    seed: int = 0

    def __post_init__(self) -> None:
        put = object.__setattr__
        put(self, "count", integer(_OWNER, "count", self.count, minimum=1, maximum=1_000_000))
        for name in ("radius", "max_speed", "max_force"):
            put(self, name, real(_OWNER, name, getattr(self, name), minimum=0.0, strict=True))
        for name in ("separation_distance", "separation", "alignment", "cohesion", "min_speed", "goal_weight",
                     "bounds_weight", "spread", "speed"):
            put(self, name, real(_OWNER, name, getattr(self, name), minimum=0.0))
        if self.min_speed > self.max_speed:
            raise fail(_OWNER, f"`min_speed` {self.min_speed:g} is greater than `max_speed` {self.max_speed:g}")
        if self.separation_distance > self.radius:
            raise fail(_OWNER, f"`separation_distance` {self.separation_distance:g} must not exceed the "
                               f"neighbourhood `radius` {self.radius:g}")
        if self.goal is not None:
            put(self, "goal", vector(_OWNER, "goal", self.goal))
        if self.bounds is not None:
            if not hasattr(self.bounds, "__len__") or len(self.bounds) != 2:
                raise fail(_OWNER, f"`bounds` must be (low corner, high corner), not {self.bounds!r}")
            low, high = (vector(_OWNER, "bounds", corner) for corner in self.bounds)
            if any(lo >= hi for lo, hi in zip(low, high)):
                raise fail(_OWNER, f"`bounds`: the low corner {low} must be below the high corner {high} on every axis")
            put(self, "bounds", (low, high))
        put(self, "centre", vector(_OWNER, "centre", self.centre))
        put(self, "neighbours", choice(_OWNER, "neighbours", self.neighbours, ("auto", "dense", "kdtree")))
        put(self, "seed", integer(_OWNER, "seed", self.seed, minimum=0))


@dataclass(slots=True)
class FlockState:
    """The flock's mutable state."""

    position: np.ndarray   # (N, 3)
    velocity: np.ndarray   # (N, 3)
    time: float = 0.0


class Flock:
    """Boids stepped through time; `step` sees neighbours, allocates the rules' requests and moves."""

    def __init__(self, params: FlockParameters | None = None) -> None:
        self.params = params if params is not None else FlockParameters()
        p = self.params
        self._dense = p.neighbours == "dense" or (p.neighbours == "auto" and p.count <= DENSE_UP_TO)
        self.reset()

    @property
    def search(self) -> str:
        """The neighbour search this flock uses: "dense" or "kdtree" (`auto` chose by its size)."""
        return "dense" if self._dense else "kdtree"

    # -- state ---------------------------------------------------------------------------------

    def reset(self) -> None:
        """Boids uniform in the ball of `spread` around `centre`, each at `speed` in a random direction."""
        p = self.params
        rng = np.random.default_rng(p.seed)
        ball = rng.normal(size=(p.count, 3))
        ball /= np.linalg.norm(ball, axis=1, keepdims=True)
        position = np.array(p.centre) + ball * (p.spread * rng.uniform(0, 1, p.count) ** (1 / 3))[:, None]
        heading = rng.normal(size=(p.count, 3))
        heading /= np.linalg.norm(heading, axis=1, keepdims=True)
        self._s = FlockState(position, heading * p.speed)

    def state(self) -> FlockState:
        return copy_state(self._s)

    def set_state(self, state: FlockState) -> None:
        check_state(_OWNER, state, self._s)
        if not (np.all(np.isfinite(state.position)) and np.all(np.isfinite(state.velocity))):
            raise fail(_OWNER, "set_state: positions and velocities must be finite")
        self._s = copy_state(state)

    @property
    def position(self) -> np.ndarray:
        return self._s.position

    @property
    def velocity(self) -> np.ndarray:
        return self._s.velocity

    @property
    def time(self) -> float:
        return self._s.time

    # -- stepping ------------------------------------------------------------------------------

    def step(self, dt: float, goal: ArrayLike | None = None) -> None:
        """Advance by dt seconds; `goal` (a point) replaces the parameters' goal for this step."""
        dt = time_step(_OWNER, dt)
        p, s = self.params, self._s
        target = np.asarray(vector(_OWNER, "goal", goal)) if goal is not None else (
            np.asarray(p.goal) if p.goal is not None else None)
        acceleration = self.acceleration(target)
        s.velocity += acceleration * dt
        speed = np.linalg.norm(s.velocity, axis=1)
        wanted = np.clip(speed, p.min_speed, p.max_speed)
        scale = np.divide(wanted, speed, out=np.ones_like(speed), where=speed > 0)
        s.velocity *= scale[:, None]
        s.position += s.velocity * dt
        s.time += dt

    def acceleration(self, goal: np.ndarray | None = None) -> np.ndarray:
        """(N, 3) the accelerations the rules ask for now, allocated within `max_force`."""
        p, x = self.params, self._s.position
        counts, centroid, mean_velocity, push = (self._dense_sums() if self._dense else self._tree_sums())
        has = counts > 0
        requests = []
        if p.bounds is not None:
            low, high = np.array(p.bounds[0]), np.array(p.bounds[1])
            requests.append(p.bounds_weight * (np.maximum(low - x, 0.0) - np.maximum(x - high, 0.0)))
        requests.append(p.separation * push)
        requests.append(np.where(has[:, None], p.alignment * (mean_velocity - self._s.velocity), 0.0))
        requests.append(np.where(has[:, None], p.cohesion * (centroid - x), 0.0))
        if goal is not None and p.goal_weight > 0:
            towards = goal - x
            distance = np.linalg.norm(towards, axis=1, keepdims=True)
            requests.append(p.goal_weight * np.divide(towards, distance, out=np.zeros_like(towards),
                                                      where=distance > 0))
        return _allocate(requests, p.max_force)

    def _dense_sums(self):
        """Neighbour counts, centroids, mean velocities and separation pushes by N × N matrix products."""
        p, x, v = self.params, self._s.position, self._s.velocity
        square = np.einsum("ij,ij->i", x, x)
        d2 = np.maximum(square[:, None] + square[None, :] - 2.0 * (x @ x.T), 0.0)
        np.fill_diagonal(d2, np.inf)
        near = (d2 < p.radius * p.radius).astype(float)
        counts = near.sum(axis=1)
        safe = np.maximum(counts, 1.0)[:, None]
        centroid = (near @ x) / safe
        mean_velocity = (near @ v) / safe
        weights = np.where(d2 < p.separation_distance ** 2, 1.0 / np.maximum(d2, 1e-18), 0.0)
        push = x * weights.sum(axis=1)[:, None] - weights @ x
        return counts, centroid, mean_velocity, push

    def _tree_sums(self):
        """The same sums from the pairs a KD-tree finds within the radius."""
        from scipy.spatial import cKDTree  # (deferred: loading a script needs no scipy)

        p, x, v = self.params, self._s.position, self._s.velocity
        n = len(x)
        pairs = cKDTree(x).query_pairs(p.radius, output_type="ndarray")
        i, j = pairs[:, 0], pairs[:, 1]
        both = np.concatenate([i, j])
        other = np.concatenate([j, i])
        counts = np.bincount(both, minlength=n).astype(float)
        safe = np.maximum(counts, 1.0)[:, None]

        def total(values: np.ndarray, weights: np.ndarray | None = None) -> np.ndarray:
            picked = values[other] if weights is None else values[other] * weights[:, None]
            return np.stack([np.bincount(both, picked[:, k], minlength=n) for k in range(3)], axis=1)

        centroid = total(x) / safe
        mean_velocity = total(v) / safe
        d = x[both] - x[other]
        d2 = np.einsum("ij,ij->i", d, d)
        weights = np.where(d2 < p.separation_distance ** 2, 1.0 / np.maximum(d2, 1e-18), 0.0)
        push = np.stack([np.bincount(both, d[:, k] * weights, minlength=n) for k in range(3)], axis=1)
        return counts, centroid, mean_velocity, push


def _allocate(requests: list[np.ndarray], budget: float) -> np.ndarray:
    """Reynolds's prioritised allocation: requests in order take their whole size until `budget` is spent."""
    total = np.zeros_like(requests[0])
    left = np.full(len(total), budget)
    for request in requests:
        size = np.linalg.norm(request, axis=1)
        share = np.divide(left, size, out=np.ones_like(size), where=size > 0)
        share = np.minimum(share, 1.0)
        total += request * share[:, None]
        left = np.maximum(left - size * share, 0.0)
    return total

