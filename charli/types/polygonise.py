"""Marching cubes on a fixed lattice, from nothing or following change (thesis §3.4.4).

In: a scalar field sampled at the points of an unbounded cubic lattice —
point (i, j, k), integers, at (i, j, k) · cell — and a level: a box of
samples (nx, ny, nz) (any real numbers; the soft objects give int64, fixed
point) at the points lo.. of the lattice, the field below the level beyond
it. Out: the surface where the field crosses the level, as a welded
triangle mesh (`LatticeSurface.geometry()`), kept so that when the field
changes only in a box of points (`LatticeSurface.update`, which reads the
new samples there through `sample(lo, hi)`) the cubes there alone are
marched again and every other triangle and vertex is reused.

    CASES, COUNTS                   the cube table: triangles (as cube edges) of each of the 256 cases
    march(values, level, lo, cell)  one box of samples -> its triangles and crossing edges
    LatticeSurface                  the surface of one field, built and then updated box by box

Decisions, with their reasons:

- **Inside** is `value > level`; a sample exactly on the level is outside.
- **Vertices lie on lattice edges**: an edge whose two ends are on opposite
  sides has one vertex, at t = (level − v0) / (v1 − v0) of the way along it,
  t clamped to [`T_MIN`, 1 − `T_MIN`] so that no vertex falls on a lattice
  point (where the vertices of up to six edges would coincide and faces
  would have no area). Triangles refer to vertices by their edges, so the
  mesh comes out welded — each vertex once, shared by the triangles that
  meet there — and no weld by position is needed.
- **The cube table** is built here, not copied: on each face of a cube the
  crossing edges are joined by segments, and a face whose inside corners
  are diagonal (the ambiguous face) always separates them. The rule looks at
  the face alone, so the two cubes sharing a face draw the same segments
  there: the surface is closed and a 2-manifold whatever the field (cubes
  whose inner ambiguity would allow a tunnel are drawn without one). Each
  cube's segments form loops; each loop is cut into triangles through the
  cube's inside (no triangle edge lies in a cube face, where it could meet
  the neighbouring cube's), oriented counter-clockwise seen from outside
  (the right-hand rule gives the normal pointing down the field, away from
  the inside).
- **Order**: vertices come in the order of their edges (lattice point
  (i, j, k) lexicographically, then the axis x, y, z), triangles in the
  order of their cubes, then the table's. Both depend only on the field,
  so a surface updated box by box is the same mesh, array for array, as
  one built from nothing at the same lattice — provided `sample` gives each
  point the same value however the box around it is drawn (the soft
  objects' field is summed in integers, exact in any order).

Speed: the cubes of a box are classified and their triangles looked up in
whole-array operations, with no per-cube Python (figures: docs/soft-objects.md).
"""

from __future__ import annotations

from functools import lru_cache

import numpy as np

from .base import Geometry

T_MIN = 1e-4
"""The nearest a vertex comes to either end of its edge, as a fraction of the edge."""

_DENSE = 1 << 22
"""Edges of a box up to which vertices are numbered through a table over all of them (32 MB)."""

_BITS = 20
_SPAN = 1 << _BITS
"""Lattice points along each axis a surface can hold; keys pack (i, j, k, axis) into an int64."""


# -- the cube table -------------------------------------------------------------------------
def _read_only(a: np.ndarray) -> np.ndarray:
    a.flags.writeable = False
    return a


CORNERS = _read_only(np.array([(c & 1, (c >> 1) & 1, (c >> 2) & 1) for c in range(8)], dtype=np.int64))
"""(8, 3): corner c of a cube is at offset (c & 1, c >> 1 & 1, c >> 2 & 1) from its lowest corner."""

EDGES = _read_only(np.array([(c, c | (1 << a)) for a in range(3) for c in range(8) if not c >> a & 1],
                            dtype=np.int64))
"""(12, 2): the corners of each cube edge, the lower first; edges 0-3 along x, 4-7 along y, 8-11 along z."""

EDGE_AXIS = _read_only(np.repeat(np.arange(3), 4))
"""(12,): the axis each cube edge runs along."""


_EDGE_PAIRS = tuple(tuple(int(c) for c in e) for e in EDGES)
_MIDPOINTS = tuple(tuple((((a >> d) & 1) + ((b >> d) & 1)) / 2.0 for d in range(3)) for a, b in _EDGE_PAIRS)


