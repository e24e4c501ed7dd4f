"""Soft objects (Wyvill, McPheeters and Wyvill 1986): blobs, their field, and its polygonisation.

In: blobs as centres (B, 3), radii (B,) and strengths (B,), in one coordinate
system. Out: the summed field at points, or a `Geometry` of the surface where
the field equals a threshold. The kernel decides which blobs are polygonised
together (the blobs of one cast model, or the blobs left for automatic
casting); nothing here knows about scripts.

    wyvill_field(points, centres, radii, strengths)        the summed field at points (N,)
    iso_radius(radius, strength, threshold)                where a lone blob's surface lies
    polygonise_blobs(centres, radii, strengths, resolution, threshold)
                                                           the blended surface as one mesh
    Blob                                                   the `blob(<c>, radius, strength)` primitive
    BlobGeometry                                           a lone blob's (lazily built) mesh,
                                                           carrying its centre, radius, strength

Decisions, with their reasons:

- **The field** is the Wyvills' six-degree polynomial. With r the distance
  from a blob's centre, R its radius and s its strength, and q = (r/R)²::

      C(r) = s · (a q³ + b q² + c q + 1)   for r < R,   a = −4/9, b = 17/9, c = −22/9
           = s · (1 − q)² (1 − 4q/9)          (the same polynomial, factored)
      C(r) = 0                              for r >= R

  It is 1·s at the centre, ½·s at half the radius, falls to 0 at R with a
  zero slope (so blobs blend smoothly and a blob has no influence beyond
  R), and needs no square root. The fields of all blobs add; a negative
  strength subtracts (a dent or a hole in its neighbours).
- **The threshold** (default `THRESHOLD` = 0.5) is the field value on the
  surface. A lone blob of strength 1 is then a sphere of radius R/2; one
  of strength s <= threshold makes nothing.
- **The grid**: the field is sampled on a cubic grid covering the bounding
  box of the blobs of positive strength (each centre ± R: outside it the
  field is 0, below any positive threshold, so the surface lies inside),
  plus a margin of one cell on every side, so the surface is closed.
  `resolution` is the number of cells along the longest side of that box
  (default `RESOLUTION` = 64, from 2 to `MAX_RESOLUTION` = 256); cells are
  cubes, so the shorter sides get proportionally fewer. Details smaller
  than about a cell (a blob far smaller than the whole group, two blobs
  nearly touching) are lost or merged.
- **Marching cubes** is scikit-image's `measure.marching_cubes` (Lewiner et
  al. 2003, topologically consistent), at level = threshold; its vertices
  are mapped back to world units (grid index × cell + origin). Grid values
  within 10⁻⁴ of the field's range of the threshold are moved just below it,
  so no surface vertex falls on a grid point (where the vertices of several
  cube edges would coincide and faces would have no area).
- **The result** is a welded triangle mesh: vertices shared between the
  triangles that meet there, no two vertices at the same position, faces
  counter-clockwise seen from outside (the right-hand rule gives the outward
  normal; the enclosed volume is positive, and a hole cut by a negative blob
  faces into the hole). Every surface is closed (watertight), since the
  field is 0 at the edge of the grid.

Speed: sampling adds each blob's field only into the block of grid points
within its radius (separable squared distances, one broadcast per blob), then
one marching cubes pass. Measured: 20 blobs at resolution 64 take about 11 ms
(1.3 ms sampling, 5 ms marching cubes, the rest mapping and welding), 57 ms
at 128.
"""

from __future__ import annotations

import math

import numpy as np

from ..errors import CharliEvaluationError
from .base import BuildSettings, Geometry, Param, Primitive
from .conversions import weld

A, B, C = -4.0 / 9.0, 17.0 / 9.0, -22.0 / 9.0
"""The coefficients of the Wyvills' field function: C(r) = A q³ + B q² + C q + 1, q = (r/R)²."""

THRESHOLD = 0.5
"""The field value on a soft object's surface (a lone blob of strength 1 has radius R/2)."""

RESOLUTION = 64
"""Cells along the longest side of the blobs' bounding box, by default."""

MAX_RESOLUTION = 256
"""The finest polygonisation grid: 259³ samples of 4 bytes, about 70 MB."""

_CHUNK = 1 << 22
"""Point × blob pairs evaluated at once by `wyvill_field` (bounds its temporary memory)."""


