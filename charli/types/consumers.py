"""Primitives that consume models (thesis §4.5.2): metamorphosis and lathe.

In: the geometry of models passed as parameters — the kernel traverses each
model into a secondary realisation and hands over its pieces (a `Geometry`,
or a list of `Geometry` or of (Geometry, 4x4 matrix) pairs in the consuming
primitive's coordinates) — and the primitive's numeric arguments. Out: a new
`Geometry`, vertices read-only like every built geometry.

    morph(a, b, t, samples)        metamorphosis between two meshes of any topology
    radial_samples(g, directions)  a mesh as a radial function on a common sphere of directions
    lathe(profile, segments)       a profile in the XY plane revolved about the Y axis
    Morph, Lathe                   the `morph(model_a, model_b, t)` and `lathe(profile, segments)`
                                   primitives; the kernel calls `build_from(models, args, settings)`

Morph correspondence, with its reasons. Two models rarely share a topology
(a cube of 8 vertices, a torus, a blob creature of 20,000 triangles), so
neither is deformed into the other directly; both are resampled onto one
common mesh, a geodesic sphere of `samples` directions (an icosphere, 2,562
directions by default), and the samples blend vertex by vertex:

- each model's centre c is the area-weighted centroid of its surface;
- along each direction d of the sphere a ray is cast from c, and the
  model's sample is the *farthest* point where the ray meets its triangles,
  c + r(d)·d (the envelope seen from the centre). So every sample lies on
  the model's surface, and a model that is star-shaped about its centre
  (anything convex, most organic shapes, vases) is reproduced up to the
  sampling density: sharp edges are bevelled at about the spacing of the
  directions (4° at 2,562, 2° at 10,242);
- directions whose ray misses the model (an open surface, the hole of a
  torus) get radii interpolated from the directions around them (a harmonic
  fill over the sphere's edges), so the surface stays closed;
- at parameter t each sample is (1 − t)(c_A + r_A(d)·d) + t(c_B + r_B(d)·d)
  = c(t) + ((1 − t) r_A(d) + t r_B(d))·d: a radial function about the
  blended centre at every t, so an in-between shape never folds through
  itself, and the shape travels from A's place to B's;
- t is clamped to [0, 1]; t = 0 gives the resampled A (its vertices on A's
  surface), t = 1 the resampled B. Concavities hidden from the centre (the
  inside of a cup seen from its middle, a torus's hole) are filled over:
  the price of a correspondence that needs no common topology.

The resampling of a model depends only on its geometry, so it is kept (for
the last `RADIAL_CACHE_SIZE` geometries) and an animated t only re-blends.

Lathe: see `lathe`.
"""

from __future__ import annotations

import math
from collections import OrderedDict

import numpy as np

from ..errors import CharliEvaluationError
from .base import BuildSettings, Geometry, Param, Primitive
from . import polygons
from .conversions import DEFAULT_TOLERANCE, place_vertices, weld_polygons

DEFAULT_SAMPLES = 2562
"""Sample directions of a morph by default: the icosphere of subdivision level 4."""

MAX_SAMPLES = 163842
"""The finest sphere of directions (icosphere level 7)."""

RADIAL_CACHE_SIZE = 16
"""How many models' radial resamplings a process keeps, most recent first."""

DEFAULT_SEGMENTS = 24
MAX_SEGMENTS = 4096
"""Segments around a lathe by default, and at most."""

MAX_LATHE_VERTICES = 4_000_000
"""The most vertices (profile points × segments) one lathe may make."""


# -- geometry helpers -----------------------------------------------------------------------
def _frozen(v: np.ndarray) -> np.ndarray:
    v = np.ascontiguousarray(v, dtype=np.float64).reshape(-1, 3)
    v.flags.writeable = False
    return v


_place = place_vertices  # (N, 3) vertices carried by a matrix: charli.types.conversions


def _pieces(item) -> list[tuple[Geometry, np.ndarray | None]]:
    """A model's geometry as (Geometry, matrix or None) pieces: a Geometry, a (Geometry,
    matrix) pair, or a list/tuple of either."""
    if isinstance(item, Geometry):
        return [(item, None)]
    if (isinstance(item, tuple) and len(item) == 2 and isinstance(item[0], Geometry)
            and not isinstance(item[1], Geometry)):
        return [(item[0], item[1])]
    if isinstance(item, (list, tuple)):
        out: list = []
        for sub in item:
            out.extend(_pieces(sub))
        return out
    raise TypeError(f"expected a Geometry, a (Geometry, matrix) pair or a list of them, not {item!r}")


