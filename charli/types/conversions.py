"""Conversions between modelling techniques: the maths behind `cast to`.

In: built geometries (`Geometry`, local coordinates) and, for a whole model
cast through a secondary realisation, each primitive's 4x4 matrix relative to
the cast. Out: new `Geometry` values, vertices read-only like every built
geometry. The kernel registers these functions as `Conversion`s and decides
when to call them; nothing here knows about scripts.

    merge_vertices(vertices, tolerance)  coincident vertices made one: (merged, remap)
    weld(vertices, faces, tolerance)     merge coincident vertices of a triangle soup
    weld_polygons(v, offsets, indices)   the same for packed polygons
    polygons_to_mesh([(g, matrix), ...]) many polygons (a whole model) -> one welded mesh
    surface_to_mesh(g)                   any surface -> a welded polygon mesh
    mesh_to_polygons(g)                  a mesh -> one polygon per face
    lines_to_tube(g, radius, segments)   lines and polylines -> a closed tube mesh

Meshes made here keep the polygons they were made of (a cast triangulates
nothing: `Geometry.triangles` does, for the consumers that need triangles),
with shared vertices, counter-clockwise seen from the front: what `MeshState`
expects. Tubes are made of triangles.
"""

from __future__ import annotations

import math
from typing import Iterable

import numpy as np

from . import polygons
from .base import Geometry

DEFAULT_TOLERANCE = 1e-9
"""Weld tolerance, in scene units: far above float rounding noise, far below modelling detail."""


def _frozen(vertices: np.ndarray) -> np.ndarray:
    v = np.ascontiguousarray(vertices, dtype=np.float64).reshape(-1, 3)
    v.flags.writeable = False
    return v


def _mesh(vertices: np.ndarray, triangles: np.ndarray) -> Geometry:
    tris = np.array(triangles, dtype=np.int64, copy=True).reshape(-1, 3)
    tris.flags.writeable = False
    # the triangle cache primed with the array, so `Geometry.triangles` costs nothing later
    return Geometry.from_triangles(_frozen(vertices), tris)


# -- welding --------------------------------------------------------------------------------
def merge_vertices(vertices: np.ndarray, tolerance: float = DEFAULT_TOLERANCE) -> tuple[np.ndarray, np.ndarray]:
    """(merged (K, 3), remap (N,)): vertices that coincide to within `tolerance` made one.

    Two vertices merge when their coordinates, divided by `tolerance` and
    rounded to the nearest integer, agree on all three axes (cells of a grid
    of spacing `tolerance`); tolerance <= 0 merges exactly equal coordinates
    only. A merged vertex is the first of its group (lowest index), position
    unchanged; merged vertices come in the order of their first occurrence,
    and remap[i] is where vertex i went.
    """
    # not Trimesh.merge_vertices: the same vertices in the same order but no faster (bench/trimesh_ops.py),
    # and it rounds to decimal digits rather than to a tolerance and hands back no remap
    v = np.asarray(vertices, dtype=np.float64).reshape(-1, 3)
    if len(v) == 0:
        return v.copy(), np.zeros(0, dtype=np.int64)
    key = np.round(v / tolerance) if tolerance > 0 else v
    order = np.lexsort(key.T[::-1])  # stable: the first of a group sorts first
    sorted_key = key[order]
    starts = np.ones(len(v), dtype=bool)
    starts[1:] = (sorted_key[1:] != sorted_key[:-1]).any(axis=1)
    group_sorted = np.cumsum(starts) - 1
    group = np.empty(len(v), dtype=np.int64)
    group[order] = group_sorted
    first = order[starts]                   # the lowest index of each group, by group
    by_first = np.argsort(first, kind="stable")
    rank = np.empty_like(by_first)
    rank[by_first] = np.arange(len(by_first))
    return v[first[by_first]], rank[group]


