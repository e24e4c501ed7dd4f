"""Mesh modelling operations: a `MeshState` and evaluated arguments in, the state changed.

In: the working state of one mesh (`MeshState`: shared vertices, triangles,
the selected vertex and the range and decay of influence) and an operation's
evaluated arguments (floats, `(x, y, z)` tuples, strings, defaults filled).
Out: the same state, changed in place. The operations written after a mesh
primitive or a `cast to mesh` run in the order written on one state
(DESIGN.md §5), so `select(<p>) range(5) decay("bell") pull(3)` selects a
vertex, sets how far and how softly a change spreads from it, then pulls.

Decisions, with their reasons:

- **Triangles only.** A state holds (M, 3) triangles: every operation below
  (normals, Loop subdivision, extrusion) is simplest and exact on triangles,
  and a mesh made of quads or larger polygons is fan-triangulated when it
  becomes a state (`Geometry.triangles`).
- **The selection is a vertex index** and survives the operations that follow:
  `subdivide` keeps the old vertices first (at their new positions), `extrude`
  and the casts only append, `smooth`, `twist` and `pull` move vertices but
  never renumber them.
- **Distances are straight-line** (Euclidean, from where the selected vertex
  is when the operation runs), not measured over the surface.
- **Decay**, with d the distance from the selected vertex and r the range,
  weight w(d) = 0 for d >= r and, for d < r::

      bell      w = (1 - (d/r)^2)^2     smooth: flat at the top and at the rim
      linear    w = 1 - d/r             a cone
      constant  w = 1                   a plateau

  The selected vertex always has weight 1, even with range 0 (then it moves
  alone).
- **Smoothing is Taubin's λ|μ filter** (λ = 0.5, μ = −0.53, uniform
  "umbrella" weights; Taubin 1995): plain Laplacian smoothing shrinks a mesh
  towards its centroid, the alternating negative step undoes that shrinkage
  while still removing the high-frequency roughness. The price: next to a
  sharp step (the cliff of `decay("constant")`) it rings like any filter
  that keeps size, overshooting by some per cent (10% after 3 rounds on a
  plateau of the hill, more after many). Boundary vertices (on an
  edge used by one face, or more than two) hold still, so an open patch keeps
  its outline and stays attached to whatever it was built against.
- **Whole-number arguments** (`subdivide(n)`, `smooth(n)`) are rounded to the
  nearest integer (halves up), since an animated count passes through
  fractions; `extrude`'s face number must be whole (within 1e-6), since
  rounding it would silently extrude another face.
- **Bounds**: at most `MAX_SUBDIVIDE_ROUNDS` rounds of subdivision (each
  multiplies the faces by 4) and a result of at most `MAX_SUBDIVIDED_FACES`
  triangles; at most `MAX_SMOOTH_ROUNDS` rounds of smoothing.

Every operation is vectorised NumPy: no Python loop visits vertices or faces
(only rounds are looped). Errors caused by arguments are
`CharliEvaluationError`s without a position; the kernel places them.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ..errors import CharliEvaluationError
from .base import Geometry, Operation, Param

DECAYS = ("bell", "linear", "constant")
"""The falloffs `decay` accepts (see `decay_weights`)."""

MAX_SUBDIVIDE_ROUNDS = 6
"""The most rounds one `subdivide` performs: 4^6 = 4,096 times the faces."""

MAX_SUBDIVIDED_FACES = 4_000_000
"""The most triangles a `subdivide` may produce (about 200 MB of vertices and faces)."""

MAX_SMOOTH_ROUNDS = 1000
"""The most rounds one `smooth` performs (each is two passes over the mesh)."""

TAUBIN_LAMBDA = 0.5
TAUBIN_MU = -0.53
"""Taubin's smoothing factors: shrink by λ, then inflate by μ (|μ| > λ), each round."""


