"""Polygon faces packed in two arrays: face tuples or arrays in, triangles, normals and edges out.

A mesh's faces are polygons of any size >= 3 (thesis §1.2.1). Packed, they are
two int64 arrays (DESIGN.md §8's "offsets-plus-indices pair"):

    indices (K,)      every face's vertex indices, one face after another
    offsets (F + 1,)  face f is indices[offsets[f]:offsets[f + 1]]; offsets[0] = 0

so a quad mesh of F faces is offsets 0, 4, 8, ... and no Python object per
face. Corners run counter-clockwise seen from the front (the right-hand rule
gives the normal). `charli.types.base.Geometry` keeps this pair and makes the
tuple form (`Geometry.faces`) on demand; mesh operations work on it directly.

    pack(faces) / unpack(offsets, indices)      tuples <-> the packed pair
    corner_faces, next_corners                  which face a corner is in, the corner after it
    triangulate(vertices, offsets, indices)     triangles for the consumers that need them
    area_vectors(vertices, offsets, indices)    Newell normals, length twice the face's area
    polygon_edges(offsets, indices, n)          the undirected edges, per corner, with use counts
    drop_repeats(offsets, indices)              corners equal to the one before them removed

Triangulation is the one place a polygon becomes triangles (the gl renderer,
glTF, POV-Ray's mesh2 and the picking ray test all read `Geometry.triangles`,
which calls it): a convex face is a fan from its first corner; a face with a
reflex corner (a concave outline, such as an L or a star) is ear-clipped in
its own plane, so a simple concave polygon is covered exactly, without the
fan's triangles spilling outside it.
"""

from __future__ import annotations

import numpy as np

EMPTY = np.zeros(0, dtype=np.int64)


def frozen_ints(a) -> np.ndarray:
    out = np.ascontiguousarray(a, dtype=np.int64).reshape(-1)
    out.setflags(write=False)
    return out


def pack(faces) -> tuple[np.ndarray, np.ndarray]:
    """(offsets, indices) of faces given as a sequence of vertex-index sequences."""
    sizes = np.fromiter((len(f) for f in faces), dtype=np.int64, count=len(faces))
    offsets = np.zeros(len(sizes) + 1, dtype=np.int64)
    np.cumsum(sizes, out=offsets[1:])
    if len(sizes) and (sizes == sizes[0]).all():
        indices = np.asarray(faces, dtype=np.int64).reshape(-1)
    else:
        indices = np.fromiter((i for f in faces for i in f), dtype=np.int64, count=int(offsets[-1]))
    return frozen_ints(offsets), frozen_ints(indices)