def merge_surfaces(item) -> Geometry:
    """A model's surface pieces placed by their matrices and merged into one triangle Geometry
    (not welded: the morph needs only the triangles). Lines are dropped."""
    vs, fs, offset = [], [], 0
    for g, m in _pieces(item):
        tris = g.triangles
        if len(tris) == 0:
            continue
        v = _place(g.vertices, m)
        if m is not None and np.linalg.det(np.asarray(m, dtype=np.float64)[:3, :3]) < 0.0:
            tris = tris[:, ::-1]
        vs.append(v)
        fs.append(tris + offset)
        offset += len(v)
    if not vs:
        return Geometry.from_triangles(_frozen(np.zeros((0, 3))), np.zeros((0, 3), dtype=np.int64))
    return Geometry.from_triangles(_frozen(np.concatenate(vs)), np.concatenate(fs))


def _signed_volume(vertices: np.ndarray, tris: np.ndarray) -> float:
    if len(tris) == 0:
        return 0.0
    a, b, c = vertices[tris[:, 0]], vertices[tris[:, 1]], vertices[tris[:, 2]]
    return float(np.einsum("ij,ij->i", a, np.cross(b, c)).sum() / 6.0)


# -- the sphere of directions ---------------------------------------------------------------
_SPHERES: dict[int, tuple[np.ndarray, np.ndarray]] = {}


def sphere_directions(samples: int = DEFAULT_SAMPLES) -> tuple[np.ndarray, np.ndarray]:
    """(directions (S, 3), triangles (F, 3)): the smallest icosphere with at least `samples`
    vertices (12, 42, 162, 642, 2,562, 10,242, 40,962 or 163,842), unit vectors, faces
    counter-clockwise seen from outside. Read-only, shared."""
    samples = int(samples)
    if samples > MAX_SAMPLES:
        raise CharliEvaluationError(f"morph: at most {MAX_SAMPLES:,} samples, not {samples:,}")
    level = 0
    while 10 * 4 ** level + 2 < samples:
        level += 1
    if level not in _SPHERES:
        import trimesh

        ico = trimesh.creation.icosphere(subdivisions=level)
        d = np.array(ico.vertices, dtype=np.float64)
        d /= np.linalg.norm(d, axis=1, keepdims=True)
        f = np.array(ico.faces, dtype=np.int64)
        if _signed_volume(d, f) < 0.0:
            f = f[:, ::-1].copy()
        d.flags.writeable = False
        f.flags.writeable = False
        _SPHERES[level] = (d, f)
    return _SPHERES[level]


# -- radial resampling ----------------------------------------------------------------------
def surface_centroid(vertices: np.ndarray, tris: np.ndarray) -> np.ndarray:
    """The area-weighted centroid (3,) of triangles; the vertex mean when they have no area."""
    if len(tris):
        a, b, c = vertices[tris[:, 0]], vertices[tris[:, 1]], vertices[tris[:, 2]]
        area = np.linalg.norm(np.cross(b - a, c - a), axis=1)
        total = float(area.sum())
        if total > 0.0 and math.isfinite(total):
            return ((a + b + c) / 3.0 * area[:, None]).sum(axis=0) / total
        return vertices[np.unique(tris)].mean(axis=0)
    return vertices.mean(axis=0) if len(vertices) else np.zeros(3)


