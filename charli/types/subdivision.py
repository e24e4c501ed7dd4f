"""Subdivision surfaces: a polygon mesh in, a finer one nearer its smooth limit out.

    loop_subdivide(vertices, triangles)           one round of Loop (1987), triangles only
    catmull_clark(vertices, offsets, indices)     one round of Catmull–Clark (1978), any polygons

`subdivide` uses Loop on an all-triangle mesh and Catmull–Clark on a mesh with
any face of more than three corners (quads, or quads and triangles mixed), as
each scheme is meant for. Both keep the old vertices first, with their
indices (moved to their new places), so a selection survives a subdivision.
Both treat an edge used by one face (or more than two) as a boundary: a new
point on it is its midpoint, and an old vertex on it becomes
3/4 v + 1/4 (mean of its boundary neighbours), so a flat open patch stays flat
with the same outline.

trimesh has Loop (`trimesh.remesh.subdivide_loop`, the same points) but no
Catmull–Clark; measured, its Loop is many times slower than the one here
(bench/subdivide.py), so both are written here, vectorised NumPy with no loop
over vertices or faces.
"""

from __future__ import annotations

import numpy as np

from .polygons import corner_faces, polygon_edges, prev_corners


def _columns(vertices: np.ndarray) -> list[np.ndarray]:
    """The x, y and z coordinates of (N, 3) vertices as three contiguous (N,) arrays."""
    return [np.ascontiguousarray(vertices[:, c]) for c in range(3)]


def gather_add(columns: list[np.ndarray], to: np.ndarray, frm: np.ndarray, size: int) -> list[np.ndarray]:
    """Per coordinate, (size,) sums of columns[c][frm[k]] into row to[k].

    One bincount per contiguous coordinate column: about three times faster
    than gathering (K, 3) rows and summing strided columns, and ten times
    faster than `np.add.at`.
    """
    return [np.bincount(to, weights=col[frm], minlength=size) for col in columns]


def _rim_rule(moved: np.ndarray, vertices: np.ndarray, edges: np.ndarray, counts: np.ndarray) -> None:
    """Old vertices on a boundary (or non-manifold) edge: 3/4 v + 1/4 mean of their boundary neighbours."""
    rim = counts != 2
    if not rim.any():
        return
    n = len(vertices)
    ea, eb = edges[rim, 0], edges[rim, 1]
    b_to = np.concatenate([ea, eb])
    b_frm = np.concatenate([eb, ea])
    b_valence = np.bincount(b_to, minlength=n)
    b_ring = np.stack(gather_add(_columns(vertices), b_to, b_frm, n), axis=1)
    on_rim = b_valence > 0
    moved[on_rim] = 0.75 * vertices[on_rim] + 0.25 * b_ring[on_rim] / b_valence[on_rim, None]


