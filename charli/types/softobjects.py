"""Soft objects (Wyvill, McPheeters and Wyvill 1986): blobs, their field, and its polygonisation.

In: blobs as centres (B, 3), radii (B,) and strengths (B,), in one coordinate
system. Out: the summed field at points, or a `Geometry` of the surface where
the field equals a threshold. The kernel decides which blobs are polygonised
together (the blobs of one cast model, or the blobs left for automatic
casting) and keeps, per cast, a `BlobSurfaces` to follow their change;
nothing here knows about scripts.

    wyvill_field(points, centres, radii, strengths)        the summed field at points (N,)
    iso_radius(radius, strength, threshold)                where a lone blob's surface lies
    lattice(centres, radii, strengths, resolution)         the grid: cell size and box of points
    polygonise_blobs(centres, radii, strengths, resolution, threshold)
                                                           the blended surface as one mesh
    BlobSurfaces                                           the same, following change: kept
                                                           polygonisations updated where blobs moved
    Blob                                                   the `blob(<c>, radius, strength)` primitive
    BlobGeometry                                           a lone blob's (lazily built) mesh,
                                                           carrying its centre, radius, strength

The field is the Wyvills' polynomial; the grid is a lattice snapped to powers of
2^(1/8) and the field is summed in fixed point, so that a kept field followed
from frame to frame is exactly the field summed afresh. The decisions, with
their reasons and measured figures, are in docs/soft-objects.md.
"""

from __future__ import annotations

import math

import numpy as np

from ..errors import LARGEST, CharliEvaluationError
from .base import BuildSettings, Geometry, Param, Primitive
from .polygonise import LatticeSurface

A, B, C = -4.0 / 9.0, 17.0 / 9.0, -22.0 / 9.0
"""The coefficients of the Wyvills' field function: C(r) = A q³ + B q² + C q + 1, q = (r/R)²."""

THRESHOLD = 0.5
"""The field value on a soft object's surface (a lone blob of strength 1 has radius R/2)."""

RESOLUTION = 64
"""Cells along the longest side of the blobs' bounding box, by default."""

MAX_RESOLUTION = 256
"""The finest polygonisation grid: at most 261³ samples."""

GRADES = 8
"""Cell sizes are powers of 2^(1/GRADES): the lattice stays put while the blobs' box changes a little."""

_GRADE = tuple(2.0 ** (m / GRADES) for m in range(GRADES))

SURFACES_KEPT = 4
"""Polygonisations one `BlobSurfaces` keeps to follow (one cast reached with that many sets of blobs)."""

FOLLOW_LIMIT = 0.5
"""Following change re-marches at most this fraction of the grid's cubes; beyond, it builds afresh."""

FIELD_BITS = 32
"""The field is summed in fixed point, in integers of threshold / 2^FIELD_BITS (exact in any order)."""

LEVEL = 1 << FIELD_BITS
"""The threshold in those integers."""

FIELD_KEPT = 1 << 22
"""The most samples of field (8 bytes each) a kept polygonisation holds to follow change."""

FIELD_MARGIN = 4
"""Lattice points of field kept beyond the blobs' box on each side when it has to grow."""

_FAR = float(1 << 40)
"""The farthest lattice index (in cells from the origin) blobs may reach."""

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


# -- the lattice ----------------------------------------------------------------------------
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


def _check_threshold(threshold: float) -> float:
    threshold = float(threshold)
    if not threshold > 0.0 or not math.isfinite(threshold):
        raise CharliEvaluationError(f"the blob threshold must be a positive number, not {threshold!r}")
    return threshold