def _candidate_pairs(p0, p1, p2, directions) -> tuple[np.ndarray, np.ndarray]:
    """(triangle, direction) index pairs whose ray may meet the triangle: the directions
    inside a cap around the triangle's corners as seen from the origin."""
    from scipy.spatial import cKDTree

    n_dirs = len(directions)
    normal = np.cross(p1 - p0, p2 - p0)
    reach = np.linalg.norm(normal, axis=1) * np.maximum.reduce([np.linalg.norm(p, axis=1) for p in (p0, p1, p2)])
    # a triangle whose plane passes through the centre is seen edge-on: no ray meets it
    seen = np.abs((normal * p0).sum(axis=1)) > 1e-12 * reach
    with np.errstate(invalid="ignore", divide="ignore"):
        u = [p / np.linalg.norm(p, axis=1, keepdims=True) for p in (p0, p1, p2)]
        m = u[0] + u[1] + u[2]
        m_len = np.linalg.norm(m, axis=1)
        mid = m / m_len[:, None]
        cos_r = np.minimum.reduce([(ui * mid).sum(axis=1) for ui in u])
    ok = seen & np.isfinite(cos_r) & (m_len > 1e-9) & (cos_r > 1e-6)
    wide = np.flatnonzero(seen & ~ok)  # a cap of a hemisphere or more: try every direction
    tri_parts, dir_parts = [], []
    if len(wide):
        tri_parts.append(np.repeat(wide, n_dirs))
        dir_parts.append(np.tile(np.arange(n_dirs), len(wide)))
    good = np.flatnonzero(ok)
    if len(good):
        chord = np.sqrt(np.maximum(2.0 - 2.0 * cos_r[good], 0.0)) * (1.0 + 1e-6) + 1e-9
        tree = cKDTree(directions)
        hits = tree.query_ball_point(mid[good], chord)
        lengths = np.fromiter(map(len, hits), dtype=np.int64, count=len(good))
        if lengths.sum():
            from itertools import chain

            tri_parts.append(np.repeat(good, lengths))
            dir_parts.append(np.fromiter(chain.from_iterable(hits), dtype=np.int64, count=int(lengths.sum())))
    if not tri_parts:
        return np.zeros(0, dtype=np.int64), np.zeros(0, dtype=np.int64)
    return np.concatenate(tri_parts), np.concatenate(dir_parts)


def _farthest_hits(vertices: np.ndarray, tris: np.ndarray, centre: np.ndarray,
                   directions: np.ndarray) -> np.ndarray:
    """(S,) the farthest distance along each unit direction from `centre` at which the ray
    meets a triangle (Möller–Trumbore), NaN where it meets none."""
    v = vertices - centre
    p0, p1, p2 = v[tris[:, 0]], v[tris[:, 1]], v[tris[:, 2]]
    far = np.full(len(directions), -np.inf)
    ti, di = _candidate_pairs(p0, p1, p2, directions)
    step = 1 << 18  # pairs at a time: about 60 MB of temporaries
    for start in range(0, len(ti), step):
        t, d = ti[start:start + step], directions[di[start:start + step]]
        a = p0[t]
        e1, e2 = p1[t] - a, p2[t] - a
        pvec = np.cross(d, e2)
        det = (e1 * pvec).sum(axis=1)
        scale = np.linalg.norm(e1, axis=1) * np.linalg.norm(e2, axis=1)
        good = np.abs(det) > 1e-12 * scale
        with np.errstate(divide="ignore", invalid="ignore"):
            inv = np.where(good, 1.0 / det, 0.0)
            tvec = -a
            bu = (tvec * pvec).sum(axis=1) * inv
            qvec = np.cross(tvec, e1)
            bv = (d * qvec).sum(axis=1) * inv
            dist = (e2 * qvec).sum(axis=1) * inv
        eps = 1e-9
        hit = good & (bu >= -eps) & (bv >= -eps) & (bu + bv <= 1.0 + eps) & (dist > 0.0)
        np.maximum.at(far, di[start:start + step][hit], dist[hit])
    far[~np.isfinite(far)] = np.nan
    return far


def _harmonic_fill(values: np.ndarray, faces: np.ndarray) -> np.ndarray:
    """NaN entries of per-vertex values replaced by the harmonic interpolation (each the mean
    of its edge neighbours) of the known ones; all zeros when none is known."""
    missing = np.isnan(values)
    if not missing.any():
        return values
    if missing.all():
        return np.zeros_like(values)
    from scipy.sparse import coo_matrix
    from scipy.sparse.linalg import spsolve

    n = len(values)
    e = faces[:, [0, 1, 1, 2, 2, 0]].reshape(-1, 2)
    e = np.unique(np.sort(e, axis=1), axis=0)
    rows = np.concatenate([e[:, 0], e[:, 1]])
    cols = np.concatenate([e[:, 1], e[:, 0]])
    adjacency = coo_matrix((np.ones(len(rows)), (rows, cols)), shape=(n, n)).tocsr()
    degree = np.asarray(adjacency.sum(axis=1)).reshape(-1)
    unknown = np.flatnonzero(missing)
    known = np.flatnonzero(~missing)
    from scipy.sparse import diags

    a_uu = diags(degree[unknown]) - adjacency[unknown][:, unknown]
    rhs = adjacency[unknown][:, known] @ values[known]
    out = values.copy()
    out[unknown] = np.atleast_1d(spsolve(a_uu.tocsc(), rhs))
    return out