# -- the working state ----------------------------------------------------------------------
@dataclass
class MeshState:
    """The working state that a chain of mesh operations changes, in place.

    vertices: (N, 3) float64, shared between the faces that meet there.
    faces: (M, 3) int64, 0-based vertex indices of triangles, counter-clockwise
    seen from the front (the right-hand rule gives the face normal).
    selection: index of the selected vertex, or None before any `select`.
    range: radius of influence around the selection (>= 0), default 1.
    decay: how influence falls off over the range: "bell", "linear" or
    "constant" (see `decay_weights`), default "bell".

    Operations replace the arrays rather than write into them, so a state made
    from a cached, read-only geometry never changes that geometry.
    """

    vertices: np.ndarray
    faces: np.ndarray
    selection: int | None = None
    range: float = 1.0
    decay: str = "bell"

    def __post_init__(self) -> None:
        self.vertices = np.asarray(self.vertices, dtype=np.float64).reshape(-1, 3)
        self.faces = np.asarray(self.faces, dtype=np.int64).reshape(-1, 3)

    @classmethod
    def from_geometry(cls, g: Geometry) -> "MeshState":
        """A fresh state from a surface geometry: its vertices copied, its faces
        fan-triangulated (quads and larger polygons become triangles).

        Vertices are not welded here (a `cast to mesh` welds); lines are dropped.
        """
        vertices = np.array(g.vertices, dtype=np.float64, copy=True).reshape(-1, 3)
        faces = np.array(g.triangles, dtype=np.int64, copy=True).reshape(-1, 3)
        if faces.size and (faces.min() < 0 or faces.max() >= len(vertices)):
            raise CharliEvaluationError(
                f"a mesh face refers to a vertex that does not exist (it has {len(vertices)} vertices)")
        return cls(vertices, faces)

    def to_geometry(self) -> Geometry:
        """The state as a `Geometry`: a read-only copy of the vertices, the
        triangles as tuples of ints (the selection, range and decay are not kept)."""
        vertices = np.array(self.vertices, dtype=np.float64, copy=True)
        vertices.flags.writeable = False
        faces = self.faces.copy()
        faces.flags.writeable = False
        # prime the Geometry's triangle cache with the array: a later `from_geometry` or
        # renderer then skips re-triangulating the tuples
        return Geometry.from_triangles(vertices, faces)


# -- pure mesh maths ------------------------------------------------------------------------
def face_normals(vertices: np.ndarray, faces: np.ndarray) -> np.ndarray:
    """(M, 3) cross products (b − a) × (c − a) of triangles (M, 3) over vertices (N, 3).

    Each has the direction of the face's normal and a length of twice its
    area, so sums of them are area-weighted.
    """
    a, b, c = vertices[faces[:, 0]], vertices[faces[:, 1]], vertices[faces[:, 2]]
    return np.cross(b - a, c - a)


def vertex_normal(vertices: np.ndarray, faces: np.ndarray, index: int) -> np.ndarray | None:
    """The unit normal (3,) at one vertex: the area-weighted mean of the normals
    of the triangles around it; None when it has none (no faces, or they cancel).
    """
    around = faces[(faces == index).any(axis=1)]
    total = face_normals(vertices, around).sum(axis=0)
    length = float(np.linalg.norm(total))
    if not length > 0.0 or not math.isfinite(length):
        return None
    return total / length


