"""Path following: a 3D Catmull–Rom spline through control points, parametrised by arc length.

In: `PathParameters` (control points, open or closed, the frame wanted) and a
distance s along the path. Out: `position(s)`, the unit `tangent(s)`, an
orthonormal `frame(s)`, and the 4×4 `matrix(s)` or Euler angles `euler(s)`
that orient an object along the path; each takes a number or an array of
them. The path's state is the distance a follower has travelled
(`step(dt, speed)`), and `pose()` is the matrix there.

- **Spline**: Catmull–Rom through every control point, with the knot spacing
  |P_{i+1} − P_i|^alpha: alpha 0 is the uniform spline of DESIGN's `spline`
  interpolation, 0.5 (the default) the centripetal one, which never makes a
  cusp or a loop inside a segment (Yuksel, Schaefer and Keyser 2011), 1 the
  chordal one. Each segment is a cubic in its parameter u ∈ [0, 1]. An open
  path's end tangents come from phantom points mirrored through the ends; a
  closed path joins the last point to the first (do not repeat it).
- **Arc length**: a table of the length at `samples` steps of u in every
  segment, each piece integrated by 8-point Gauss–Legendre quadrature; s is
  inverted by Newton's method on the piece's length integral, to 1e-12 of
  the length. Distances outside [0, length] are clamped on an open path and
  wrapped on a closed one.
- **Frames**, columns (X, Y, Z): **+X is forward** (the tangent), **+Y is up**,
  Z = X × Y, so an object modelled facing +X with its top towards +Y is placed
  by `matrix(s)`. `frame="rmf"` (default): the rotation-minimising frame by
  double reflection (Wang, Jüttler, Zheng and Liu 2008) carried along the
  table from an up-right start (Y the projection of `up`), with no twist
  about the tangent; on a closed path the twist it gathers over a lap is
  spread evenly along it, so the frame meets itself at the seam.
  `frame="up"`: Y the projection of `up` at every point — a camera's horizon
  — undefined where the tangent is parallel to `up` (there the world axis
  least parallel to the tangent stands in).
- **Euler angles** (degrees) for a script: `rotatex(a) rotatey(b) rotatez(c)
  translate(position)` applies R = Rz(c) · Ry(b) · Rx(a) (DESIGN §2's order);
  for an array of distances they are unwrapped along it, so a baked track
  does not jump by 360°.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike

from ._common import check_state, choice, copy_state, fail, integer, points, real, time_step, vector

__all__ = ["PathParameters", "PathState", "SplinePath"]

_OWNER = "path"

_GAUSS_U, _GAUSS_W = np.polynomial.legendre.leggauss(8)


@dataclass(frozen=True, slots=True)
class PathParameters:
    """A spline path: control points, open or closed, its parametrisation and frame, and a follower's speed."""

    points: tuple[tuple[float, float, float], ...]
    closed: bool = False
    alpha: float = 0.5                   # knot spacing exponent: 0 uniform, 0.5 centripetal, 1 chordal
    frame: str = "rmf"                   # "rmf" (rotation-minimising) or "up"
    up: tuple[float, float, float] = (0.0, 1.0, 0.0)
    samples: int = 64                    # arc-length table entries per segment
    speed: float = 1.0                   # a follower's speed along the path, units per second
    start: float = 0.0                   # a follower's distance along the path after reset()

    def __post_init__(self) -> None:
        put = object.__setattr__
        if not isinstance(self.closed, bool):
            raise fail(_OWNER, f"`closed` must be true or false, not {self.closed!r}")
        array = points(_OWNER, "points", self.points, minimum_count=3 if self.closed else 2)
        loop = np.vstack([array, array[:1]]) if self.closed else array
        gaps = np.linalg.norm(np.diff(loop, axis=0), axis=1)
        if np.any(gaps < 1e-12):
            i = int(np.argmax(gaps < 1e-12))
            what = "the last point repeats the first (a closed path joins them itself)" if (
                self.closed and i == len(array) - 1) else f"points {i + 1} and {i + 2} coincide"
            raise fail(_OWNER, f"`points`: {what}")
        put(self, "points", tuple(tuple(float(c) for c in p) for p in array))
        put(self, "alpha", real(_OWNER, "alpha", self.alpha, minimum=0.0, maximum=1.0))
        put(self, "frame", choice(_OWNER, "frame", self.frame, ("rmf", "up")))
        put(self, "up", vector(_OWNER, "up", self.up, nonzero=True))
        put(self, "samples", integer(_OWNER, "samples", self.samples, minimum=4, maximum=100_000))
        put(self, "speed", real(_OWNER, "speed", self.speed))
        put(self, "start", real(_OWNER, "start", self.start))