# -- the field ------------------------------------------------------------------------------
def _profile(q: np.ndarray) -> np.ndarray:
    """The field function of q = (r/R)², clipped: (1 − q)²(1 − 4q/9) for q < 1, exactly 0 beyond."""
    q = np.minimum(q, 1.0)
    one = 1.0 - q
    return one * one * (1.0 - (4.0 / 9.0) * q)


def _blob_arrays(centres, radii, strengths) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    c = np.asarray(centres, dtype=np.float64).reshape(-1, 3)
    r = np.asarray(radii, dtype=np.float64).reshape(-1)
    s = np.asarray(strengths, dtype=np.float64).reshape(-1)
    if not len(c) == len(r) == len(s):
        raise ValueError(f"blobs need as many radii and strengths as centres, not {len(c)}, {len(r)}, {len(s)}")
    if not (np.isfinite(c).all() and np.isfinite(r).all() and np.isfinite(s).all()):
        raise CharliEvaluationError("a blob's centre, radius and strength must be finite numbers")
    if (r < 0.0).any():
        raise CharliEvaluationError(f"a blob's radius cannot be negative, not {float(r.min()):g}")
    return c, r, s


def wyvill_field(points, centres, radii, strengths) -> np.ndarray:
    """The summed soft-object field at points.

    points (N, 3), centres (B, 3), radii (B,), strengths (B,) in; (N,) float64
    out: Σ_b strength_b · C(|p − centre_b| / radius_b), with the Wyvills'
    C of the module docstring (1 at the centre, ½ at half the radius, 0 from
    the radius on). A blob of radius 0 contributes nothing.
    """
    p = np.asarray(points, dtype=np.float64).reshape(-1, 3)
    c, r, s = _blob_arrays(centres, radii, strengths)
    live = r > 0.0
    c, r, s = c[live], r[live], s[live]
    out = np.zeros(len(p))
    if len(c) == 0 or len(p) == 0:
        return out
    inv_r2 = 1.0 / (r * r)
    step = max(1, _CHUNK // len(c))
    for start in range(0, len(p), step):
        chunk = p[start:start + step]
        d2 = ((chunk[:, None, :] - c[None, :, :]) ** 2).sum(axis=2)  # (n, B)
        out[start:start + step] = _profile(d2 * inv_r2) @ s
    return out


def iso_radius(radius: float, strength: float, threshold: float = THRESHOLD) -> float:
    """The radius of a lone blob's surface: the r with strength · C(r) = threshold.

    0 when the blob is too weak to reach the threshold (strength <= threshold,
    or radius 0). C decreases from 1 at the centre to 0 at `radius`, so the
    root is unique; found by bisection on q = (r/R)² to full precision.
    """
    if radius <= 0.0 or strength <= threshold or threshold <= 0.0:
        return 0.0
    target = threshold / strength
    lo, hi = 0.0, 1.0   # C(lo) > target >= C(hi)
    for _ in range(200):
        mid = 0.5 * (lo + hi)
        if mid in (lo, hi):
            break
        if float(_profile(np.float64(mid))) > target:
            lo = mid
        else:
            hi = mid
    return radius * math.sqrt(0.5 * (lo + hi))


# -- polygonisation -------------------------------------------------------------------------
def _empty() -> Geometry:
    v = np.zeros((0, 3))
    v.flags.writeable = False
    return Geometry.from_triangles(v, np.zeros((0, 3), dtype=np.int64))


def _check_resolution(resolution: float) -> int:
    try:
        n = int(round(float(resolution)))
    except (TypeError, ValueError, OverflowError):
        raise CharliEvaluationError(f"blob resolution must be a whole number, not {resolution!r}") from None
    if not 2 <= n <= MAX_RESOLUTION:
        raise CharliEvaluationError(f"blob resolution must be from 2 to {MAX_RESOLUTION}, not {n}")
    return n


def sample_grid(centres, radii, strengths, resolution: int = RESOLUTION
                ) -> tuple[np.ndarray, np.ndarray, float] | None:
    """The summed field on the polygonisation grid: (values, origin, cell) or None.

    values (nx, ny, nz) float32 is the field at origin + (i, j, k) · cell; the
    grid covers the bounding box of the blobs of positive strength plus one
    cell on every side, with `resolution` cells along the box's longest side.
    None when no blob has a positive strength and radius (there is no surface).
    """
    c, r, s = _blob_arrays(centres, radii, strengths)
    n_cells = _check_resolution(resolution)
    positive = (s > 0.0) & (r > 0.0)
    if not positive.any():
        return None
    lo = (c[positive] - r[positive, None]).min(axis=0)
    hi = (c[positive] + r[positive, None]).max(axis=0)
    size = hi - lo
    cell = float(size.max()) / n_cells
    if not cell > 0.0:
        return None
    # cells per axis covering each side (centred on the box), plus one cell of margin each side
    counts = np.maximum(np.ceil(size / cell - 1e-9).astype(np.int64), 1)
    origin = (lo + hi) / 2.0 - (counts / 2.0 + 1.0) * cell
    shape = tuple(int(k) + 3 for k in counts)   # counts + 1 points, + 2 margin points
    values = np.zeros(shape, dtype=np.float32)
    live = r > 0.0
    for centre, radius, strength in zip(c[live], r[live], s[live]):
        first = np.maximum(np.ceil((centre - radius - origin) / cell).astype(np.int64), 0)
        last = np.minimum(np.floor((centre + radius - origin) / cell).astype(np.int64),
                          np.array(shape) - 1)
        if (last < first).any():
            continue
        inv = 1.0 / (radius * radius)
        axes = []
        for axis in range(3):
            coords = origin[axis] + np.arange(first[axis], last[axis] + 1) * cell
            axes.append(((coords - centre[axis]) ** 2 * inv).astype(np.float32))
        q = axes[0][:, None, None] + axes[1][None, :, None] + axes[2][None, None, :]
        np.minimum(q, np.float32(1.0), out=q)
        field = 1.0 - q
        field *= field
        field *= 1.0 - np.float32(4.0 / 9.0) * q
        field *= np.float32(strength)
        values[first[0]:last[0] + 1, first[1]:last[1] + 1, first[2]:last[2] + 1] += field
    return values, origin, cell


def polygonise_blobs(centres, radii, strengths, resolution: int = RESOLUTION,
                     threshold: float = THRESHOLD) -> Geometry:
    """The surface where the blobs' summed field equals `threshold`, as one welded mesh.

    centres (B, 3), radii (B,), strengths (B,) in, in one coordinate system;
    a Geometry out in the same coordinates: vertices (K, 3) and triangles
    (M, 3), counter-clockwise seen from outside, closed, built from the field
    sampled on the grid of `sample_grid` (`resolution` cells along the
    longest side of the blobs' bounding box, 2 to 256) by marching cubes at
    level `threshold` (> 0). Blobs whose fields overlap blend into one
    surface; an empty Geometry when the field nowhere exceeds the threshold.
    """
    threshold = float(threshold)
    if not threshold > 0.0 or not math.isfinite(threshold):
        raise CharliEvaluationError(f"the blob threshold must be a positive number, not {threshold!r}")
    grid = sample_grid(centres, radii, strengths, resolution)
    if grid is None:
        return _empty()
    values, origin, cell = grid
    top, bottom = float(values.max()), float(values.min())
    if top <= threshold:
        return _empty()
    # no sample on the level itself: several cube edges would put a vertex on that grid point
    band = np.float32(1e-4 * (top - bottom))
    level = np.float32(threshold)
    near = np.abs(values - level) < band
    if near.any():
        values[near] = level - band

    from skimage import measure  # deferred: only scenes with soft objects pay for the import

    vertices, faces, _, _ = measure.marching_cubes(values, level=threshold, gradient_direction="ascent")
    vertices = np.asarray(vertices, dtype=np.float64) * cell + origin
    faces = np.asarray(faces, dtype=np.int64)
    # coincident vertices (none expected) merged, faces that then repeat a vertex dropped
    vertices, faces = weld(vertices, faces, 1e-7 * cell, drop_unused=True)
    vertices.flags.writeable = False
    return Geometry.from_triangles(vertices, faces)


# -- the primitive --------------------------------------------------------------------------
class BlobGeometry(Geometry):
    """A lone blob's mesh, built when first asked for, carrying the blob itself.

    `centre` (3,), `radius` and `strength` are the blob's, in its local
    coordinates; the vertices and faces (its own field polygonised, a sphere
    of radius `iso_radius(radius, strength, threshold)`) are computed only
    when `vertices`, `faces`, `triangles` or `face_count` is first read. So a
    blob that is only ever cast together with others (`blob` → `mesh` in
    `charli.types.casting`, which reads the blob data and not the mesh) never
    pays for its own polygonisation.
    """

    __slots__ = ("centre", "radius", "strength", "resolution", "threshold", "_built")

    def __init__(self, centre, radius: float, strength: float, resolution: int = RESOLUTION,
                 threshold: float = THRESHOLD) -> None:
        c = np.array(centre, dtype=np.float64).reshape(3)
        c.flags.writeable = False
        self.centre = c
        self.radius = float(radius)
        self.strength = float(strength)
        self.resolution = int(resolution)
        self.threshold = float(threshold)
        self.lines = ()
        self._built = False

    def _build(self) -> None:
        g = polygonise_blobs(self.centre[None, :], [self.radius], [self.strength],
                             self.resolution, self.threshold)
        Geometry.vertices.__set__(self, g.vertices)
        Geometry._faces.__set__(self, None)
        Geometry._triangles.__set__(self, g.triangles)
        self._built = True

    @property
    def vertices(self) -> np.ndarray:  # type: ignore[override]
        if not self._built:
            self._build()
        return Geometry.vertices.__get__(self)

    @property
    def faces(self) -> tuple:
        if not self._built:
            self._build()
        return Geometry.faces.fget(self)

    @property
    def triangles(self) -> np.ndarray:
        if not self._built:
            self._build()
        return Geometry.triangles.fget(self)

    @property
    def face_count(self) -> int:
        return len(self.triangles)

    def __repr__(self) -> str:
        c = ", ".join(f"{x:g}" for x in self.centre)
        state = f"{len(self.triangles)} triangles" if self._built else "not yet polygonised"
        return f"<BlobGeometry <{c}> radius {self.radius:g} strength {self.strength:g}, {state}>"


class Blob(Primitive):
    """A soft object: a blob of field that blends with the blobs near it (Wyvill 1986).

    blob(<c>, radius, strength): the centre (default the origin), the radius
    of influence R (default 1, at least 0) and the strength s (default 1;
    negative subtracts from the blobs around it). The field at distance r
    from the centre is s · (1 − 4/9·q)(1 − q)², q = (r/R)², for r < R and 0
    beyond (the Wyvills' function: s at the centre, s/2 at R/2); the surface
    is where the fields of all blobs together reach 0.5. On its own a blob
    of strength 1 is a ball of radius R/2, and one of strength 0.5 or less
    is invisible; blobs whose radii overlap melt into one smooth shape.
    The blobs of a model cast to a mesh (`cast to mesh`) are polygonised
    together, by marching cubes on a grid of 64 cells along the longest side
    of their bounding box.
    """

    name = "blob"
    role = "surface"
    volatile = False
    params = (Param("c", "point", default=(0.0, 0.0, 0.0)), Param("radius", default=1.0, low=0.0),
              Param("strength", default=1.0))

    def build(self, args: tuple, settings: BuildSettings) -> BlobGeometry:
        centre, radius, strength = args
        c = np.asarray(centre, dtype=np.float64)
        if not (np.isfinite(c).all() and math.isfinite(radius) and math.isfinite(strength)):
            raise CharliEvaluationError("blob: the centre, radius and strength must be finite numbers")
        if radius < 0.0:
            raise CharliEvaluationError(f"blob: the radius cannot be negative, not {radius:g}")
        resolution, threshold = blob_settings(settings)
        return BlobGeometry(c, radius, strength, resolution, threshold)


def blob_settings(settings) -> tuple[int, float]:
    """(resolution, threshold) for polygonising blobs under the kernel's build settings.

    Read as `settings.blob_resolution` and `settings.blob_threshold` when the
    settings have them, else `RESOLUTION` and `THRESHOLD`.
    """
    resolution = _check_resolution(getattr(settings, "blob_resolution", RESOLUTION))
    threshold = float(getattr(settings, "blob_threshold", THRESHOLD))
    return resolution, threshold


SHIPPED_SOFT: tuple[type[Primitive], ...] = (Blob,)
"""The soft-object primitive types, for registration."""