def uniform(faces: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(offsets, indices) of an (F, k) array of faces that all have k corners."""
    faces = np.asarray(faces, dtype=np.int64)
    f, k = faces.shape if faces.ndim == 2 else (0, 3)
    return frozen_ints(np.arange(f + 1) * k), frozen_ints(faces)


def unpack(offsets: np.ndarray, indices: np.ndarray) -> tuple[tuple[int, ...], ...]:
    """The faces as a tuple of vertex-index tuples."""
    sizes = np.diff(offsets)
    if len(sizes) and (sizes == sizes[0]).all():
        return tuple(map(tuple, indices.reshape(len(sizes), int(sizes[0])).tolist()))
    flat = indices.tolist()
    bounds = offsets.tolist()
    return tuple(tuple(flat[a:b]) for a, b in zip(bounds[:-1], bounds[1:]))


def sizes_of(offsets: np.ndarray) -> np.ndarray:
    """(F,) corners per face."""
    return np.diff(offsets)


def corner_faces(offsets: np.ndarray) -> np.ndarray:
    """(K,) the face each corner belongs to."""
    return np.repeat(np.arange(len(offsets) - 1), np.diff(offsets))


def next_corners(offsets: np.ndarray) -> np.ndarray:
    """(K,) the position in `indices` of the corner after each corner (the first after the last)."""
    k = int(offsets[-1]) if len(offsets) else 0
    nxt = np.arange(1, k + 1, dtype=np.int64)
    if k:
        nxt[offsets[1:] - 1] = offsets[:-1]
    return nxt


def prev_corners(offsets: np.ndarray) -> np.ndarray:
    """(K,) the position of the corner before each corner (the last before the first)."""
    k = int(offsets[-1]) if len(offsets) else 0
    prv = np.arange(-1, k - 1, dtype=np.int64)
    if k:
        prv[offsets[:-1]] = offsets[1:] - 1
    return prv


def area_vectors(vertices: np.ndarray, offsets: np.ndarray, indices: np.ndarray) -> np.ndarray:
    """(F, 3) Newell normals: each face's normal direction with a length of twice its area.

    For a triangle it is (b − a) × (c − a); for any planar polygon it is the
    sum of its corners' cross products, exact whatever corner it starts at,
    and for a slightly warped quad the best-fitting plane's normal.
    """
    if len(offsets) <= 1:
        return np.zeros((0, 3))
    p = vertices[indices]
    q = vertices[indices[next_corners(offsets)]]
    cross = np.cross(p, q)
    return np.add.reduceat(cross, offsets[:-1], axis=0) if len(indices) else np.zeros((0, 3))


def polygon_edges(offsets: np.ndarray, indices: np.ndarray,
                  n_vertices: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The undirected edges of polygons over `n_vertices` vertices.

    Returns edges (E, 2) with edges[:, 0] < edges[:, 1], sorted; corner_edges
    (K,): the edge from each corner to the next in its face; counts (E,): how
    many faces use each edge (1 on a boundary, 2 inside a manifold surface).
    """
    a = indices
    b = indices[next_corners(offsets)]
    lo, hi = np.minimum(a, b), np.maximum(a, b)
    n = np.int64(max(n_vertices, 1))
    keys, inverse, counts = np.unique(lo * n + hi, return_inverse=True, return_counts=True)
    return np.stack([keys // n, keys % n], axis=1), inverse.reshape(-1), counts


def drop_repeats(offsets: np.ndarray, indices: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Corners that repeat the corner before them removed (cyclically); faces left with fewer than
    3 corners dropped. Returns (offsets, indices, kept) with kept (F,) a mask of the faces kept."""
    if len(indices) == 0:
        return offsets, indices, np.ones(len(offsets) - 1, dtype=bool)
    keep = indices != indices[prev_corners(offsets)]
    if keep.all():
        return offsets, indices, np.ones(len(offsets) - 1, dtype=bool)
    face = corner_faces(offsets)
    sizes = np.bincount(face[keep], minlength=len(offsets) - 1)
    kept = sizes >= 3
    keep &= kept[face]
    sizes = sizes[kept]
    new_offsets = np.zeros(len(sizes) + 1, dtype=np.int64)
    np.cumsum(sizes, out=new_offsets[1:])
    return new_offsets, indices[keep], kept


def reverse(offsets: np.ndarray, indices: np.ndarray, which: np.ndarray | None = None) -> np.ndarray:
    """indices with the corner order of every face (or of the faces where `which` is true) reversed."""
    face = corner_faces(offsets)
    start, end = offsets[:-1][face], offsets[1:][face] - 1
    pos = np.arange(len(indices))
    mirrored = start + end - pos
    if which is not None:
        mirrored = np.where(np.asarray(which, dtype=bool)[face], mirrored, pos)
    return indices[mirrored]


# -- triangulation ----------------------------------------------------------------------------
def triangulate(vertices: np.ndarray, offsets: np.ndarray,
                indices: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(triangles (T, 3), face of each triangle (T,)) covering every face.

    A face of k corners becomes k − 2 triangles, in face order and wound as
    the face. Convex faces (all of them, in most meshes) are fans from their
    first corner, computed for the whole mesh at once; faces with a reflex
    corner are ear-clipped one by one in their own plane.
    """
    sizes = np.diff(offsets)
    f = len(sizes)
    if f == 0:
        return np.zeros((0, 3), dtype=np.int64), EMPTY
    if (sizes == 3).all():
        return indices.reshape(-1, 3), np.arange(f)
    per = np.maximum(sizes - 2, 0)
    owner = np.repeat(np.arange(f), per)
    step = np.arange(len(owner)) - np.repeat(np.cumsum(per) - per, per)   # 0 .. k-3 within a face
    first = offsets[:-1][owner]
    tris = np.stack([indices[first], indices[first + step + 1], indices[first + step + 2]], axis=1)
    concave = _concave_faces(vertices, offsets, indices, sizes)
    if len(concave):
        starts = np.cumsum(per) - per
        for face in concave.tolist():
            a, b = int(offsets[face]), int(offsets[face + 1])
            s = int(starts[face])
            tris[s:s + b - a - 2] = _ear_clip(vertices, indices[a:b])
    return tris, owner


def _concave_faces(vertices, offsets, indices, sizes) -> np.ndarray:
    """The faces of more than 3 corners with a reflex corner (turning against the face's normal)."""
    big = sizes > 3
    if not big.any():
        return EMPTY
    normals = area_vectors(vertices, offsets, indices)
    face = corner_faces(offsets)
    p = vertices[indices]
    before = p - vertices[indices[prev_corners(offsets)]]
    after = vertices[indices[next_corners(offsets)]] - p
    turn = np.einsum("ij,ij->i", np.cross(before, after), normals[face])
    scale = np.einsum("ij,ij->i", normals, normals)[face]
    reflex = turn < -1e-12 * np.sqrt(np.maximum(scale, 0.0)) * np.linalg.norm(before, axis=1)
    bad = np.zeros(len(sizes), dtype=bool)
    bad[face[reflex]] = True
    return np.flatnonzero(bad & big)


def _ear_clip(vertices: np.ndarray, ring: np.ndarray) -> np.ndarray:
    """(k − 2, 3) triangles of one simple polygon (its vertex indices in order), by ear clipping
    in the plane of its Newell normal; a polygon too degenerate to clip falls back to a fan."""
    pts = vertices[ring]
    normal = np.cross(pts, np.roll(pts, -1, axis=0)).sum(axis=0)
    axis = int(np.argmax(np.abs(normal)))
    u, v = [(1, 2), (2, 0), (0, 1)][axis]
    xy = pts[:, [u, v]] * (1.0 if normal[axis] >= 0 else -1.0, 1.0)   # counter-clockwise in 2D
    left = list(range(len(ring)))
    out: list[tuple[int, int, int]] = []

    def cross(o, a, b) -> float:
        return (a[0] - o[0]) * (b[1] - o[1]) - (a[1] - o[1]) * (b[0] - o[0])

    guard = 0
    while len(left) > 3 and guard < 4 * len(ring) ** 2:
        guard += 1
        n = len(left)
        for i in range(n):
            ia, ib, ic = left[i - 1], left[i], left[(i + 1) % n]
            a, b, c = xy[ia], xy[ib], xy[ic]
            if cross(a, b, c) <= 0.0:
                continue  # a reflex (or flat) corner is no ear
            inside = False
            for j in left:
                if j in (ia, ib, ic):
                    continue
                p = xy[j]
                if cross(a, b, p) >= 0.0 and cross(b, c, p) >= 0.0 and cross(c, a, p) >= 0.0:
                    inside = True
                    break
            if not inside:
                out.append((ia, ib, ic))
                del left[i]
                break
        else:
            break  # no ear: not a simple polygon
    if len(left) == 3:
        out.append(tuple(left))
    elif len(left) > 3:  # degenerate outline: finish it as a fan
        out.extend((left[0], left[i], left[i + 1]) for i in range(1, len(left) - 1))
    return ring[np.asarray(out, dtype=np.int64).reshape(-1, 3)]