def loop_subdivide(vertices: np.ndarray, faces: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """One round of Loop subdivision (Loop 1987): (N, 3), (M, 3) in; (N + E, 3), (4M, 3) out.

    Every triangle splits into four at its edge midpoints, then points move
    towards the limit surface: an old vertex with k neighbours becomes
    (1 − kβ)v + β Σ neighbours, β = (5/8 − (3/8 + cos(2π/k)/4)²)/k; a new
    edge point is 3/8 (a + b) + 1/8 (c + d) from the edge's ends a, b and the
    opposite corners c, d. Boundary edges follow the curve rules (module
    docstring). Old vertices keep their indices; edge point i is vertex N + i;
    face f's four children are faces 4f to 4f + 3, the corner triangles at its
    vertices a, b, c then the middle one.
    """
    # not trimesh.remesh.subdivide_loop: the same points, but numbered otherwise (a selection, a vertex
    # index, would move) and many times slower (bench/trimesh_ops.py, bench/subdivide.py)
    n = len(vertices)
    if len(faces) == 0:
        return vertices.copy(), faces.copy()
    offsets = np.arange(len(faces) + 1) * 3
    edges, corner_edges, counts = polygon_edges(offsets, faces.reshape(-1), n)
    face_edges = corner_edges.reshape(-1, 3)
    ea, eb = edges[:, 0], edges[:, 1]
    n_edges = len(edges)

    cols = _columns(vertices)
    both_to = np.concatenate([ea, eb])    # each edge seen from both ends
    both_frm = np.concatenate([eb, ea])

    opposite = faces[:, [2, 0, 1]].reshape(-1)  # the corner facing each side (a,b), (b,c), (c,a)
    opp_sum = np.stack(gather_add(cols, face_edges.reshape(-1), opposite, n_edges), axis=1)
    ends = vertices[ea] + vertices[eb]
    interior = counts == 2
    edge_points = np.where(interior[:, None], 0.375 * ends + 0.125 * opp_sum, 0.5 * ends)

    valence = np.bincount(both_to, minlength=n)
    ring = np.stack(gather_add(cols, both_to, both_frm, n), axis=1)
    with np.errstate(divide="ignore", invalid="ignore"):
        k = valence.astype(np.float64)
        beta = np.where(valence > 0, (0.625 - (0.375 + 0.25 * np.cos(2.0 * np.pi / k)) ** 2) / k, 0.0)
    moved = (1.0 - k * beta)[:, None] * vertices + beta[:, None] * ring
    _rim_rule(moved, vertices, edges, counts)
    moved[valence == 0] = vertices[valence == 0]

    a, b, c = faces[:, 0], faces[:, 1], faces[:, 2]
    e0, e1, e2 = (face_edges + n).T  # the new points on sides (a,b), (b,c), (c,a)
    children = np.stack([
        np.stack([a, e0, e2], axis=1),
        np.stack([e0, b, e1], axis=1),
        np.stack([e2, e1, c], axis=1),
        np.stack([e0, e1, e2], axis=1),
    ], axis=1).reshape(-1, 3)
    return np.concatenate([moved, edge_points]), children


def catmull_clark(vertices: np.ndarray, offsets: np.ndarray,
                  indices: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """One round of Catmull–Clark subdivision (Catmull and Clark 1978) of polygons of any size.

    In: vertices (N, 3) and packed faces (offsets (F + 1,), indices (K,)).
    Out: vertices (N + E + F, 3) and K quads (offsets, indices). Each face
    gets a face point (the mean of its corners), each edge an edge point (the
    mean of its ends and the face points on either side; on a boundary, its
    midpoint), and each old vertex of valence n moves to (Q + 2R + (n − 3)P)/n,
    Q the mean of the face points around it, R the mean of the midpoints of
    its edges, P where it was (on a boundary, the curve rule of the module
    docstring). A face of k corners becomes k quads, one at each corner,
    wound as the face: quad c (the corner at position c of `indices`) is
    (corner, edge point after it, face point, edge point before it), so the
    children of face f are quads offsets[f] to offsets[f + 1] − 1. Old
    vertices keep their indices, edge point e is vertex N + e, the face point
    of face f is vertex N + E + f.
    """
    n = len(vertices)
    f_count = len(offsets) - 1
    if f_count == 0:
        return vertices.copy(), offsets.copy(), indices.copy()
    sizes = np.diff(offsets).astype(np.float64)
    face = corner_faces(offsets)
    cols = _columns(vertices)
    face_points = np.stack([np.bincount(face, weights=c[indices], minlength=f_count) for c in cols],
                           axis=1) / sizes[:, None]

    edges, corner_edges, counts = polygon_edges(offsets, indices, n)
    n_edges = len(edges)
    ea, eb = edges[:, 0], edges[:, 1]
    mid = 0.5 * (vertices[ea] + vertices[eb])
    fcols = _columns(face_points)
    around = np.stack([np.bincount(corner_edges, weights=c[face], minlength=n_edges) for c in fcols], axis=1)
    interior = counts == 2
    edge_points = np.where(interior[:, None], 0.5 * mid + 0.5 * around / np.maximum(counts, 1)[:, None], mid)

    # old vertices: Q from the faces at each corner, R from the edges at each end
    n_faces = np.bincount(indices, minlength=n).astype(np.float64)
    q_sum = np.stack([np.bincount(indices, weights=c[face], minlength=n) for c in fcols], axis=1)
    ends = np.concatenate([ea, eb])
    valence = np.bincount(ends, minlength=n).astype(np.float64)
    mcols = _columns(np.concatenate([mid, mid]))
    r_sum = np.stack([np.bincount(ends, weights=c, minlength=n) for c in mcols], axis=1)
    with np.errstate(divide="ignore", invalid="ignore"):
        q = q_sum / n_faces[:, None]
        r = r_sum / valence[:, None]
        moved = (q + 2.0 * r + (valence - 3.0)[:, None] * vertices) / valence[:, None]
    free = valence == 0
    moved[free] = vertices[free]
    _rim_rule(moved, vertices, edges, counts)

    after = n + corner_edges                          # the edge point after each corner
    before = n + corner_edges[prev_corners(offsets)]  # and the one before it
    centre = n + n_edges + face
    quads = np.stack([indices, after, centre, before], axis=1).reshape(-1)
    new_offsets = np.arange(len(indices) + 1, dtype=np.int64) * 4
    return np.concatenate([moved, edge_points, face_points]), new_offsets, quads


def subdivided_colours(colours: np.ndarray, offsets: np.ndarray, indices: np.ndarray, loop: bool) -> np.ndarray:
    """The vertex colours (N, c) after one round of subdivision of these faces: old vertices keep
    theirs, an edge point takes the mean of its ends', a face point (Catmull–Clark) the mean of
    its face's corners', in the order the new vertices are made."""
    n = len(colours)
    edges, _, _ = polygon_edges(offsets, indices, n)
    edge = 0.5 * (colours[edges[:, 0]] + colours[edges[:, 1]])
    if loop:
        return np.concatenate([colours, edge])
    face = corner_faces(offsets)
    sizes = np.diff(offsets).astype(np.float64)
    centre = np.stack([np.bincount(face, weights=colours[indices, c], minlength=len(sizes))
                       for c in range(colours.shape[1])], axis=1) / sizes[:, None]
    return np.concatenate([colours, edge, centre])