@dataclass(slots=True)
class PathState:
    """A follower's place on the path."""

    distance: float = 0.0
    time: float = 0.0


class SplinePath:
    """A Catmull–Rom path with its arc-length table and frames, and a follower's distance along it."""

    def __init__(self, params: PathParameters) -> None:
        if not isinstance(params, PathParameters):
            raise fail(_OWNER, f"SplinePath needs PathParameters, not {type(params).__name__}")
        self.params = params
        self._coefficients = _catmull_rom(np.array(params.points), params.closed, params.alpha)
        self.segments = len(self._coefficients)
        self._build_table()
        self._build_frames()
        self.reset()

    # -- the arc-length table ------------------------------------------------------------------

    def _speed(self, segment: np.ndarray, u: np.ndarray) -> np.ndarray:
        """|dC/du| of the given segments at u."""
        a, b, c = (self._coefficients[segment, k] for k in range(3))
        u = u[..., None]
        return np.linalg.norm((3.0 * a * u + 2.0 * b) * u + c, axis=-1)

    def _integral(self, segment: np.ndarray, lo: np.ndarray, hi: np.ndarray) -> np.ndarray:
        """∫ |dC/du| du from lo to hi in each segment (Gauss–Legendre, 8 points)."""
        half = 0.5 * (hi - lo)
        nodes = (0.5 * (hi + lo))[:, None] + half[:, None] * _GAUSS_U[None, :]
        return half * (self._speed(np.repeat(segment[:, None], 8, axis=1), nodes) @ _GAUSS_W)

    def _build_table(self) -> None:
        k = self.params.samples
        segment = np.repeat(np.arange(self.segments), k)
        lo = np.tile(np.arange(k) / k, self.segments)
        pieces = self._integral(segment, lo, lo + 1.0 / k)
        self._table = np.concatenate([[0.0], np.cumsum(pieces)])      # length at u = j / k of each segment
        self.length = float(self._table[-1])

    def _normalise(self, s) -> tuple[np.ndarray, bool]:
        arr = np.asarray(s, dtype=float)
        if not np.all(np.isfinite(arr)):
            raise fail(_OWNER, f"a distance along the path must be finite, not {s!r}")
        scalar = arr.ndim == 0
        arr = np.atleast_1d(arr)
        arr = np.mod(arr, self.length) if self.params.closed else np.clip(arr, 0.0, self.length)
        return arr, scalar

    def parameter(self, s: ArrayLike) -> np.ndarray:
        """The spline parameter t = segment + u (0 at the first point, `segments` at the end) at distance s."""
        s, scalar = self._normalise(s)
        t = self._parameter(s)
        return t[0] if scalar else t

    def _parameter(self, s: np.ndarray) -> np.ndarray:
        k = self.params.samples
        piece = np.clip(np.searchsorted(self._table, s, side="right") - 1, 0, len(self._table) - 2)
        segment, j = np.divmod(piece, k)
        lo = j / k
        start, span = self._table[piece], self._table[piece + 1] - self._table[piece]
        u = lo + np.divide(s - start, span, out=np.zeros_like(s), where=span > 0) / k
        for _ in range(20):                          # Newton on length(lo → u) = s − start
            error = self._integral(segment, lo, u) - (s - start)
            u = np.clip(u - error / np.maximum(self._speed(segment, u), 1e-300), lo, lo + 1.0 / k)
            if np.all(np.abs(error) <= 1e-12 * self.length):
                break
        return segment + u

    def at_parameter(self, t: ArrayLike) -> np.ndarray:
        """Position at spline parameter t (segment + u); control point i is at t = i."""
        t = np.atleast_1d(np.asarray(t, dtype=float))
        segment = np.clip(np.floor(t).astype(int), 0, self.segments - 1)
        return self._evaluate(segment, t - segment, 0)

    def _evaluate(self, segment: np.ndarray, u: np.ndarray, order: int) -> np.ndarray:
        """The position (order 0) or dC/du (order 1) of each segment at u."""
        a, b, c, d = (self._coefficients[segment, k] for k in range(4))
        u = u[:, None]
        if order == 0:
            return ((a * u + b) * u + c) * u + d
        return (3.0 * a * u + 2.0 * b) * u + c

    def _locate(self, s: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        t = self._parameter(s)
        segment = np.minimum(np.floor(t).astype(int), self.segments - 1)
        return segment, t - segment

    # -- position, tangent, frames ---------------------------------------------------------------

    def position(self, s: ArrayLike) -> np.ndarray:
        """(3,) or (N, 3) the point at distance s along the path."""
        s, scalar = self._normalise(s)
        p = self._evaluate(*self._locate(s), 0)
        return p[0] if scalar else p

    def tangent(self, s: ArrayLike) -> np.ndarray:
        """(3,) or (N, 3) the unit tangent (the direction of travel) at distance s."""
        s, scalar = self._normalise(s)
        t = self._tangent(*self._locate(s))
        return t[0] if scalar else t

    def _tangent(self, segment: np.ndarray, u: np.ndarray) -> np.ndarray:
        d = self._evaluate(segment, u, 1)
        return d / np.linalg.norm(d, axis=1, keepdims=True)

    @property
    def lap_twist(self) -> float:
        """The angle (radians) a closed path's rotation-minimising frame turns about the tangent over
        a lap, spread evenly along it so that the frame closes; 0 for an open path."""
        return self._twist

    def _build_frames(self) -> None:
        """The rotation-minimising frame's Y at every table entry (double reflection)."""
        k = self.params.samples
        piece = np.arange(len(self._table))
        segment = np.minimum(piece // k, self.segments - 1)
        u = piece / k - segment
        self._nodes = self._evaluate(segment, u, 0)
        self._node_tangents = self._tangent(segment, u)
        ups = np.empty_like(self._nodes)
        ups[0] = _upright(self._node_tangents[:1], np.array(self.params.up))[0]
        nodes, tangents = self._nodes, self._node_tangents
        for i in range(len(ups) - 1):
            ups[i + 1] = _reflect(nodes[i:i + 1], nodes[i + 1:i + 2], tangents[i:i + 1], tangents[i + 1:i + 2],
                                  ups[i:i + 1])[0]
        self._twist = 0.0
        if self.params.closed:
            # spread the lap's twist: turn each Y about its tangent by twist · (s / length)
            t0, first, last = self._node_tangents[0], ups[0], ups[-1]
            self._twist = float(np.arctan2(np.cross(last, first) @ t0, last @ first))
            ups = _turn(ups, self._node_tangents, self._twist * self._table / self.length)
        self._node_ups = ups

    def frame(self, s: ArrayLike) -> np.ndarray:
        """(3, 3) or (N, 3, 3) the frame at distance s, columns X (forward), Y (up) and Z = X × Y."""
        s, scalar = self._normalise(s)
        f = self._frame(s)
        return f[0] if scalar else f

    def _frame(self, s: np.ndarray) -> np.ndarray:
        return self._placed(s)[0]

    def _placed(self, s: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """(N, 3, 3) frames and (N, 3) positions at distances s (already normalised)."""
        segment, u = self._locate(s)
        x = self._tangent(segment, u)
        here = self._evaluate(segment, u, 0)
        if self.params.frame == "up":
            y = _upright(x, np.array(self.params.up))
        else:
            node = np.clip(np.searchsorted(self._table, s, side="right") - 1, 0, len(self._table) - 1)
            y = _reflect(self._nodes[node], here, self._node_tangents[node], x, self._node_ups[node])
            if self._twist:
                y = _turn(y, x, self._twist * (s - self._table[node]) / self.length)
            y -= (y * x).sum(axis=1, keepdims=True) * x           # clean the rounding off
            y /= np.linalg.norm(y, axis=1, keepdims=True)
        return np.stack([x, y, np.cross(x, y)], axis=2), here

    def matrix(self, s: ArrayLike) -> np.ndarray:
        """(4, 4) or (N, 4, 4) the world matrix placing an object (+X forward, +Y up) at distance s."""
        s, scalar = self._normalise(s)
        m = np.zeros((len(s), 4, 4))
        m[:, :3, :3], m[:, :3, 3] = self._placed(s)
        m[:, 3, 3] = 1.0
        return m[0] if scalar else m

    def euler(self, s: ArrayLike) -> np.ndarray:
        """(3,) or (N, 3) degrees (a, b, c) with frame = Rz(c) · Ry(b) · Rx(a); unwrapped along an array."""
        from scipy.spatial.transform import Rotation  # (deferred: loading a script needs no scipy)

        s, scalar = self._normalise(s)
        angles = Rotation.from_matrix(self._frame(s)).as_euler("xyz", degrees=True)   # extrinsic x, y, z
        return angles[0] if scalar else np.unwrap(angles, period=360.0, axis=0)

    # -- a follower ------------------------------------------------------------------------------

    def reset(self) -> None:
        """The follower back at `start`."""
        self._s = PathState(float(self._normalise(self.params.start)[0][0]))

    def state(self) -> PathState:
        return copy_state(self._s)

    def set_state(self, state: PathState) -> None:
        check_state(_OWNER, state, self._s)
        self._s = PathState(float(self._normalise(real(_OWNER, "distance", state.distance))[0][0]),
                            real(_OWNER, "time", state.time))

    @property
    def distance(self) -> float:
        return self._s.distance

    def step(self, dt: float, speed: float | None = None) -> None:
        """Move the follower by speed · dt (the parameters' speed unless given): wrapped or held at the ends."""
        dt = time_step(_OWNER, dt)
        speed = self.params.speed if speed is None else real(_OWNER, "speed", speed)
        self._s.distance = float(self._normalise(self._s.distance + speed * dt)[0][0])
        self._s.time += dt

    def pose(self) -> np.ndarray:
        """The 4×4 matrix at the follower's distance."""
        return self.matrix(self._s.distance)


def _catmull_rom(p: np.ndarray, closed: bool, alpha: float) -> np.ndarray:
    """(segments, 4, 3) cubic coefficients a, b, c, d of C(u) = a u³ + b u² + c u + d per segment."""
    if closed:
        ext = np.vstack([p[-1:], p, p[:2]])
    else:
        ext = np.vstack([2 * p[0] - p[1], p, 2 * p[-1] - p[-2]])
    p0, p1, p2, p3 = ext[:-3], ext[1:-2], ext[2:-1], ext[3:]
    d0, d1, d2 = (np.linalg.norm(b - a, axis=1) ** alpha for a, b in ((p0, p1), (p1, p2), (p2, p3)))
    d0, d1, d2 = (x[:, None] for x in (d0, d1, d2))
    # tangents of the non-uniform Catmull–Rom spline at p1 and p2, scaled to u ∈ [0, 1] (knot span d1)
    m1 = ((p1 - p0) / d0 - (p2 - p0) / (d0 + d1) + (p2 - p1) / d1) * d1
    m2 = ((p2 - p1) / d1 - (p3 - p1) / (d1 + d2) + (p3 - p2) / d2) * d1
    a = 2 * p1 - 2 * p2 + m1 + m2
    b = -3 * p1 + 3 * p2 - 2 * m1 - m2
    return np.stack([a, b, m1, p1], axis=1)


def _upright(x: np.ndarray, up: np.ndarray) -> np.ndarray:
    """Unit vectors perpendicular to each x, as near `up` as can be (another world axis where x ∥ up)."""
    y = up - (x @ up)[:, None] * x
    norm = np.linalg.norm(y, axis=1)
    bad = norm < 1e-9 * np.linalg.norm(up)
    if bad.any():
        axis = np.eye(3)[np.argmin(np.abs(x[bad]), axis=1)]
        y[bad] = axis - (axis * x[bad]).sum(axis=1, keepdims=True) * x[bad]
        norm[bad] = np.linalg.norm(y[bad], axis=1)
    return y / norm[:, None]


def _reflect(x0: np.ndarray, x1: np.ndarray, t0: np.ndarray, t1: np.ndarray, r0: np.ndarray) -> np.ndarray:
    """Carry the normal r0 at (x0, t0) to (x1, t1) by the double reflection of Wang et al. 2008."""
    x0, t0 = np.broadcast_to(x0, x1.shape), np.broadcast_to(t0, t1.shape)
    r0 = np.broadcast_to(r0, t1.shape)
    v1 = x1 - x0
    c1 = (v1 * v1).sum(axis=1, keepdims=True)
    moved = c1[:, 0] > 0
    safe = np.where(c1 > 0, c1, 1.0)
    r = np.where(moved[:, None], r0 - (2.0 / safe) * (v1 * r0).sum(axis=1, keepdims=True) * v1, r0)
    t = np.where(moved[:, None], t0 - (2.0 / safe) * (v1 * t0).sum(axis=1, keepdims=True) * v1, t0)
    v2 = t1 - t
    c2 = (v2 * v2).sum(axis=1, keepdims=True)
    return np.where(c2 > 0, r - (2.0 / np.where(c2 > 0, c2, 1.0)) * (v2 * r).sum(axis=1, keepdims=True) * v2, r)


def _turn(v: np.ndarray, axis: np.ndarray, angle: np.ndarray) -> np.ndarray:
    """Rotate each v (perpendicular to its unit axis) by angle (radians) about it."""
    c, s = np.cos(angle)[:, None], np.sin(angle)[:, None]
    return v * c + np.cross(axis, v) * s