def _loops(mask: int) -> list[list[int]]:
    """The cube's surface loops for one case, as cycles of cube edges, counter-clockwise from outside."""
    inside = [bool(mask >> c & 1) for c in range(8)]
    edge_of = {frozenset(pair): n for n, pair in enumerate(_EDGE_PAIRS)}
    corner = lambda c: (c & 1, c >> 1 & 1, c >> 2 & 1)  # noqa: E731
    step: dict[int, int] = {}
    for axis in range(3):
        u, v = (axis + 1) % 3, (axis + 2) % 3
        for side in (0, 1):
            # the face's corners in cyclic order, and its outward normal
            ring = [(side << axis) | (du << u) | (dv << v) for du, dv in ((0, 0), (1, 0), (1, 1), (0, 1))]
            normal = tuple((1.0 if side else -1.0) if d == axis else 0.0 for d in range(3))
            sides = [edge_of[frozenset((ring[n], ring[(n + 1) % 4]))] for n in range(4)]
            crossing = [n for n in range(4) if inside[ring[n]] != inside[ring[(n + 1) % 4]]]
            if len(crossing) == 2:
                ins = [corner(c) for c in ring if inside[c]]
                towards = tuple(sum(p[d] for p in ins) / len(ins) for d in range(3))
                pairs = [(sides[crossing[0]], sides[crossing[1]], towards)]
            elif len(crossing) == 4:  # ambiguous: the two inside corners are kept apart
                pairs = [(sides[(n - 1) % 4], sides[n], corner(ring[n])) for n in range(4) if inside[ring[n]]]
            else:
                pairs = []
            for a, b, towards in pairs:
                # oriented so that, seen from outside the cube, the inside lies to the segment's left:
                # ((b - a) × normal) · (towards - midpoint) > 0
                pa, pb = _MIDPOINTS[a], _MIDPOINTS[b]
                d = [pb[i] - pa[i] for i in range(3)]
                cross = (d[1] * normal[2] - d[2] * normal[1], d[2] * normal[0] - d[0] * normal[2],
                         d[0] * normal[1] - d[1] * normal[0])
                if sum(cross[i] * (towards[i] - (pa[i] + pb[i]) / 2.0) for i in range(3)) < 0.0:
                    a, b = b, a
                assert a not in step
                step[a] = b
    loops, seen = [], set()
    for start in sorted(step):
        if start in seen:
            continue
        loop, e = [], start
        while e not in seen:
            seen.add(e)
            loop.append(e)
            e = step[e]
        assert e == start, "the segments of a cube close into loops"
        loops.append(loop)
    return loops


_FACES_OF = tuple(frozenset((u, a >> u & 1) for u in range(3) if (a ^ b) >> u & 1 == 0) for a, b in _EDGE_PAIRS)
"""The two cube faces, as (axis, side), that each cube edge lies on."""


def _triangulate(loop: list[int]) -> list[tuple[int, int, int]]:
    """Triangles spanning a loop of cube edges, in its orientation, no diagonal lying in a cube face.

    A diagonal between two vertices on one face of the cube would lie in that
    face, where the neighbouring cube may draw the same diagonal: the surface
    would fold onto itself along it. Loops always cross the cube, so such a
    triangulation exists; it is searched for (ears cut from the first side).
    """
    def apart(a: int, b: int) -> bool:
        return not (_FACES_OF[a] & _FACES_OF[b])

    def span(poly: list[int]):
        if len(poly) < 3:
            return []
        for k in range(1, len(poly) - 1):  # the triangle on the side (poly[0], poly[-1])
            if (k == 1 or apart(poly[0], poly[k])) and (k == len(poly) - 2 or apart(poly[k], poly[-1])):
                left, right = span(poly[:k + 1]), span(poly[k:])
                if left is not None and right is not None:
                    return left + right + [(poly[0], poly[k], poly[-1])]
        return None

    triangles = span(loop)
    assert triangles is not None, "a loop across the cube has a triangulation through its inside"
    return triangles


def _table() -> tuple[np.ndarray, np.ndarray]:
    cases = [[t for loop in _loops(m) for t in _triangulate(loop)] for m in range(256)]
    most = max(map(len, cases))
    table = np.full((256, most, 3), -1, dtype=np.int64)
    for m, triangles in enumerate(cases):
        if triangles:
            table[m, :len(triangles)] = triangles
    counts = np.array([len(t) for t in cases], dtype=np.int64)
    return _read_only(table), _read_only(counts)


@lru_cache(maxsize=1)
def _tables() -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """(CASES, COUNTS, all cases' triangles in a row, where each case's begin), made when first needed:
    a load that marches nothing does not pay for the table."""
    cases, counts = _table()
    flat = _read_only(cases[np.arange(cases.shape[1])[None, :] < counts[:, None]])
    return cases, counts, flat, _read_only(np.cumsum(counts) - counts)