def radial_samples(g: Geometry, directions: np.ndarray, faces: np.ndarray | None = None
                   ) -> tuple[np.ndarray, np.ndarray]:
    """A mesh as a radial function: (centre (3,), radii (S,)).

    centre is the area-weighted centroid of g's triangles; radii[k] is the
    farthest distance from it along the unit vector directions[k] at which
    the ray meets a triangle of g. Directions that miss get radii harmonically
    interpolated over `faces` (the sphere's triangles; without them, 0). A
    geometry with no triangles gives its vertex mean and radii 0.
    """
    vertices = np.asarray(g.vertices, dtype=np.float64).reshape(-1, 3)
    tris = np.asarray(g.triangles, dtype=np.int64).reshape(-1, 3)
    centre = surface_centroid(vertices, tris)
    if len(tris) == 0:
        return centre, np.zeros(len(directions))
    radii = _farthest_hits(vertices, tris, centre, np.asarray(directions, dtype=np.float64))
    if faces is not None:
        radii = _harmonic_fill(radii, np.asarray(faces))
    return centre, np.nan_to_num(radii, nan=0.0)


_RADIAL_CACHE: OrderedDict = OrderedDict()


def _cached_radial(item, directions, faces) -> tuple[np.ndarray, np.ndarray]:
    """radial_samples of a model (a Geometry or pieces), remembered for the last
    RADIAL_CACHE_SIZE models. Keyed on the identity of the pieces' geometries (geometry is
    read-only once built) and their matrices; an entry holds the geometries themselves, so
    their ids cannot be reused by other objects while it lives."""
    pieces = _pieces(item)
    key = (len(directions), *((id(g), None if m is None else np.asarray(m, dtype=np.float64).tobytes())
                              for g, m in pieces))
    hit = _RADIAL_CACHE.get(key)
    if hit is not None and len(hit[0]) == len(pieces) and all(a is g for a, (g, _) in zip(hit[0], pieces)):
        _RADIAL_CACHE.move_to_end(key)
        return hit[1], hit[2]
    g = pieces[0][0] if len(pieces) == 1 and pieces[0][1] is None else merge_surfaces(pieces)
    centre, radii = radial_samples(g, directions, faces)
    _RADIAL_CACHE[key] = (tuple(g for g, _ in pieces), centre, radii)
    while len(_RADIAL_CACHE) > RADIAL_CACHE_SIZE:
        _RADIAL_CACHE.popitem(last=False)
    return centre, radii


def morph(a, b, t: float, samples: int = DEFAULT_SAMPLES) -> Geometry:
    """The shape a fraction t of the way from mesh a to mesh b (metamorphosis).

    a, b: surface geometries of any topology, in the same coordinates: each a
    Geometry, or a list of Geometry or (Geometry, 4x4 matrix) pieces, merged
    (their triangles are used; lines are ignored). t: 0 gives a, 1 gives b,
    clamped to [0, 1]. samples: the number of sample directions (the smallest
    icosphere with at least that many vertices is used, default 2,562).
    Out: a closed triangle mesh with the icosphere's topology (the same
    vertices and faces for every t, so an animated morph keeps its vertex
    numbering), faces counter-clockwise seen from outside. The correspondence
    is radial resampling about each shape's centroid (module docstring); it
    is cached per input, so animating t alone costs one blend.
    """
    t = float(t)
    if not math.isfinite(t):
        raise CharliEvaluationError(f"morph: t must be a finite number, not {t!r}")
    t = min(1.0, max(0.0, t))
    directions, faces = sphere_directions(samples)
    ca, ra = _cached_radial(a, directions, faces)
    cb, rb = _cached_radial(b, directions, faces)
    centre = (1.0 - t) * ca + t * cb
    radii = (1.0 - t) * ra + t * rb
    vertices = centre + radii[:, None] * directions
    return Geometry.from_triangles(_frozen(vertices), faces)