def weld(vertices: np.ndarray, faces: np.ndarray, tolerance: float = DEFAULT_TOLERANCE, *,
         drop_unused: bool = False) -> tuple[np.ndarray, np.ndarray]:
    """Merge vertices that coincide to within `tolerance`, and renumber the triangles.

    vertices (N, 3) float, faces (M, 3) int (0-based triangles) in;
    vertices (K, 3) float64 and faces (L, 3) int64 out, K <= N, L <= M.
    Vertices merge as `merge_vertices` says: so merged vertices are less than
    tolerance·√3 apart; vertices closer than `tolerance` usually merge, but two
    that straddle a cell boundary (a coordinate near (k + ½)·tolerance) do not.
    Welding a welded mesh returns it unchanged (weld is idempotent). Faces
    that now repeat a vertex are dropped (collinear faces with three distinct
    vertices, and faces that now duplicate another, are kept). With
    `drop_unused`, vertices no face uses are dropped too. Vertices must be finite.
    """
    f = np.asarray(faces, dtype=np.int64).reshape(-1, 3)
    out_v, remap = merge_vertices(vertices, tolerance)
    if len(out_v) == 0:
        return out_v, f[:0].copy()
    out_f = remap[f]
    keep = ((out_f[:, 0] != out_f[:, 1]) & (out_f[:, 1] != out_f[:, 2])
            & (out_f[:, 2] != out_f[:, 0]))
    out_f = out_f[keep]
    if drop_unused:
        out_v, out_f = compact(out_v, out_f)
    return out_v, out_f


def weld_polygons(vertices: np.ndarray, offsets: np.ndarray, indices: np.ndarray,
                  tolerance: float = DEFAULT_TOLERANCE, *,
                  drop_unused: bool = False) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """`weld` for packed polygons: (vertices, offsets, indices) in and out.

    Vertices merge as `merge_vertices` says; a corner that now repeats the
    one before it is dropped, and a face left with fewer than three corners
    is dropped (a quad with one collapsed edge becomes a triangle).
    """
    out_v, offsets, out_i, _ = weld_coloured(vertices, offsets, indices, None, tolerance, drop_unused=drop_unused)
    return out_v, offsets, out_i


def weld_coloured(vertices: np.ndarray, offsets: np.ndarray, indices: np.ndarray, colours: np.ndarray | None,
                  tolerance: float = DEFAULT_TOLERANCE, *, drop_unused: bool = False):
    """`weld_polygons` carrying vertex colours (N, 4) or None: (vertices, offsets, indices, colours)
    out, a merged vertex with the colour of the first of its group (whose position it keeps)."""
    out_v, remap = merge_vertices(vertices, tolerance)
    if len(out_v) == 0:
        return out_v, np.zeros(1, dtype=np.int64), np.zeros(0, dtype=np.int64), \
            None if colours is None else np.zeros((0, 4))
    if colours is not None:
        first = np.empty(len(out_v), dtype=np.int64)
        first[remap[::-1]] = np.arange(len(remap))[::-1]     # (the last write is the lowest index)
        colours = np.asarray(colours, dtype=np.float64)[first]
    offsets, out_i, _ = polygons.drop_repeats(np.asarray(offsets, dtype=np.int64), remap[indices])
    if drop_unused:
        used = np.zeros(len(out_v), dtype=bool)
        used[out_i] = True
        out_v, out_i = compact(out_v, out_i)
        if colours is not None:
            colours = colours[used]
    return out_v, offsets, out_i, colours