def snapped_cell(nominal: float) -> float:
    """The smallest cell size of the form 2^(m / GRADES), m an integer, that is at least `nominal` (> 0)."""
    m = math.ceil(GRADES * math.log2(nominal))
    size = lambda m: math.ldexp(_GRADE[m % GRADES], m // GRADES)  # noqa: E731
    while size(m) < nominal:       # log2 rounded down across a grade
        m += 1
    while size(m - 1) >= nominal:  # or up
        m -= 1
    return size(m)


def _lattice_box(centres: np.ndarray, radii: np.ndarray, cell: float) -> tuple[np.ndarray, np.ndarray]:
    """(first, last) (B, 3) int64: the lattice points within each blob's reach on every axis."""
    first = np.ceil((centres - radii[:, None]) / cell)
    last = np.floor((centres + radii[:, None]) / cell)
    return (np.clip(first, -_FAR, _FAR).astype(np.int64), np.clip(last, -_FAR, _FAR).astype(np.int64))


def lattice(centres, radii, strengths, resolution: int = RESOLUTION
            ) -> tuple[float, np.ndarray, np.ndarray] | None:
    """The polygonisation grid of blobs: (cell, lo, hi), or None when nothing can reach the level.

    cell: the snapped cell size (the module docstring's "grid"); lo, hi (3,)
    int64: the first and last lattice points of the box sampled, the bounding
    box of the blobs of positive strength and radius widened to the lattice
    and by one cell more on every side. Point (i, j, k) is at (i, j, k) · cell.
    """
    c, r, s = _blob_arrays(centres, radii, strengths)
    n_cells = _check_resolution(resolution)
    positive = (s > 0.0) & (r > 0.0)
    if not positive.any():
        return None
    low = (c[positive] - r[positive, None]).min(axis=0)
    high = (c[positive] + r[positive, None]).max(axis=0)
    nominal = float((high - low).max()) / n_cells
    if not nominal > 0.0:
        return None
    cell = snapped_cell(nominal)
    lo, hi = np.floor(low / cell) - 1.0, np.ceil(high / cell) + 1.0
    if max(np.abs(lo).max(), np.abs(hi).max()) > _FAR:
        raise CharliEvaluationError(
            f"blobs {float(np.abs(np.concatenate([low, high])).max()):g} from the origin are too far "
            f"for their size to polygonise (more than 2^40 cells of {cell:g})")
    return cell, lo.astype(np.int64), hi.astype(np.int64)


def contribution(centre: np.ndarray, radius: float, scaled: float, cell: float, first, last) -> np.ndarray:
    """One blob's field at the lattice points first..last (int triples), in fixed point: int64.

    `scaled` is the strength times the fixed-point scale (`LatticeField.scale`):
    the value at a point is rint(scaled · C(r)), C the Wyvills' function of
    the module docstring, the point's coordinates computed from its lattice
    index alone (so the same point gets the same integer from any box).
    """
    inv = 1.0 / (radius * radius)
    ax = [(np.arange(first[d], last[d] + 1) * cell - centre[d]) ** 2 * inv for d in range(3)]
    q = ax[0][:, None, None] + ax[1][None, :, None] + ax[2][None, None, :]
    np.minimum(q, 1.0, out=q)
    field = 1.0 - q
    field *= field
    q *= -4.0 / 9.0
    q += 1.0
    field *= q
    field *= scaled
    return np.rint(field, out=field).astype(np.int64)


class LatticeField:
    """The blobs' summed field at lattice points, box by box, in fixed point.

    `field(lo, hi)` -> (nx, ny, nz) int64: the field at the points lo..hi in
    units of threshold / 2^FIELD_BITS (so the level is `LEVEL`), each blob's
    share rounded to an integer (`contribution`) and the shares added. Integer
    sums are exact whatever their order, so a field kept and changed blob by
    blob (one share taken away, another added) stays equal, bit for bit, to
    the field summed afresh.
    """

    __slots__ = ("centres", "radii", "strengths", "cell", "scale", "first", "last")

    def __init__(self, centres: np.ndarray, radii: np.ndarray, strengths: np.ndarray, cell: float,
                 threshold: float) -> None:
        live = radii > 0.0
        self.centres, self.radii, self.strengths = centres[live], radii[live], strengths[live]
        self.cell = float(cell)
        self.scale = LEVEL / float(threshold)
        total = float(np.abs(self.strengths).sum())
        if total * self.scale >= 2.0 ** 62:
            raise CharliEvaluationError(
                f"blob strengths add up to {total:g}, more than 2^{62 - FIELD_BITS} times the threshold "
                f"({float(threshold):g}): too strong to polygonise")
        self.first, self.last = _lattice_box(self.centres, self.radii, self.cell)

    def add(self, values: np.ndarray, lo, index: int, sign: int = 1) -> None:
        """Add (sign −1: take away) live blob `index`'s share into `values`, whose first point is lo."""
        add_share(values, lo, self.centres[index], self.radii[index], self.strengths[index] * self.scale,
                  self.cell, self.first[index], self.last[index], sign)

    def __call__(self, lo, hi) -> np.ndarray:
        lo = np.asarray(lo, dtype=np.int64)
        hi = np.asarray(hi, dtype=np.int64)
        values = np.zeros(tuple(int(n) for n in hi - lo + 1), dtype=np.int64)
        for b in np.flatnonzero(((self.last >= lo) & (self.first <= hi)).all(axis=1)):
            self.add(values, lo, b)
        return values


def add_share(values: np.ndarray, lo, centre, radius: float, scaled: float, cell: float, first, last,
              sign: int = 1) -> None:
    """Add one blob's `contribution` (sign −1: take it away) into `values` (first point lo), clipped."""
    f = np.maximum(first, lo)
    l = np.minimum(last, np.asarray(lo) + values.shape - 1)
    if (l < f).any():
        return
    share = contribution(centre, radius, scaled, cell, f, l)
    a, z = f - lo, l - lo + 1
    target = values[a[0]:z[0], a[1]:z[1], a[2]:z[2]]
    if sign > 0:
        target += share
    else:
        target -= share


def sample_grid(centres, radii, strengths, resolution: int = RESOLUTION, threshold: float = THRESHOLD
                ) -> tuple[np.ndarray, np.ndarray, float] | None:
    """The summed field on the polygonisation grid: (values, origin, cell) or None.

    values (nx, ny, nz) float64 is the field at origin + (i, j, k) · cell, the
    points of `lattice`'s box, as the polygonisation sums it (each blob's share
    rounded to a multiple of threshold / 2^FIELD_BITS); None when no blob has
    a positive strength and radius (there is no surface).
    """
    threshold = _check_threshold(threshold)
    grid = lattice(centres, radii, strengths, resolution)
    if grid is None:
        return None
    cell, lo, hi = grid
    c, r, s = _blob_arrays(centres, radii, strengths)
    field = LatticeField(c, r, s, cell, threshold)
    return field(lo, hi) / field.scale, lo * cell, cell


# -- polygonisation -------------------------------------------------------------------------
def polygonise_blobs(centres, radii, strengths, resolution: int = RESOLUTION,
                     threshold: float = THRESHOLD) -> Geometry:
    """The surface where the blobs' summed field equals `threshold`, as one welded mesh.

    centres (B, 3), radii (B,), strengths (B,) in, in one coordinate system;
    a Geometry out in the same coordinates: vertices (K, 3) and triangles
    (M, 3), counter-clockwise seen from outside, closed, marched on the
    lattice of `lattice` (at most `resolution` cells along the longest side
    of the blobs' bounding box, 2 to 256) at level `threshold` (> 0). Blobs
    whose fields overlap blend into one surface; an empty Geometry when the
    field nowhere exceeds the threshold. Always the same mesh, array for
    array, as `BlobSurfaces.polygonise` gives for these blobs.
    """
    threshold = _check_threshold(threshold)
    c, r, s = _blob_arrays(centres, radii, strengths)
    grid = lattice(c, r, s, resolution)
    if grid is None:
        return _empty()
    cell, lo, hi = grid
    surface = LatticeSurface(cell, LEVEL)
    surface.build(LatticeField(c, r, s, cell, threshold)(lo, hi), lo)
    return surface.geometry()


class _Kept:
    """One polygonisation kept by `BlobSurfaces`: its blobs, lattice, surface and (if small) field."""

    __slots__ = ("centres", "radii", "strengths", "threshold", "cell", "lo", "hi", "surface", "field", "flo")

    def __init__(self, c, r, s, threshold, cell, lo, hi, surface, field, flo) -> None:
        self.centres, self.radii, self.strengths = c, r, s
        self.threshold, self.cell, self.lo, self.hi, self.surface = threshold, cell, lo, hi, surface
        self.field, self.flo = field, flo  # int64 samples of points flo.., or None

    def read(self, lo, hi) -> np.ndarray:
        """The kept field at points lo..hi; 0 beyond what is kept (beyond the blobs' box: below the level)."""
        fhi = self.flo + self.field.shape - 1
        if (lo >= self.flo).all() and (hi <= fhi).all():
            a, z = lo - self.flo, hi - self.flo + 1
            return self.field[a[0]:z[0], a[1]:z[1], a[2]:z[2]]
        out = np.zeros(tuple(int(n) for n in hi - lo + 1), dtype=np.int64)
        f, l = np.maximum(lo, self.flo), np.minimum(hi, fhi)
        if (l >= f).all():
            a, z, c, d = f - lo, l - lo + 1, f - self.flo, l - self.flo + 1
            out[a[0]:z[0], a[1]:z[1], a[2]:z[2]] = self.field[c[0]:d[0], c[1]:d[1], c[2]:d[2]]
        return out

    def follow(self, field: LatticeField, changed: np.ndarray, c, r, s, lo, hi) -> None:
        """Bring the kept field to the new blobs (old shares of the changed ones out, new ones in),
        and widen it to cover the blobs' box lo..hi; or drop it when that would exceed `FIELD_KEPT`."""
        if self.field is None:
            return
        scale, cell = field.scale, self.cell
        old_first, old_last = _lattice_box(self.centres, self.radii, cell)
        new_first, new_last = _lattice_box(c, r, cell)
        for b in np.flatnonzero(changed):
            if self.radii[b] > 0.0:
                add_share(self.field, self.flo, self.centres[b], self.radii[b], self.strengths[b] * scale, cell,
                          old_first[b], old_last[b], -1)
            if r[b] > 0.0:
                add_share(self.field, self.flo, c[b], r[b], s[b] * scale, cell, new_first[b], new_last[b])
        fhi = self.flo + self.field.shape - 1
        if (lo >= self.flo).all() and (hi <= fhi).all():
            return
        wlo = np.where(lo < self.flo, lo - FIELD_MARGIN, self.flo)  # wider only where it has to be
        whi = np.where(hi > fhi, hi + FIELD_MARGIN, fhi)
        if float(np.prod(whi - wlo + 1)) > FIELD_KEPT:
            self.field = None
            return
        wide = np.zeros(tuple(int(n) for n in whi - wlo + 1), dtype=np.int64)
        a, z = self.flo - wlo, fhi - wlo + 1
        wide[a[0]:z[0], a[1]:z[1], a[2]:z[2]] = self.field
        for blo, bhi in _around(self.flo, fhi, wlo, whi):  # the new points: summed afresh
            part = field(blo, bhi)
            a, z = blo - wlo, bhi - wlo + 1
            wide[a[0]:z[0], a[1]:z[1], a[2]:z[2]] = part
        self.field, self.flo = wide, wlo


def _around(lo, hi, wlo, whi) -> list[tuple[np.ndarray, np.ndarray]]:
    """Boxes covering the points of wlo..whi that are not in lo..hi (which lies within it), at most six."""
    out = []
    inner_lo, inner_hi = wlo.copy(), whi.copy()
    for d in range(3):
        if wlo[d] < lo[d]:
            blo, bhi = inner_lo.copy(), inner_hi.copy()
            bhi[d] = lo[d] - 1
            out.append((blo, bhi))
        if whi[d] > hi[d]:
            blo, bhi = inner_lo.copy(), inner_hi.copy()
            blo[d] = hi[d] + 1
            out.append((blo, bhi))
        inner_lo[d], inner_hi[d] = lo[d], hi[d]
    return out


def _clusters(boxes: list[tuple[np.ndarray, np.ndarray]]) -> list[tuple[np.ndarray, np.ndarray]]:
    """Boxes of changed points merged until each can be re-marched on its own.

    Two boxes are kept apart only when, along some axis, a gap of at least
    two points separates them: then the cubes re-marched for one (a point
    beyond it on every side) touch no point the other changed.
    """
    out = [(a.copy(), b.copy()) for a, b in boxes]
    merged = True
    while merged:
        merged = False
        for x in range(len(out)):
            for y in range(x + 1, len(out)):
                (a, b), (c, d) = out[x], out[y]
                if ((c <= b + 1) & (a <= d + 1)).all():
                    out[x] = (np.minimum(a, c), np.maximum(b, d))
                    del out[y]
                    merged = True
                    break
            if merged:
                break
    return out


class BlobSurfaces:
    """Polygonisations of blobs kept to follow their change (thesis §3.4.4): one cast's memory.

    `polygonise(centres, radii, strengths, resolution, threshold)` returns
    what `polygonise_blobs` would, array for array. When the blobs are as
    many, on the same lattice, as in a polygonisation it keeps, it works
    following change: the kept field loses the shares of the blobs that
    changed and gains their new ones, only within their reach; the cubes
    with a corner there (around each changed blob's old and new place) are
    marched again; every other triangle and vertex is reused. When no blob
    changed, it returns the very Geometry it returned before.

    Memory: up to `capacity` polygonisations (a cast reached with several
    sets of blobs in one frame keeps one for each), the least recently used
    dropped first. Each holds its mesh (shared with the Geometry handed
    out), one int64 key per vertex and per triangle, and its field when that
    has at most `FIELD_KEPT` samples (beyond, the field around the changed
    blobs is summed afresh from all the blobs, to the same integers).

    `marched`: the cubes marched by the last call (0 when nothing changed);
    `followed`: whether the last call updated a kept polygonisation.
    """

    __slots__ = ("capacity", "kept", "marched", "followed")

    def __init__(self, capacity: int = SURFACES_KEPT) -> None:
        self.capacity = int(capacity)
        self.kept: list[_Kept] = []   # least recently used first
        self.marched = 0
        self.followed = False

    def polygonise(self, centres, radii, strengths, resolution: int = RESOLUTION,
                   threshold: float = THRESHOLD) -> Geometry:
        threshold = _check_threshold(threshold)
        c, r, s = (a.copy() for a in _blob_arrays(centres, radii, strengths))  # kept: the caller's may change
        self.marched, self.followed = 0, False
        grid = lattice(c, r, s, resolution)
        if grid is None:
            return _empty()
        cell, lo, hi = grid
        best, best_cost, best_boxes, best_changed = None, FOLLOW_LIMIT * float(np.prod(hi - lo + 1)), None, None
        for kept in reversed(self.kept):
            if kept.cell != cell or kept.threshold != threshold or len(kept.radii) != len(r):
                continue
            changed = (kept.centres != c).any(axis=1) | (kept.radii != r) | (kept.strengths != s)
            if not changed.any():
                self._touch(kept)
                return kept.surface.geometry()
            # the points whose field changed, within the grids of then and now (beyond both the
            # field is below the level next to every point of the surface: nothing to march there)
            ulo, uhi = np.minimum(kept.lo, lo), np.maximum(kept.hi, hi)
            boxes = []
            for cs, rs in ((kept.centres, kept.radii), (c, r)):
                live = changed & (rs > 0.0)
                first, last = _lattice_box(cs[live], rs[live], cell)
                first, last = np.maximum(first, ulo), np.minimum(last, uhi)
                boxes += [(f, l) for f, l in zip(first, last) if (f <= l).all()]
            clusters = _clusters(boxes)
            cost = sum(float(np.prod(b - a + 3)) for a, b in clusters)
            if cost <= best_cost:
                best, best_cost, best_boxes, best_changed = kept, cost, clusters, changed
        field = LatticeField(c, r, s, cell, threshold)
        if best is not None:
            best.follow(field, best_changed, c, r, s, lo, hi)
            sample = best.read if best.field is not None else field
            surface, marched = best.surface, 0
            for a, b in best_boxes:
                if not surface.update(sample, a, b):
                    break
                marched += surface.marched
            else:
                best.centres, best.radii, best.strengths, best.lo, best.hi = c, r, s, lo, hi
                self._touch(best)
                self.marched, self.followed = marched, True
                return surface.geometry()
            self.kept.remove(best)  # could not follow (beyond the keys' span): made afresh below
        values = field(lo, hi)
        surface = LatticeSurface(cell, LEVEL)
        surface.build(values, lo)
        self.marched = surface.marched
        if self.capacity > 0:
            kept_field = values if values.size <= FIELD_KEPT else None
            self.kept.append(_Kept(c, r, s, threshold, cell, lo, hi, surface, kept_field, lo))
            del self.kept[:-self.capacity]
        return surface.geometry()

    def _touch(self, kept: _Kept) -> None:
        self.kept.remove(kept)
        self.kept.append(kept)


# -- the primitive --------------------------------------------------------------------------
class BlobGeometry(Geometry):
    """A lone blob's mesh, built when first asked for, carrying the blob itself.

    `centre` (3,), `radius` and `strength` are the blob's, in its local
    coordinates; the vertices and faces (its own field polygonised, a sphere
    of radius `iso_radius(radius, strength, threshold)`) are computed only
    when `vertices`, `faces`, `face_offsets`, `face_indices`, `triangles` or `face_count`
    is first read. So a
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
        self._faces = self._offsets = self._indices = self._triangles = self._triangle_faces = None
        self.colours = None
        self._built = False

    def _build(self) -> None:
        g = polygonise_blobs(self.centre[None, :], [self.radius], [self.strength],
                             self.resolution, self.threshold)
        Geometry.vertices.__set__(self, g.vertices)
        Geometry._faces.__set__(self, None)
        Geometry._offsets.__set__(self, g.face_offsets)
        Geometry._indices.__set__(self, g.face_indices)
        Geometry._triangles.__set__(self, g.triangles)
        Geometry._triangle_faces.__set__(self, None)
        self._built = True

    @property
    def polygonised(self) -> bool:
        """Whether this lone blob's surface was made (on first reading it; a cast of blobs never does)."""
        return self._built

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
    def face_offsets(self) -> np.ndarray:
        if not self._built:
            self._build()
        return Geometry.face_offsets.fget(self)

    @property
    def face_indices(self) -> np.ndarray:
        if not self._built:
            self._build()
        return Geometry.face_indices.fget(self)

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
    together, by marching cubes on a grid of at most 64 cells along the
    longest side of their bounding box; when only some of them move, only
    the surface around those is made again.
    """

    name = "blob"
    thesis = "§2.4.2"
    example = """\
def pair
    blob(<0, 0, 0>, 1, 1);
    blob(<1.2, 0, 0>, 1, 1);
end;
pair cast to mesh;
"""
    role = "surface"
    volatile = False
    params = (Param("c", "point", default=(0.0, 0.0, 0.0), unit="scene units"), Param("radius", default=1.0, low=0.0, unit="scene units"),
              Param("strength", default=1.0))

    def build(self, args: tuple, settings: BuildSettings) -> BlobGeometry:
        centre, radius, strength = args
        c = np.asarray(centre, dtype=np.float64)
        if not (np.isfinite(c).all() and math.isfinite(radius) and math.isfinite(strength)):
            raise CharliEvaluationError("blob: the centre, radius and strength must be finite numbers")
        if radius < 0.0:
            raise CharliEvaluationError(f"blob: the radius cannot be negative, not {radius:g}")
        if max(radius, float(np.abs(c).max())) > LARGEST:  # (its lattice's extent would overflow)
            raise CharliEvaluationError(f"blob: the centre and radius must be at most {LARGEST:g} in size, "
                                        f"not {max(radius, float(np.abs(c).max())):g}")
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