# -- lathe ----------------------------------------------------------------------------------
def _profiles(item, tol: float) -> list[tuple[np.ndarray, bool]]:
    """The (x, y) profiles of a model's pieces: each line an open chain (closed when it ends
    where it starts), each face a closed loop; open chains that meet end to end are joined."""
    open_parts: list[np.ndarray] = []
    loops: list[np.ndarray] = []

    def clean(points: np.ndarray) -> np.ndarray:
        keep = np.ones(len(points), dtype=bool)
        keep[1:] = np.linalg.norm(np.diff(points, axis=0), axis=1) > tol
        return points[keep]

    for g, m in _pieces(item):
        v = _place(g.vertices, m)[:, :2]
        for line in g.lines:
            pts = clean(v[list(line)])
            if len(pts) >= 4 and np.linalg.norm(pts[-1] - pts[0]) <= tol:
                loops.append(pts[:-1])
            elif len(pts) >= 2:
                open_parts.append(pts)
        for face in (g.faces if len(g.triangles) else ()):
            pts = clean(v[list(face)])
            if len(pts) >= 2 and np.linalg.norm(pts[-1] - pts[0]) <= tol:
                pts = pts[:-1]
            if len(pts) >= 3:
                loops.append(pts)
    profiles = [(p, True) for p in loops]
    profiles.extend(_chain(open_parts, tol))
    return profiles


def _chain(parts: list[np.ndarray], tol: float) -> list[tuple[np.ndarray, bool]]:
    """Open polylines joined where exactly two of them meet end to end (reversing some);
    returns (points, closed) chains."""
    if not parts:
        return []

    def key(p: np.ndarray) -> tuple:
        return tuple(np.round(p / tol).astype(np.int64).tolist())

    ends: dict[tuple, list[tuple[int, int]]] = {}
    keys = []
    for i, p in enumerate(parts):
        k0, k1 = key(p[0]), key(p[-1])
        keys.append((k0, k1))
        ends.setdefault(k0, []).append((i, 0))
        ends.setdefault(k1, []).append((i, 1))
    used = [False] * len(parts)
    # chains with a real end (not exactly two pieces meeting there) start from it; the rest are loops
    order = sorted(range(len(parts)), key=lambda i: len(ends[keys[i][0]]) == 2 and len(ends[keys[i][1]]) == 2)
    chains = []
    for i in order:
        if used[i]:
            continue
        used[i] = True
        k0, k1 = keys[i]
        if len(ends[k0]) == 2 and len(ends[k1]) != 2:
            pieces, start, current = [parts[i][::-1]], k1, k0
        else:
            pieces, start, current = [parts[i]], k0, k1
        while len(ends[current]) == 2 and current != start:
            nxt = [(j, e) for j, e in ends[current] if not used[j]]
            if not nxt:
                break
            j, e = nxt[0]
            used[j] = True
            pts = parts[j] if e == 0 else parts[j][::-1]
            pieces.append(pts[1:])
            current = keys[j][1] if e == 0 else keys[j][0]
        pts = np.concatenate(pieces)
        closed = current == start and len(pts) >= 4
        if closed:
            pts = pts[:-1]
        chains.append((pts, closed))
    return chains