def __getattr__(name: str):
    """CASES (256, T, 3): the triangles of each case (bit c set: corner c inside) as cube edges, −1 padded;
    COUNTS (256,): how many. Case 0 and 255 have none; no case has more than T."""
    if name == "CASES":
        return _tables()[0]
    if name == "COUNTS":
        return _tables()[1]
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")


_BASE = _read_only(CORNERS[EDGES[:, 0]])                                         # each edge's lower corner


# -- one box --------------------------------------------------------------------------------
class Marched:
    """What marching one box of samples found, indices local to the box.

    Triangles (M): `cubes` (M, 3) the cube of each (its lowest point, in the
    box), in ascending order; `edges` (M, 3) its vertices, as edges flat in
    (nx, ny, nz, 3) (a point, then its axis). Vertices (K): `crossing` (K,)
    the edges the surface crosses, flat likewise, ascending; `points` (K, 3)
    and `axes` (K,) the same edges as a point and an axis; `positions`
    (K, 3) the vertex on each, in world units.
    """

    __slots__ = ("cubes", "edges", "crossing", "points", "axes", "positions")

    def __init__(self, cubes, edges, crossing, points, axes, positions) -> None:
        self.cubes, self.edges, self.crossing = cubes, edges, crossing
        self.points, self.axes, self.positions = points, axes, positions


def march(values: np.ndarray, level, lo, cell: float) -> Marched:
    """March the cubes of one box of samples: values (nx, ny, nz) at lattice points lo + (i, j, k).

    Every cube of the box and every edge of its points are looked at; the
    vertex on a crossing edge is computed from the values at its ends and
    its global lattice index alone, so the same edge gets the same position
    bit for bit from any box holding it.
    """
    nx, ny, nz = values.shape
    inside = values > level
    bits = inside.view(np.uint8)
    # each cube's case, its 8 corner bits gathered one axis at a time (corner c has bit c)
    code = bits[:, :, :-1] | (bits[:, :, 1:] << np.uint8(4))
    code = code[:, :-1] | (code[:, 1:] << np.uint8(2))
    code = code[:-1] | (code[1:] << np.uint8(1))
    active = np.flatnonzero((code.reshape(-1) - np.uint8(1)) < np.uint8(254))  # not all out, not all in
    case = code.reshape(-1)[active]
    _, case_counts, flat, case_start = _tables()
    counts = case_counts[case]
    first = np.cumsum(counts) - counts  # where each cube's triangles start among the M
    rows = flat[np.repeat(case_start[case] - first, counts) + np.arange(int(counts.sum()))]  # (M, 3) cube edges
    ci, rest = np.divmod(active, (ny - 1) * (nz - 1))
    cj, ck = np.divmod(rest, nz - 1)
    cubes = np.repeat(np.stack([ci, cj, ck], axis=1), counts, axis=0)
    point = np.repeat(((ci * ny + cj) * nz + ck) * 3, counts)
    edge_flat = ((_BASE[:, 0] * ny + _BASE[:, 1]) * nz + _BASE[:, 2]) * 3 + EDGE_AXIS  # (12,)
    edges = point[:, None] + edge_flat[rows]

    across = np.zeros((nx, ny, nz, 3), dtype=bool)
    np.not_equal(inside[:-1], inside[1:], out=across[:-1, :, :, 0])
    np.not_equal(inside[:, :-1], inside[:, 1:], out=across[:, :-1, :, 1])
    np.not_equal(inside[:, :, :-1], inside[:, :, 1:], out=across[:, :, :-1, 2])
    crossing = np.flatnonzero(across)
    p, axes = np.divmod(crossing, 3)
    i, rest = np.divmod(p, ny * nz)
    j, k = np.divmod(rest, nz)
    points = np.stack([i, j, k], axis=1)
    # the vertex t of the way along its edge, from the values at both ends (t kept off the ends)
    flat = values.reshape(-1)
    v0 = flat[p]
    t = (level - v0) / (flat[p + np.array([ny * nz, nz, 1])[axes]] - v0)
    np.clip(t, T_MIN, 1.0 - T_MIN, out=t)
    positions = (points + np.asarray(lo)).astype(np.float64)
    positions[np.arange(len(p)), axes] += t
    positions *= cell
    return Marched(cubes, edges, crossing, points, axes, positions)


def _numbered(m: Marched, size: int, numbers: np.ndarray) -> np.ndarray:
    """The triangles of `m` as vertex numbers, given the number of each crossing edge (K,)."""
    if size * 3 <= _DENSE:  # a table over every edge of the box: one write, one read
        index = np.empty(size * 3, dtype=np.int64)
        index[m.crossing] = numbers
        return index[m.edges]
    return numbers[np.searchsorted(m.crossing, m.edges)]  # a big box: no table of its size