def unique_edges(faces: np.ndarray, n_vertices: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The undirected edges of triangles (M, 3) over `n_vertices` vertices.

    Returns edges (E, 2) int64 with edges[:, 0] < edges[:, 1], sorted;
    face_edges (M, 3): the edge index of each face's sides (a, b), (b, c),
    (c, a); and counts (E,): how many faces use each edge (1 on a boundary,
    2 inside a manifold surface).
    """
    sides = faces[:, [0, 1, 1, 2, 2, 0]].reshape(-1, 2)
    lo, hi = np.minimum(sides[:, 0], sides[:, 1]), np.maximum(sides[:, 0], sides[:, 1])
    n = np.int64(max(n_vertices, 1))
    keys, inverse, counts = np.unique(lo * n + hi, return_inverse=True, return_counts=True)
    edges = np.stack([keys // n, keys % n], axis=1)
    return edges, inverse.reshape(-1, 3), counts


def _columns(vertices: np.ndarray) -> list[np.ndarray]:
    """The x, y and z coordinates of (N, 3) vertices as three contiguous (N,) arrays."""
    return [np.ascontiguousarray(vertices[:, c]) for c in range(3)]


def _gather_add(columns: list[np.ndarray], to: np.ndarray, frm: np.ndarray, size: int) -> list[np.ndarray]:
    """Per coordinate, (size,) sums of columns[c][frm[k]] into row to[k].

    One bincount per contiguous coordinate column: about three times faster
    than gathering (K, 3) rows and summing strided columns, and ten times
    faster than `np.add.at`.
    """
    return [np.bincount(to, weights=col[frm], minlength=size) for col in columns]


def decay_weights(distances: np.ndarray, radius: float, decay: str) -> np.ndarray:
    """Influence weights in [0, 1] for distances (K,) from the selection.

    0 at distances >= radius; below it "bell" gives (1 − (d/r)²)², "linear"
    gives 1 − d/r and "constant" gives 1. A radius of 0 gives all zeros (the
    caller gives the selected vertex its weight of 1).
    """
    if decay not in DECAYS:
        raise CharliEvaluationError(f"unknown decay {decay!r}: use one of {', '.join(map(repr, DECAYS))}")
    d = np.asarray(distances, dtype=np.float64)
    if radius <= 0.0:
        return np.zeros_like(d)
    inside = d < radius
    u = np.where(inside, d / radius, 1.0)
    if decay == "bell":
        w = (1.0 - u * u) ** 2
    elif decay == "linear":
        w = 1.0 - u
    else:  # "constant"
        w = np.ones_like(u)
    return np.where(inside, w, 0.0)


def loop_subdivide(vertices: np.ndarray, faces: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """One round of Loop subdivision (Loop 1987): (N, 3), (M, 3) in; (N + E, 3), (4M, 3) out.

    Every triangle splits into four at its edge midpoints, then points move
    towards the limit surface: an old vertex with k neighbours becomes
    (1 − kβ)v + β Σ neighbours, β = (5/8 − (3/8 + cos(2π/k)/4)²)/k; a new
    edge point is 3/8 (a + b) + 1/8 (c + d) from the edge's ends a, b and the
    opposite corners c, d. Boundary (and non-manifold) edges follow the curve
    rules: an edge point is their midpoint, an old boundary vertex becomes
    3/4 v + 1/4 (mean of its boundary neighbours), so a flat open patch stays
    flat with the same outline. Old vertices keep their indices; edge point i
    is vertex N + i; face f's four children are faces 4f to 4f + 3, the corner
    triangles at its vertices a, b, c then the middle one.
    """
    n = len(vertices)
    if len(faces) == 0:
        return vertices.copy(), faces.copy()
    edges, face_edges, counts = unique_edges(faces, n)
    ea, eb = edges[:, 0], edges[:, 1]
    n_edges = len(edges)

    cols = _columns(vertices)
    both_to = np.concatenate([ea, eb])    # each edge seen from both ends
    both_frm = np.concatenate([eb, ea])

    # new edge points
    opposite = faces[:, [2, 0, 1]].reshape(-1)  # the corner facing each side (a,b), (b,c), (c,a)
    opp_sum = np.stack(_gather_add(cols, face_edges.reshape(-1), opposite, n_edges), axis=1)
    ends = vertices[ea] + vertices[eb]
    interior = counts == 2
    edge_points = np.where(interior[:, None], 0.375 * ends + 0.125 * opp_sum, 0.5 * ends)

    # old vertices moved
    valence = np.bincount(both_to, minlength=n)
    ring = np.stack(_gather_add(cols, both_to, both_frm, n), axis=1)
    with np.errstate(divide="ignore", invalid="ignore"):
        k = valence.astype(np.float64)
        beta = np.where(valence > 0, (0.625 - (0.375 + 0.25 * np.cos(2.0 * np.pi / k)) ** 2) / k, 0.0)
    moved = (1.0 - k * beta)[:, None] * vertices + beta[:, None] * ring
    rim = ~interior
    if rim.any():
        b_to = np.concatenate([ea[rim], eb[rim]])
        b_frm = np.concatenate([eb[rim], ea[rim]])
        b_valence = np.bincount(b_to, minlength=n)
        b_ring = np.stack(_gather_add(cols, b_to, b_frm, n), axis=1)
        on_rim = b_valence > 0
        moved[on_rim] = 0.75 * vertices[on_rim] + 0.25 * b_ring[on_rim] / b_valence[on_rim, None]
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


def taubin_smooth(vertices: np.ndarray, faces: np.ndarray, rounds: int,
                  lam: float = TAUBIN_LAMBDA, mu: float = TAUBIN_MU) -> np.ndarray:
    """`rounds` rounds of Taubin λ|μ smoothing: (N, 3), (M, 3) in, (N, 3) out.

    Each round moves every interior vertex by λ·L(v), then by μ·L(v), where
    L(v) is the mean of its edge neighbours minus v (uniform weights).
    Vertices on a boundary or non-manifold edge, and vertices on no edge,
    hold still. The faces do not change.
    """
    n = len(vertices)
    if rounds <= 0 or len(faces) == 0:
        return np.array(vertices, dtype=np.float64, copy=True)
    edges, _, counts = unique_edges(faces, n)
    to = np.concatenate([edges[:, 0], edges[:, 1]])
    frm = np.concatenate([edges[:, 1], edges[:, 0]])
    valence = np.bincount(to, minlength=n)
    free = valence > 0
    free[edges[counts != 2].reshape(-1)] = False
    # 1/valence for the vertices that move, 0 for those that hold still: a fixed vertex's
    # step is then 0 * (0 - v) = 0 and no masking is needed inside the loop
    inv = np.zeros(n)
    inv[free] = 1.0 / valence[free]
    cols = _columns(np.asarray(vertices, dtype=np.float64))
    mask = free.astype(np.float64)
    for _ in range(rounds):
        for factor in (lam, mu):
            sums = _gather_add(cols, to, frm, n)
            cols = [col + factor * (s * inv - col * mask) for col, s in zip(cols, sums)]
    return np.stack(cols, axis=1)


def twist_vertices(vertices: np.ndarray, deg_per_unit: float) -> np.ndarray:
    """(N, 3) in and out: each vertex turned about the Y axis by deg_per_unit × its y.

    The turn follows the right-hand rule about +Y, as `rotatey` does: a
    positive angle takes +Z towards +X, counter-clockwise seen from above.
    """
    theta = np.radians(deg_per_unit * vertices[:, 1])
    c, s = np.cos(theta), np.sin(theta)
    x, z = vertices[:, 0], vertices[:, 2]
    return np.stack([c * x + s * z, vertices[:, 1], c * z - s * x], axis=1)


def extrude_face(vertices: np.ndarray, faces: np.ndarray, index: int,
                 distance: float) -> tuple[np.ndarray, np.ndarray]:
    """Extrude triangle `index` (0-based) along its unit normal by `distance`.

    (N, 3), (M, 3) in; (N + 3, 3), (M + 6, 3) out. Three new vertices (N, N+1,
    N+2) are copies of the face's corners a, b, c moved by distance × normal;
    the face keeps its index and now uses them (so the surface stays closed
    if it was); six side triangles, two per edge, are appended in the order
    of the sides (a, b), (b, c), (c, a), wound to face outwards (inwards into
    the dent for a negative distance). Raises `CharliEvaluationError` for a
    face with no area, which has no normal.
    """
    tri = faces[index]
    corners = vertices[tri]
    normal = np.cross(corners[1] - corners[0], corners[2] - corners[0])
    length = float(np.linalg.norm(normal))
    scale = float(np.max(np.abs(corners - corners[0]))) ** 2
    if not length > 1e-14 * scale or not math.isfinite(length):
        raise CharliEvaluationError(f"extrude: face {index + 1} has no area, so no normal to extrude along")
    top = corners + (distance / length) * normal
    n = len(vertices)
    a, b, c = (int(i) for i in tri)
    a2, b2, c2 = n, n + 1, n + 2
    new_faces = faces.copy()
    new_faces[index] = (a2, b2, c2)
    sides = np.array([(a, b, b2), (a, b2, a2),
                      (b, c, c2), (b, c2, b2),
                      (c, a, a2), (c, a2, c2)], dtype=np.int64)
    return np.concatenate([vertices, top]), np.concatenate([new_faces, sides])


# -- argument checks ------------------------------------------------------------------------
def _finite(value: float, what: str) -> float:
    value = float(value)
    if not math.isfinite(value):
        raise CharliEvaluationError(f"{what} must be a finite number, not {value!r}")
    return value


def _rounds(value: float, op: str, most: int) -> int:
    """A count of rounds: rounded to the nearest whole number (halves up), 0 to `most`."""
    value = _finite(value, f"{op}'s number of rounds")
    n = math.floor(value + 0.5)
    if n < 0:
        raise CharliEvaluationError(f"{op}({value:g}): the number of rounds cannot be negative")
    if n > most:
        raise CharliEvaluationError(f"{op}({value:g}): at most {most} rounds at a time")
    return n


def _selected(state: MeshState, op: str) -> int:
    if state.selection is None:
        raise CharliEvaluationError(f"{op} needs a selected vertex: put select(<x,y,z>) before it")
    if not 0 <= state.selection < len(state.vertices):
        raise CharliEvaluationError(f"{op}: the selected vertex no longer exists")
    return state.selection


# -- the operations -------------------------------------------------------------------------
class Select(Operation):
    """Select the vertex of the mesh nearest to a point.

    select(<p>): the point, in the mesh's own coordinates. The selection is
    where `pull` acts and what `range` is measured from; it stays on the same
    vertex through the operations that follow (which may move it). When two
    vertices are equally near, the one made first is chosen.
    """

    name = "select"
    thesis = "§3.3"
    example = "grid(20, 20, 1) cast to mesh select(<2, 0, 3>) range(4) pull(2);"
    params = (Param("point", "point", unit="scene units"),)

    def apply(self, state: MeshState, args: tuple) -> None:
        p = np.asarray(args[0], dtype=np.float64)
        if not np.all(np.isfinite(p)):
            raise CharliEvaluationError("select: the point must have finite coordinates")
        if len(state.vertices) == 0:
            raise CharliEvaluationError("select: the mesh has no vertices")
        state.selection = int(np.argmin(((state.vertices - p) ** 2).sum(axis=1)))


class Range(Operation):
    """Set the radius of influence around the selected vertex.

    range(r): the radius (>= 0, default 1 before any `range`), a straight-line
    distance in the mesh's units. Vertices this far or further from the
    selection are not moved by `pull`; with range(0) only the selected vertex
    moves.
    """

    name = "range"
    thesis = "§3.3"
    example = "grid(20, 20, 1) cast to mesh select(<0, 0, 0>) range(6) pull(2);"
    params = (Param("r", low=0.0, unit="scene units"),)

    def apply(self, state: MeshState, args: tuple) -> None:
        r = _finite(args[0], "range")
        if r < 0.0:
            raise CharliEvaluationError(f"range({r:g}): the radius cannot be negative")
        state.range = r


class Decay(Operation):
    """Set how influence falls off with distance from the selected vertex.

    decay("bell" | "linear" | "constant"): with d the distance and r the
    range, a vertex is moved by the weight w times the full amount, where
    w = 0 from d = r on, and below it
      "bell":     w = (1 − (d/r)²)², a smooth hill (the default);
      "linear":   w = 1 − d/r, a cone;
      "constant": w = 1, a plateau with a cliff at the range.
    """

    name = "decay"
    thesis = "§3.3"
    example = 'grid(20, 20, 1) cast to mesh select(<0, 0, 0>) range(5) decay("linear") pull(2);'
    params = (Param("falloff", kind="string", choices=DECAYS),)

    def apply(self, state: MeshState, args: tuple) -> None:
        falloff = args[0]
        if falloff not in DECAYS:
            raise CharliEvaluationError(
                f"decay({falloff!r}): use one of {', '.join(f'{d!r}' for d in DECAYS)}")
        state.decay = falloff


class Pull(Operation):
    """Pull the selected vertex and its neighbourhood along the surface normal.

    pull(d): the distance the selected vertex moves (negative pushes in). It
    moves along its normal (the area-weighted mean of the normals of the
    faces around it); every vertex within the range moves the same way by d
    times its decay weight, so the selection moves exactly d and vertices at
    the range or beyond stay put. Needs a `select` before it.
    """

    name = "pull"
    thesis = "§3.3"
    example = "grid(20, 20, 1) cast to mesh select(<0, 0, 0>) range(5) pull({ 0 at 0 sec ease 3 at 2 sec });"
    params = (Param("d", unit="scene units"),)

    def apply(self, state: MeshState, args: tuple) -> None:
        d = _finite(args[0], "pull's distance")
        index = _selected(state, "pull")
        normal = vertex_normal(state.vertices, state.faces, index)
        if normal is None:
            raise CharliEvaluationError("pull: the selected vertex has no normal (it is on no face with area)")
        v = state.vertices
        distances = np.sqrt(((v - v[index]) ** 2).sum(axis=1))
        weights = decay_weights(distances, state.range, state.decay)
        weights[index] = 1.0
        moving = weights > 0.0
        out = v.copy()
        out[moving] += (d * weights[moving])[:, None] * normal
        state.vertices = out


class Extrude(Operation):
    """Extrude one triangle of the mesh along its normal, adding side walls.

    extrude(face, distance): the face number, counted from 1 in the order the
    mesh's triangles were made (a quad of the source counts as two), and the
    distance to move it (negative makes a dent). The face keeps its number;
    its three corners are new vertices, and six side triangles are added
    after the existing faces.
    """

    name = "extrude"
    thesis = "§3.3"
    example = "cube(1) cast to mesh extrude(4, 2);"
    params = (Param("face", low=1.0, unit="face number"), Param("distance", unit="scene units"))

    def apply(self, state: MeshState, args: tuple) -> None:
        face = _finite(args[0], "extrude's face number")
        distance = _finite(args[1], "extrude's distance")
        count = len(state.faces)
        whole = math.floor(face + 0.5)
        if abs(face - whole) > 1e-6:
            raise CharliEvaluationError(f"extrude: the face number must be a whole number, not {face:g}")
        if not 1 <= whole <= count:
            valid = f"faces 1 to {count}" if count else "no faces"
            raise CharliEvaluationError(f"extrude: there is no face {whole}: the mesh has {valid}")
        state.vertices, state.faces = extrude_face(state.vertices, state.faces, whole - 1, distance)


class Subdivide(Operation):
    """Refine the mesh by Loop subdivision, making it smoother and finer.

    subdivide(n): the number of rounds (default 1; rounded to a whole number;
    0 to 6). Each round splits every triangle into four and moves the points
    towards a smooth limit surface; an open edge stays a smooth curve. Each
    round adds one vertex per edge and multiplies the faces by four, so a
    result of more than 4,000,000 triangles is refused. The existing vertices
    keep their numbers, so a selection stays on the same vertex.
    """

    name = "subdivide"
    example = "cube(1) cast to mesh subdivide(2);"
    params = (Param("n", default=1.0, low=0.0, high=float(MAX_SUBDIVIDE_ROUNDS), unit="rounds"),)

    def apply(self, state: MeshState, args: tuple) -> None:
        rounds = _rounds(args[0], "subdivide", MAX_SUBDIVIDE_ROUNDS)
        if len(state.faces) * 4 ** rounds > MAX_SUBDIVIDED_FACES:
            raise CharliEvaluationError(
                f"subdivide({rounds}): {len(state.faces):,} triangles would become "
                f"{len(state.faces) * 4 ** rounds:,}, more than the {MAX_SUBDIVIDED_FACES:,} allowed")
        v, f = state.vertices, state.faces
        for _ in range(rounds):
            v, f = loop_subdivide(v, f)
        state.vertices, state.faces = v, f


class Smooth(Operation):
    """Smooth the mesh, evening out bumps without shrinking it.

    smooth(n): the number of rounds (default 1; rounded to a whole number;
    0 to 1000). Each round moves every vertex towards the mean of its
    neighbours and then slightly back out (Taubin's λ|μ smoothing, λ = 0.5,
    μ = −0.53), which removes roughness while keeping the overall size
    (next to a sharp step, such as a plateau's cliff, it overshoots a
    little). The vertices on the open edge of a surface stay put; no vertex
    or face is added or removed.
    """

    name = "smooth"
    example = 'grid(20, 20, 1) cast to mesh select(<0, 0, 0>) range(4) decay("constant") pull(2) smooth(3);'
    params = (Param("n", default=1.0, low=0.0, high=float(MAX_SMOOTH_ROUNDS), unit="rounds"),)

    def apply(self, state: MeshState, args: tuple) -> None:
        rounds = _rounds(args[0], "smooth", MAX_SMOOTH_ROUNDS)
        state.vertices = taubin_smooth(state.vertices, state.faces, rounds)


class Twist(Operation):
    """Twist the mesh about the Y (up) axis, more the higher a point is.

    twist(deg_per_unit): degrees of turn per unit of height; each vertex
    turns about the Y axis by deg_per_unit × its y coordinate, in the sense of
    `rotatey` (counter-clockwise seen from above). Vertices at y = 0 stay put.
    """

    name = "twist"
    example = "cube(1) scale(0.5, 3, 0.5) cast to mesh subdivide(2) twist(30);"
    params = (Param("deg_per_unit", unit="degrees per scene unit"),)

    def apply(self, state: MeshState, args: tuple) -> None:
        rate = _finite(args[0], "twist's degrees per unit")
        state.vertices = twist_vertices(state.vertices, rate)


SHIPPED_OPERATIONS: tuple = (Select, Range, Decay, Pull, Extrude, Subdivide, Smooth, Twist)
"""The shipped mesh operations, in the order DESIGN.md §5 lists them."""