def compact(vertices: np.ndarray, faces: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Drop the vertices (N, 3) no face uses, keeping the others' order; renumber the faces
    (an index array of any shape: triangles (M, 3) or packed polygons' indices (K,))."""
    used = np.zeros(len(vertices), dtype=bool)
    used[faces.reshape(-1)] = True
    if used.all():
        return vertices, faces
    new_index = np.cumsum(used) - 1
    return vertices[used], new_index[faces]


# -- polygons and surfaces to meshes --------------------------------------------------------
def polygons_to_mesh(geometries: Iterable[tuple[Geometry, np.ndarray]],
                     tolerance: float = DEFAULT_TOLERANCE) -> Geometry:
    """Many surface pieces, each with its 4x4 matrix, made into one welded polygon mesh.

    In: (geometry, matrix) pairs; each geometry's vertices (N_i, 3) are in its
    local coordinates and the matrix (4, 4, column vectors, `M @ [x, y, z, 1]`)
    places them in the cast's coordinates. Geometries without faces (lines)
    are skipped. Out: one Geometry with vertices (K, 3) and the pieces' faces
    as they were (polygons of any size, not triangulated), all pieces
    concatenated, welded with `weld_polygons` (vertices used by no face
    dropped). A matrix that mirrors (negative determinant) reverses its faces'
    corner order, so each face keeps the front it was seen from. This is how
    a model made of polygons becomes one mesh: the thesis's 40 × 40 grid of
    3,200 separate triangles becomes 1,681 shared vertices and 3,200
    triangles; a cube's six squares stay six squares. Vertex colours are
    kept when any piece has them; the vertices of pieces without take white,
    the neutral colour (glTF's COLOR_0 multiplies the material's colour by it).
    """
    pieces_v: list[np.ndarray] = []
    pieces_o: list[np.ndarray] = []
    pieces_i: list[np.ndarray] = []
    pieces_c: list[np.ndarray | None] = []
    matrices: list[np.ndarray] = []
    n_vertices: list[int] = []
    n_faces: list[int] = []
    offset = corner = 0
    for g, matrix in geometries:
        if g.face_count == 0:
            continue
        offs, idx = g.face_offsets, g.face_indices
        pieces_v.append(g.vertices)
        pieces_o.append(offs[1:] + corner)
        pieces_i.append(idx + offset)
        pieces_c.append(vertex_colours(g))
        matrices.append(matrix)
        n_vertices.append(len(g.vertices))
        n_faces.append(len(offs) - 1)
        offset += len(g.vertices)
        corner += len(idx)
    if not pieces_v:
        return Geometry(vertices=_frozen(np.zeros((0, 3))))
    mats = np.asarray(matrices, dtype=np.float64).reshape(-1, 4, 4)
    local = np.concatenate(pieces_v).astype(np.float64, copy=False)
    offsets = np.concatenate([np.zeros(1, dtype=np.int64), *pieces_o])
    indices = np.concatenate(pieces_i)
    # row by row, gathering each matrix entry per vertex: no (N, 4, 4) temporary
    owner = np.repeat(np.arange(len(mats)), n_vertices)
    x, y, z = local[:, 0], local[:, 1], local[:, 2]

    def row(r: int) -> np.ndarray:
        return mats[owner, r, 0] * x + mats[owner, r, 1] * y + mats[owner, r, 2] * z + mats[owner, r, 3]

    vertices = np.stack([row(0), row(1), row(2)], axis=1)
    if not np.all(mats[:, 3] == (0.0, 0.0, 0.0, 1.0)):  # a projective matrix: divide by w
        vertices = vertices / row(3)[:, None]
    mirrored = np.linalg.det(mats[:, :3, :3]) < 0.0
    if mirrored.any():
        indices = polygons.reverse(offsets, indices, np.repeat(mirrored, n_faces))
    colours = None
    if any(c is not None for c in pieces_c):
        colours = np.concatenate([np.ones((n, 4)) if c is None else c for c, n in zip(pieces_c, n_vertices)])
    vertices, offsets, indices, colours = weld_coloured(vertices, offsets, indices, colours, tolerance,
                                                        drop_unused=True)
    return _coloured(_polygon_mesh(vertices, offsets, indices), colours)


def vertex_colours(g: Geometry) -> np.ndarray | None:
    """A geometry's vertex colours (N, 4), or None when it has none (or not one a vertex)."""
    c = getattr(g, "colours", None)
    return None if c is None or len(c) != len(g.vertices) else np.asarray(c, dtype=np.float64)


def _coloured(g: Geometry, colours: np.ndarray | None) -> Geometry:
    """g with vertex colours (N, 4) set, read-only (None: left without)."""
    if colours is not None:
        c = np.ascontiguousarray(colours, dtype=np.float64).reshape(-1, 4)
        c.flags.writeable = False
        g.colours = c
    return g


def _polygon_mesh(vertices: np.ndarray, offsets: np.ndarray, indices: np.ndarray) -> Geometry:
    """A Geometry of packed faces, triangle-backed when every face is a triangle."""
    if len(offsets) > 1 and (np.diff(offsets) == 3).all():
        return _mesh(vertices, indices.reshape(-1, 3))
    return Geometry.from_polygons(_frozen(vertices), offsets, indices)


def surface_to_mesh(g: Geometry, tolerance: float = DEFAULT_TOLERANCE) -> Geometry:
    """Any surface geometry made into a welded polygon mesh.

    In: a Geometry with vertices (N, 3) and polygon faces of 3 or more
    corners. Out: a Geometry with vertices (K, 3), K <= N, and the same
    polygons, welded with `weld_polygons`, vertices used by no face dropped;
    lines are not kept; vertex colours are.
    """
    vertices, offsets, indices, colours = weld_coloured(g.vertices, g.face_offsets, g.face_indices,
                                                        vertex_colours(g), tolerance, drop_unused=True)
    return _coloured(_polygon_mesh(vertices, offsets, indices), colours)


def mesh_to_polygons(g: Geometry) -> list[Geometry]:
    """A mesh split into one polygon Geometry per face, in face order.

    In: a Geometry with vertices (N, 3) and faces. Out: a list of len(faces)
    Geometries, each with its own copy of its corners (k, 3) and the single
    face (0, 1, ..., k − 1), so the polygons can then move independently;
    with the corners' vertex colours when the mesh has them.
    """
    vertices = np.asarray(g.vertices, dtype=np.float64)
    colours = vertex_colours(g)
    return [_coloured(Geometry(vertices=_frozen(vertices[list(face)]), faces=(tuple(range(len(face))),)),
                      None if colours is None else colours[list(face)])
            for face in g.faces]


# -- lines to tubes -------------------------------------------------------------------------
def _unit(v: np.ndarray) -> np.ndarray:
    return v / np.linalg.norm(v, axis=-1, keepdims=True)


def _rotate_about(u: np.ndarray, axis: np.ndarray, c: float, s: float) -> np.ndarray:
    """u (3,) turned about the unit `axis` by the angle whose cosine and sine are c, s."""
    return u * c + np.cross(axis, u) * s + axis * (axis @ u) * (1.0 - c)


def _transported_frames(tangents: np.ndarray, closed: bool) -> np.ndarray:
    """(S, 3) unit vectors u_k perpendicular to segment directions (S, 3), twisting as little
    as possible (parallel transport); on a closed loop the twist left over at the seam is
    spread evenly along it so the last segment's frame meets the first's."""
    t0 = tangents[0]
    helper = np.eye(3)[int(np.argmin(np.abs(t0)))]
    u = _unit(np.cross(t0, helper))
    frames = np.empty_like(tangents)
    frames[0] = u
    steps = len(tangents) if closed else len(tangents) - 1
    for k in range(1, steps + 1):
        prev, nxt = tangents[k - 1], tangents[k % len(tangents)]
        axis = np.cross(prev, nxt)
        s = float(np.linalg.norm(axis))
        if s > 1e-12:
            u = _rotate_about(u, axis / s, float(prev @ nxt), s)
        u = _unit(u - nxt * (nxt @ u))  # stay exactly perpendicular
        if k < len(tangents):
            frames[k] = u
    if closed:
        # u is now the first segment's frame carried once round the loop
        gap = math.atan2(float(np.cross(u, frames[0]) @ t0), float(u @ frames[0]))
        for k in range(1, len(tangents)):
            a = gap * k / len(tangents)
            frames[k] = _rotate_about(frames[k], tangents[k], math.cos(a), math.sin(a))
    return frames


def _tube(points: np.ndarray, closed: bool, radius: float, segments: int) -> tuple[np.ndarray, np.ndarray]:
    """Vertices and triangles of a tube around one polyline of distinct consecutive points."""
    seg = np.roll(points, -1, axis=0) - points if closed else np.diff(points, axis=0)
    tangents = _unit(seg)
    frames = _transported_frames(tangents, closed)
    n_points = len(points)
    # each point's ring: the circle of the segment arriving there (the first segment's at
    # an open start), projected along that segment onto the plane that bisects the turn
    incoming = np.arange(n_points) - 1
    if not closed:
        incoming[0] = 0
    t_in = tangents[incoming % len(tangents)]
    t_out = tangents[np.minimum(np.arange(n_points), len(tangents) - 1)] if not closed else tangents
    bisector = t_in + t_out
    flat = np.linalg.norm(bisector, axis=1) < 1e-9        # a full reversal: no mitre plane
    bisector[flat] = t_in[flat]
    bisector = _unit(bisector)
    u = frames[incoming % len(tangents)]
    v = np.cross(t_in, u)
    angle = np.arange(segments) * (2.0 * math.pi / segments)
    offsets = radius * (np.cos(angle)[None, :, None] * u[:, None, :]
                        + np.sin(angle)[None, :, None] * v[:, None, :])       # (P, S, 3)
    along = np.maximum((t_in * bisector).sum(axis=1), 0.25)                 # cap the mitre at 4x
    offsets -= t_in[:, None, :] * ((offsets * bisector[:, None, :]).sum(axis=2) / along[:, None])[:, :, None]
    rings = points[:, None, :] + offsets
    vertices = rings.reshape(-1, 3)

    k = np.arange(n_points if closed else n_points - 1)[:, None]
    j = np.arange(segments)[None, :]
    k2, j2 = (k + 1) % n_points, (j + 1) % segments
    a, b = k * segments + j, k * segments + j2
    c, d = k2 * segments + j2, k2 * segments + j
    sides = np.stack([np.stack([a, b, c], axis=-1), np.stack([a, c, d], axis=-1)], axis=2).reshape(-1, 3)
    if closed:
        return vertices, sides
    start, end = len(vertices), len(vertices) + 1
    last = (n_points - 1) * segments
    jj = np.arange(segments)
    caps = np.concatenate([
        np.stack([np.full(segments, start), (jj + 1) % segments, jj], axis=1),
        np.stack([np.full(segments, end), last + jj, last + (jj + 1) % segments], axis=1),
    ])
    return np.concatenate([vertices, points[[0, -1]]]), np.concatenate([sides, caps])


def lines_to_tube(g: Geometry, radius: float = 0.05, segments: int = 8) -> Geometry:
    """Lines and polylines made into a tube mesh of the given radius.

    In: a Geometry with vertices (N, 3) and lines (vertex-index tuples of 2 or
    more). Out: one Geometry of triangles holding a tube per line: at each
    point a ring of `segments` vertices (>= 3) around the line, radius
    `radius` (> 0), ring frames carried along the line by parallel transport
    so the tube does not twist. At a bend the ring lies in the plane that
    bisects the turn (a mitre joint, stretched at most 4×). An open line's
    tube is closed by a flat fan at each end (a centre vertex on the end
    point), so every tube is a closed solid with outward faces; a polyline
    whose last point repeats its first (with at least three distinct points)
    becomes a closed ring of tube without caps. Repeated consecutive points
    are ignored, and a line that collapses to one point makes nothing.
    Vertex count per open line of P points: P × segments + 2.
    """
    if not radius > 0.0 or not math.isfinite(radius):
        raise ValueError(f"tube radius must be a positive number, not {radius!r}")
    segments = int(segments)
    if segments < 3:
        raise ValueError(f"a tube needs at least 3 segments around, not {segments}")
    source = np.asarray(g.vertices, dtype=np.float64).reshape(-1, 3)
    extent = float(np.max(np.abs(source))) if len(source) else 1.0
    eps = 1e-12 * max(1.0, extent)
    all_v: list[np.ndarray] = []
    all_f: list[np.ndarray] = []
    offset = 0
    for line in g.lines:
        points = source[list(line)]
        keep = np.ones(len(points), dtype=bool)
        keep[1:] = np.linalg.norm(np.diff(points, axis=0), axis=1) > eps
        points = points[keep]
        closed = len(points) >= 4 and float(np.linalg.norm(points[-1] - points[0])) <= eps
        if closed:
            points = points[:-1]
        if len(points) < 2:
            continue
        v, f = _tube(points, closed, radius, segments)
        all_v.append(v)
        all_f.append(f + offset)
        offset += len(v)
    if not all_v:
        return Geometry(vertices=_frozen(np.zeros((0, 3))))
    return _mesh(np.concatenate(all_v), np.concatenate(all_f))


def place_vertices(vertices: np.ndarray, matrix) -> np.ndarray:
    """(N, 3) vertices carried by a 4x4 matrix (column vectors; None is the identity)."""
    v = np.asarray(vertices, dtype=np.float64).reshape(-1, 3)
    if matrix is None:
        return v
    m = np.asarray(matrix, dtype=np.float64).reshape(4, 4)
    out = v @ m[:3, :3].T + m[:3, 3]
    if not np.array_equal(m[3], (0.0, 0.0, 0.0, 1.0)):
        out = out / (v @ m[3, :3] + m[3, 3])[:, None]
    return out