# -- a surface kept across changes ----------------------------------------------------------
class LatticeSurface:
    """The level surface of one field on one lattice, kept to be updated where the field changed.

    `build(values, lo)` marches every cube of a box of samples (outside
    which the field is below the level); `update(sample, a, b)` marches
    again only the cubes with a corner among the points a..b whose values
    changed, drops the triangles and vertices found there before, and
    merges in the new ones; `geometry()` is the mesh. Vertices
    and triangles are kept sorted by their keys (lattice edge, lattice cube)
    so the mesh is the same whatever sequence of updates led to it.

    Memory: the mesh's arrays (shared with the geometry handed out) and one
    int64 key per vertex and per triangle; no samples are kept.
    """

    __slots__ = ("cell", "level", "anchor", "vkeys", "vertices", "ckeys", "faces", "marched", "_geometry")

    def __init__(self, cell: float, level) -> None:
        self.cell = float(cell)
        self.level = level  # of the samples' kind: integer samples are compared and differenced exactly
        self.anchor = np.zeros(3, dtype=np.int64)
        self.vkeys = np.zeros(0, dtype=np.int64)       # (K,) edge keys, ascending
        self.vertices = np.zeros((0, 3))               # (K, 3)
        self.ckeys = np.zeros(0, dtype=np.int64)       # (M,) cube keys, non-decreasing
        self.faces = np.zeros((0, 3), dtype=np.int64)  # (M, 3) vertex indices
        self.marched = 0                               # cubes marched by the last build or update
        self._geometry: Geometry | None = None

    # keys: a lattice point p relative to the anchor, r = p − anchor in [0, _SPAN)³, is
    # ((r0 · _SPAN) + r1) · _SPAN + r2; an edge is point · 3 + axis; a cube is its lowest point's

    def holds(self, lo, hi) -> bool:
        """Whether the points lo..hi fit within the span of keys this surface can hold."""
        lo, hi = np.asarray(lo) - self.anchor, np.asarray(hi) - self.anchor
        return bool((lo >= 0).all() and (hi < _SPAN).all())

    def build(self, values: np.ndarray, lo) -> None:
        """March every cube of a box of samples: values (nx, ny, nz) at lattice points lo + (i, j, k).

        The field must be below the level beyond the box (so the surface
        is closed inside it).
        """
        lo = np.asarray(lo, dtype=np.int64)
        self.anchor = lo + np.array(values.shape) // 2 - _SPAN // 2
        m = march(values, self.level, lo, self.cell)
        self.vkeys = self._keys(m.points, lo, m.axes)
        self.vertices = m.positions
        self.ckeys = self._keys(m.cubes, lo)
        self.faces = _numbered(m, values.size, np.arange(len(m.crossing)))
        self.marched = int(np.prod([n - 1 for n in values.shape]))
        self._geometry = None

    def _keys(self, points: np.ndarray, lo, axes: np.ndarray | None = None) -> np.ndarray:
        """Surface keys of points (N, 3) of a box whose first point is lo: of cubes, or with axes, of edges."""
        r = np.asarray(lo, dtype=np.int64) - self.anchor
        key = (points[:, 0] * _SPAN + points[:, 1]) * _SPAN + points[:, 2] + ((r[0] * _SPAN + r[1]) * _SPAN + r[2])
        return key if axes is None else key * 3 + axes

    def _unkey(self, key: np.ndarray, *, edges: bool):
        """Lattice indices (i, j, k) (and the axis, for edges) of surface keys."""
        if edges:
            key, axis = np.divmod(key, 3)
        k = (key & (_SPAN - 1)) + self.anchor[2]
        j = ((key >> _BITS) & (_SPAN - 1)) + self.anchor[1]
        i = (key >> (2 * _BITS)) + self.anchor[0]
        return (i, j, k, axis) if edges else (i, j, k)

    def update(self, sample, a, b) -> bool:
        """Re-march where the values of points a..b (inclusive, int triples) changed.

        The cubes with a corner among those points (a − 1 .. b) are marched
        again from `sample(a − 1, b + 1)`; the vertices on edges with an end
        among them are computed again; everything else is kept. False, with
        the surface unchanged, when it cannot be done (the box lies beyond
        the span of keys, or the kept surface disagrees with the field at
        the box's border): build afresh then.
        """
        a = np.asarray(a, dtype=np.int64)
        b = np.asarray(b, dtype=np.int64)
        lo, hi = a - 1, b + 1
        if not self.holds(lo, hi):
            return False
        values = sample(lo, hi)
        m = march(values, self.level, lo, self.cell)
        shape = values.shape
        # the new vertices: on the box's crossing edges with an end among the changed points
        between = (m.points >= 1) & (m.points <= np.array(shape) - 2)
        between[np.arange(len(m.axes)), m.axes] = True  # along its own axis an edge always has an end there
        changed = between.all(axis=1)
        box_keys = self._keys(m.points, lo, m.axes)
        new_keys = box_keys[changed]
        new_pos = m.positions[changed]
        # everything that may go lies in the slab of lattice x from a − 1 to b: a run of each array
        r0, r1 = lo[0] - self.anchor[0], b[0] - self.anchor[0] + 1
        v0, v1 = np.searchsorted(self.vkeys, (r0 * _SPAN * _SPAN * 3, r1 * _SPAN * _SPAN * 3))
        t0, t1 = np.searchsorted(self.ckeys, (r0 * _SPAN * _SPAN, r1 * _SPAN * _SPAN))
        oi, oj, ok, oaxis = self._unkey(self.vkeys[v0:v1], edges=True)
        gone = (((oi >= a[0]) | ((oaxis == 0) & (oi == lo[0]))) & (oi <= b[0])
                & ((oj >= a[1]) | ((oaxis == 1) & (oj == lo[1]))) & (oj <= b[1])
                & ((ok >= a[2]) | ((oaxis == 2) & (ok == lo[2]))) & (ok <= b[2]))
        keep = ~gone
        ci, cj, ck = self._unkey(self.ckeys[t0:t1], edges=False)
        tkeep = ~((ci >= lo[0]) & (ci <= b[0]) & (cj >= lo[1]) & (cj <= b[1]) & (ck >= lo[2]) & (ck <= b[2]))
        # the slab's vertices: the kept and the new merged, both already in key order
        keys = np.concatenate([self.vkeys[v0:v1][keep], new_keys])
        order = np.argsort(keys, kind="stable")
        where = np.empty_like(order)
        where[order] = np.arange(len(order))
        n_kept = len(keys) - len(new_keys)
        shift = len(keys) - (v1 - v0)
        renumber = np.arange(len(self.vkeys), dtype=np.int64)
        renumber[v1:] += shift
        renumber[v0:v1][keep] = v0 + where[:n_kept]
        vkeys = np.concatenate([self.vkeys[:v0], keys[order], self.vkeys[v1:]])
        vertices = np.concatenate([self.vertices[:v0],
                                   np.concatenate([self.vertices[v0:v1][keep], new_pos])[order],
                                   self.vertices[v1:]])
        # the box's triangles, their vertices found by key (new, or kept at the box's border)
        at = np.searchsorted(vkeys, box_keys)
        if len(at) and (at[-1] >= len(vkeys) or not np.array_equal(vkeys[at], box_keys)):
            return False  # the kept surface disagrees with the field at the box's border
        # the slab's triangles: the kept (renumbered) and the new merged in cube order; before the
        # slab, triangles keep their vertices' numbers, but for the layer just before it, whose
        # cubes reach the slab's first vertices; after it, every number moves by the same shift
        tp = int(np.searchsorted(self.ckeys, (r0 - 1) * _SPAN * _SPAN))
        ckeys = np.concatenate([self.ckeys[t0:t1][tkeep],
                                self._keys(m.cubes, lo)])
        torder = np.argsort(ckeys, kind="stable")
        middle = np.concatenate([renumber[self.faces[t0:t1][tkeep]], _numbered(m, values.size, at)])[torder]
        after = len(self.faces) - t1
        faces = np.empty((t0 + len(middle) + after, 3), dtype=np.int64)
        faces[:tp] = self.faces[:tp]
        np.take(renumber, self.faces[tp:t0], out=faces[tp:t0])
        faces[t0:t0 + len(middle)] = middle
        np.add(self.faces[t1:], shift, out=faces[t0 + len(middle):])
        self.faces = faces
        self.ckeys = np.concatenate([self.ckeys[:t0], ckeys[torder], self.ckeys[t1:]])
        self.vkeys, self.vertices = vkeys, vertices
        self.marched = int(np.prod([n - 1 for n in shape]))
        self._geometry = None
        return True

    def geometry(self) -> Geometry:
        """The mesh: vertices (K, 3) and triangles (M, 3), read-only, shared until the next change."""
        if self._geometry is None:
            v = self.vertices
            v.flags.writeable = False
            self._geometry = Geometry.from_triangles(v, self.faces)
        return self._geometry