def _revolve(pts: np.ndarray, closed: bool, segments: int, tol: float
             ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Vertices and packed faces (offsets, indices) of one (x, y) profile revolved about Y: a
    quad between each two rings, a triangle where one of its edges lies on the axis. The
    outside is on the right of the profile's direction of travel, seen from +Z."""
    x = np.where(pts[:, 0] <= tol, 0.0, pts[:, 0])
    y = pts[:, 1]
    on_axis = x == 0.0
    theta = np.arange(segments) * (2.0 * math.pi / segments)
    c, s = np.cos(theta), -np.sin(theta)  # counter-clockwise seen from above, from +X
    counts = np.where(on_axis, 1, segments)
    base = np.concatenate([[0], np.cumsum(counts)[:-1]])
    ring = np.stack([x[:, None] * c[None, :], np.broadcast_to(y[:, None], (len(x), segments)),
                     x[:, None] * s[None, :]], axis=-1)                   # (P, S, 3)
    vertices = np.concatenate([ring[i, :1] if on_axis[i] else ring[i] for i in range(len(x))])
    j = np.arange(segments)
    index = np.where(on_axis[:, None], base[:, None], base[:, None] + j[None, :])  # (P, S)
    i0 = np.arange(len(x) if closed else len(x) - 1)
    i1 = (i0 + 1) % len(x)
    a, b = index[i0], np.roll(index[i0], -1, axis=1)       # (i, j), (i, j+1)
    d, cc = index[i1], np.roll(index[i1], -1, axis=1)      # (i+1, j), (i+1, j+1)
    quads = np.stack([a, b, cc, d], axis=-1).reshape(-1, 4)
    offsets, indices = polygons.uniform(quads)
    offsets, indices, _ = polygons.drop_repeats(offsets, indices)
    return vertices, offsets, indices


def _outward_open(pts: np.ndarray) -> np.ndarray:
    """An open profile directed so its surface faces away from the axis (area-weighted),
    or, when it is flat across (a disc, an annulus), faces up."""
    xm = 0.5 * (pts[1:, 0] + pts[:-1, 0])
    dx, dy = np.diff(pts[:, 0]), np.diff(pts[:, 1])
    radial = float((xm * dy).sum())          # right of travel is (dy, -dx)
    upward = float((xm * -dx).sum())
    scale = float((xm * np.hypot(dx, dy)).sum())
    if radial < -1e-9 * scale or (abs(radial) <= 1e-9 * scale and upward < 0.0):
        return pts[::-1]
    return pts


def lathe(profile, segments: int = DEFAULT_SEGMENTS) -> Geometry:
    """A profile revolved about the Y axis: a surface of revolution (a vase, a bowl, a ring).

    profile: a Geometry (or a list of Geometries or (Geometry, matrix)
    pairs) whose lines, and polygon faces, lie in the XY plane: x is the
    distance from the Y axis (>= 0; z is ignored), y the height. Lines that
    meet end to end are joined into one profile; a line that ends where it
    starts, and each polygon, is a closed loop. segments: the number of
    steps around (3 to 4096), the ring starting on +X and running
    counter-clockwise seen from above, like the shipped round primitives.

    Out: one welded mesh of quads (a triangle where a quad's edge lies on the
    axis), one band of `segments` faces per profile segment. A profile point on the axis (x = 0)
    becomes one vertex, so a profile whose two ends touch the axis makes a
    closed (watertight) solid, as does a closed loop (a ring, like a torus).
    Orientation: a closed solid faces outwards (positive volume) whichever
    way its profile runs; an open surface faces away from the axis (its
    area-weighted normal points outwards), or up when it is flat across (a
    disc). Segments lying on the axis add nothing.
    """
    try:
        n = int(round(float(segments)))
    except (TypeError, ValueError, OverflowError):
        raise CharliEvaluationError(f"lathe: segments must be a whole number, not {segments!r}") from None
    if not 3 <= n <= MAX_SEGMENTS:
        raise CharliEvaluationError(f"lathe: segments must be from 3 to {MAX_SEGMENTS}, not {n}")
    pieces = _pieces(profile)
    extent = max([float(np.max(np.abs(g.vertices))) for g, _ in pieces if len(g.vertices)] + [1.0])
    tol = 1e-9 * extent
    profiles = _profiles(profile, tol)
    total = sum(len(pts) for pts, _ in profiles) * n
    if total > MAX_LATHE_VERTICES:
        raise CharliEvaluationError(f"lathe: {total:,} vertices would be more than the {MAX_LATHE_VERTICES:,} "
                                    f"allowed (fewer segments, or a simpler profile)")
    all_v, all_o, all_i, offset, corner = [], [np.zeros(1, dtype=np.int64)], [], 0, 0
    for pts, closed in profiles:
        if not np.isfinite(pts).all():
            raise CharliEvaluationError("lathe: the profile has non-finite coordinates")
        if float(pts[:, 0].min()) < -tol:
            raise CharliEvaluationError(
                f"lathe: the profile must lie on the +X side of the axis (x >= 0), "
                f"but it reaches x = {float(pts[:, 0].min()):g}")
        ends_on_axis = not closed and pts[0, 0] <= tol and pts[-1, 0] <= tol
        if not closed and not ends_on_axis:
            pts = _outward_open(pts)
        v, offs, idx = _revolve(pts, closed, n, tol)
        if (closed or ends_on_axis) and _signed_volume(v, polygons.triangulate(v, offs, idx)[0]) < 0.0:
            idx = polygons.reverse(offs, idx)
        all_v.append(v)
        all_o.append(offs[1:] + corner)
        all_i.append(idx + offset)
        offset += len(v)
        corner += len(idx)
    if not all_v:
        return Geometry.from_triangles(_frozen(np.zeros((0, 3))), np.zeros((0, 3), dtype=np.int64))
    vertices, offsets, indices = weld_polygons(np.concatenate(all_v), np.concatenate(all_o),
                                               np.concatenate(all_i), DEFAULT_TOLERANCE * extent,
                                               drop_unused=True)
    return Geometry.from_polygons(_frozen(vertices), offsets, indices)


# -- the primitives -------------------------------------------------------------------------
class _Consumer(Primitive):
    """What the model-consuming primitives share: built from their models, not numbers alone."""

    role = "surface"
    volatile = False
    consumes_models = True
    """Marks a primitive the kernel builds with `build_from(models, args, settings)`."""

    def build(self, args: tuple, settings: BuildSettings) -> Geometry:
        raise CharliEvaluationError(
            f"{self.name} needs the geometry of the models passed to it: it is built from them "
            f"(through `build_from`), not from its numbers alone")

    def model_params(self) -> tuple[int, ...]:
        """The positions of the parameters of kind "model", in order."""
        return tuple(i for i, p in enumerate(self.params) if p.kind == "model")

    @staticmethod
    def numbers(args: tuple, positions: tuple[int, ...]) -> tuple:
        return tuple(a for i, a in enumerate(args) if i not in positions)


class Morph(_Consumer):
    """A shape between two models: metamorphosis (animate t to melt one into the other).

    morph(model_a, model_b, t): the two models (any models, of any number of
    parts and any shape) and how far from a to b (0 is model_a, 1 is model_b,
    clamped between). Both models are seen from their centres along 2,562
    directions, and each direction's farthest point on one blends into the
    other's; the in-between shape is always closed and never folds through
    itself, and it moves from a's place to b's. Dents that cannot be seen
    from a model's centre (the inside of a cup, the hole of a ring) are
    filled over, and sharp edges come out slightly rounded.
    """

    name = "morph"
    thesis = "§2.1.2"
    example = """\
def a cube(1); end;
def b sphere(0.7); end;
morph(a, b, { 0 at 0 sec ease 1 at 2 sec });
"""
    params = (Param("a", "model"), Param("b", "model"), Param("t", default=0.5, low=0.0, high=1.0))

    def build_from(self, models: list, args: tuple, settings) -> Geometry:
        """models: [model_a, model_b], each a Geometry or a list of Geometry or (Geometry,
        matrix) pieces in the morph's coordinates (e.g. each model's secondary realisation
        cast to meshes); args: the morph's evaluated arguments (the model entries, whatever
        they are, are skipped; t is read). Samples: `settings.morph_samples` if present."""
        if len(models) != 2:
            raise CharliEvaluationError(f"morph needs two models, not {len(models)}")
        t = self.numbers(args, self.model_params())
        t = t[0] if t else 0.5
        samples = int(getattr(settings, "morph_samples", DEFAULT_SAMPLES))
        return morph(models[0], models[1], float(t), samples)


class Lathe(_Consumer):
    """A surface of revolution: a profile model turned about the Y (up) axis, like a vase.

    lathe(profile_model, segments): the profile, a model of lines or
    polylines (or polygons) drawn in the XY plane, x the distance from the
    axis (x >= 0) and y the height; and the number of steps around (default
    24, 3 to 4096). Lines that meet end to end make one profile. A profile
    that starts and ends on the axis makes a closed solid, a closed outline
    makes a ring; an open one makes a surface facing away from the axis.
    """

    name = "lathe"
    example = """\
def profile polyline(<0, 0, 0>, <0.5, 0.3, 0>, <0.3, 1, 0>, <0, 1, 0>); end;
lathe(profile, 32);
"""
    params = (Param("profile", "model"), Param("segments", default=float(DEFAULT_SEGMENTS), low=3.0,
                                               high=float(MAX_SEGMENTS), unit="steps"))

    def build_from(self, models: list, args: tuple, settings) -> Geometry:
        """models: [profile], a Geometry or a list of Geometry or (Geometry, matrix) pieces
        with their lines (the profile model's secondary realisation, not cast to a mesh);
        args: the lathe's evaluated arguments (segments is read)."""
        if len(models) != 1:
            raise CharliEvaluationError(f"lathe needs one profile model, not {len(models)}")
        rest = self.numbers(args, self.model_params())
        segments = rest[0] if rest else DEFAULT_SEGMENTS
        return lathe(models[0], segments)


SHIPPED_CONSUMERS: tuple[type[Primitive], ...] = (Morph, Lathe)
"""The model-consuming primitive types, for registration."""
