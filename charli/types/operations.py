"""Mesh modelling operations: a `MeshState` and evaluated arguments in, the state changed.

In: the working state of one mesh (`MeshState`: shared vertices, polygon
faces, the selected vertex and the range and decay of influence) and an operation's
evaluated arguments (floats, `(x, y, z)` tuples, strings, defaults filled).
Out: the same state, changed in place. The operations written after a mesh
primitive or a `cast to mesh` run in the order written on one state
(DESIGN.md §5), so `select(<p>) range(5) decay("bell") pull(3)` selects a
vertex, sets how far and how softly a change spreads from it, then pulls.

Decisions, with their reasons:

- **Polygons.** A state holds the mesh's faces as written, polygons of any
  size packed as (offsets, indices) (`charli.types.polygons`): `extrude`
  pushes out a whole face, `pull` and `smooth` follow the polygons' own
  edges and normals (a quad's diagonal is no edge), and `subdivide` is Loop
  on an all-triangle mesh and Catmull–Clark otherwise
  (`charli.types.subdivision`). Nothing here triangulates.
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
  multiplies the faces by about 4) and a result of at most
  `MAX_SUBDIVIDED_FACES` faces; at most `MAX_SMOOTH_ROUNDS` rounds of smoothing.

Every operation is vectorised NumPy: no Python loop visits vertices or faces
(only rounds are looped). Errors caused by arguments are
`CharliEvaluationError`s without a position; the kernel places them.
"""

from __future__ import annotations

import math

import numpy as np

from ..errors import CharliEvaluationError
from . import polygons
from .base import Geometry, Operation, Param
from .subdivision import catmull_clark, gather_add, loop_subdivide, subdivided_colours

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
class MeshState:
    """The working state that a chain of mesh operations changes, in place.

    vertices: (N, 3) float64, shared between the faces that meet there.
    offsets (F + 1,), indices (K,): the faces, polygons of 3 or more corners
    packed as in `charli.types.polygons`, counter-clockwise seen from the front.
    `faces` may be given instead: an (F, k) int array or a sequence of
    vertex-index sequences.
    selection: index of the selected vertex, or None before any `select`.
    range: radius of influence around the selection (>= 0), default 1.
    decay: how influence falls off over the range: "bell", "linear" or
    "constant" (see `decay_weights`), default "bell".

    Operations replace the arrays rather than write into them, so a state made
    from a cached, read-only geometry never changes that geometry.
    """

    __slots__ = ("vertices", "offsets", "indices", "selection", "range", "decay", "colours")

    def __init__(self, vertices, faces=None, *, offsets=None, indices=None, selection: int | None = None,
                 range: float = 1.0, decay: str = "bell") -> None:
        self.vertices = np.asarray(vertices, dtype=np.float64).reshape(-1, 3)
        if offsets is None:
            if faces is None or len(faces) == 0:
                offsets, indices = np.zeros(1, dtype=np.int64), polygons.EMPTY
            elif isinstance(faces, np.ndarray) and faces.ndim == 2:
                offsets, indices = polygons.uniform(faces)
            else:
                offsets, indices = polygons.pack(faces)
        self.offsets = np.asarray(offsets, dtype=np.int64)
        self.indices = np.asarray(indices, dtype=np.int64)
        self.selection = selection
        self.range = range
        self.decay = decay
        self.colours = None  # (N, 4) vertex colours, when the mesh came with them (a mesh file)

    @property
    def faces(self) -> tuple[tuple[int, ...], ...]:
        """The faces as vertex-index tuples."""
        return polygons.unpack(self.offsets, self.indices)

    @property
    def face_count(self) -> int:
        return len(self.offsets) - 1

    @property
    def all_triangles(self) -> bool:
        return bool((np.diff(self.offsets) == 3).all())

    @classmethod
    def from_geometry(cls, g: Geometry) -> "MeshState":
        """A fresh state from a surface geometry: its vertices copied, its polygons kept.

        Vertices are not welded here (a `cast to mesh` welds); lines are dropped.
        """
        vertices = np.array(g.vertices, dtype=np.float64, copy=True).reshape(-1, 3)
        offsets, indices = g.face_offsets, g.face_indices
        if indices.size and (indices.min() < 0 or indices.max() >= len(vertices)):
            raise CharliEvaluationError(
                f"a mesh face refers to a vertex that does not exist (it has {len(vertices)} vertices)")
        state = cls(vertices, offsets=offsets, indices=indices)
        state.colours = getattr(g, "colours", None)
        return state

    def to_geometry(self) -> Geometry:
        """The state as a `Geometry`: a read-only copy of the vertices and the faces
        (the selection, range and decay are not kept)."""
        vertices = np.array(self.vertices, dtype=np.float64, copy=True)
        vertices.flags.writeable = False
        if self.all_triangles:  # the triangle cache primed: a renderer then skips triangulating
            g = Geometry.from_triangles(vertices, self.indices.reshape(-1, 3))
        else:
            g = Geometry.from_polygons(vertices, self.offsets, self.indices)
        if self.colours is not None and len(self.colours) == len(vertices):
            g.colours = self.colours
        return g


# -- pure mesh maths ------------------------------------------------------------------------
def face_normals(vertices: np.ndarray, offsets: np.ndarray, indices: np.ndarray) -> np.ndarray:
    """(F, 3) face normals of packed polygons, each of length twice the face's area (Newell),
    so sums of them are area-weighted."""
    return polygons.area_vectors(vertices, offsets, indices)


def vertex_normal(vertices: np.ndarray, offsets: np.ndarray, indices: np.ndarray,
                  index: int) -> np.ndarray | None:
    """The unit normal (3,) at one vertex: the area-weighted mean of the normals
    of the faces around it; None when it has none (no faces, or they cancel).
    """
    faces = np.unique(polygons.corner_faces(offsets)[indices == index])
    if len(faces) == 0:
        return None
    normals = face_normals(vertices, offsets, indices)[faces]
    total = normals.sum(axis=0)
    length = float(np.linalg.norm(total))
    if not length > 0.0 or not math.isfinite(length):
        return None
    return total / length


def unique_edges(offsets: np.ndarray, indices: np.ndarray,
                 n_vertices: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The undirected edges of packed polygons: (edges (E, 2), corner_edges (K,), counts (E,));
    see `charli.types.polygons.polygon_edges`."""
    return polygons.polygon_edges(offsets, indices, n_vertices)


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


def taubin_smooth(vertices: np.ndarray, offsets: np.ndarray, indices: np.ndarray, rounds: int,
                  lam: float = TAUBIN_LAMBDA, mu: float = TAUBIN_MU) -> np.ndarray:
    """`rounds` rounds of Taubin λ|μ smoothing over the polygons' edges: (N, 3) in, (N, 3) out.

    Each round moves every interior vertex by λ·L(v), then by μ·L(v), where
    L(v) is the mean of its edge neighbours minus v (uniform weights).
    Vertices on a boundary or non-manifold edge, and vertices on no edge,
    hold still. The faces do not change.
    """
    # not trimesh.smoothing.filter_taubin: it gives the same points on a closed triangle mesh and is
    # no faster (bench/trimesh_ops.py), but it needs triangles (a quad's diagonal would become an edge)
    # and moves boundary vertices, where a `smooth` keeps an open patch's outline
    n = len(vertices)
    if rounds <= 0 or len(indices) == 0:
        return np.array(vertices, dtype=np.float64, copy=True)
    edges, _, counts = polygons.polygon_edges(offsets, indices, n)
    to = np.concatenate([edges[:, 0], edges[:, 1]])
    frm = np.concatenate([edges[:, 1], edges[:, 0]])
    valence = np.bincount(to, minlength=n)
    free = valence > 0
    free[edges[counts != 2].reshape(-1)] = False
    # 1/valence for the vertices that move, 0 for those that hold still: a fixed vertex's
    # step is then 0 * (0 - v) = 0 and no masking is needed inside the loop
    inv = np.zeros(n)
    inv[free] = 1.0 / valence[free]
    cols = [np.ascontiguousarray(vertices[:, c], dtype=np.float64) for c in range(3)]
    mask = free.astype(np.float64)
    for _ in range(rounds):
        for factor in (lam, mu):
            sums = gather_add(cols, to, frm, n)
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


def extrude_face(vertices: np.ndarray, offsets: np.ndarray, indices: np.ndarray, index: int,
                 distance: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Extrude face `index` (0-based), a polygon of k corners, along its unit normal by `distance`.

    (N, 3) vertices and F packed faces in; N + k vertices and F + k faces out.
    The k new vertices (N to N + k − 1) are copies of the face's corners, in
    its order, moved by distance × normal (the Newell normal, so a warped quad
    moves along its best plane's normal); the face keeps its index and now uses
    them (so the surface stays closed if it was); k side quads, one per edge,
    are appended in the order of the face's sides (c0, c1), (c1, c2), ...,
    (c(k−1), c0), each (ci, ci+1, ci+1', ci'), wound to face outwards (inwards
    into the dent for a negative distance). Raises `CharliEvaluationError` for
    a face with no area, which has no normal.
    """
    a, b = int(offsets[index]), int(offsets[index + 1])
    ring = indices[a:b]
    corners = vertices[ring]
    normal = np.cross(corners, np.roll(corners, -1, axis=0)).sum(axis=0)
    length = float(np.linalg.norm(normal))
    scale = float(np.max(np.abs(corners - corners[0]))) ** 2
    if not length > 1e-14 * scale or not math.isfinite(length):
        raise CharliEvaluationError(f"extrude: face {index + 1} has no area, so no normal to extrude along")
    top = corners + (distance / length) * normal
    n, k = len(vertices), len(ring)
    lifted = np.arange(n, n + k, dtype=np.int64)
    new_indices = indices.copy()
    new_indices[a:b] = lifted
    nxt = np.roll(np.arange(k), -1)
    sides = np.stack([ring, ring[nxt], lifted[nxt], lifted], axis=1).reshape(-1)
    new_offsets = np.concatenate([offsets, offsets[-1] + 4 * np.arange(1, k + 1)])
    return np.concatenate([vertices, top]), new_offsets, np.concatenate([new_indices, sides])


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
        normal = vertex_normal(state.vertices, state.offsets, state.indices, index)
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
    """Extrude one face of the mesh along its normal, adding side walls.

    extrude(face, distance): the face number, counted from 1 in the order the
    mesh's faces were made (a cube's are +X, −X, +Y, −Y, +Z, −Z; a grid's go
    along X, then along Z), and the distance to push the whole face out
    (negative makes a dent). The face keeps its number; its corners are new
    vertices, and one four-sided wall per edge is added after the existing
    faces.
    """

    name = "extrude"
    thesis = "§3.3"
    example = "cube(1) cast to mesh extrude(4, 2);"
    params = (Param("face", low=1.0, unit="face number"), Param("distance", unit="scene units"))

    def apply(self, state: MeshState, args: tuple) -> None:
        face = _finite(args[0], "extrude's face number")
        distance = _finite(args[1], "extrude's distance")
        count = state.face_count
        whole = math.floor(face + 0.5)
        if abs(face - whole) > 1e-6:
            raise CharliEvaluationError(f"extrude: the face number must be a whole number, not {face:g}")
        if not 1 <= whole <= count:
            valid = f"faces 1 to {count}" if count else "no faces"
            raise CharliEvaluationError(f"extrude: there is no face {whole}: the mesh has {valid}")
        ring = state.indices[state.offsets[whole - 1]:state.offsets[whole]]
        if state.colours is not None:  # the lifted corners keep their colours
            state.colours = np.concatenate([state.colours, state.colours[ring]])
        state.vertices, state.offsets, state.indices = extrude_face(
            state.vertices, state.offsets, state.indices, whole - 1, distance)


class Subdivide(Operation):
    """Refine the mesh by subdivision, making it smoother and finer.

    subdivide(n): the number of rounds (default 1; rounded to a whole number;
    0 to 6). A mesh of triangles only is refined by Loop's scheme (each round
    splits every triangle into four); any other mesh (quads, or polygons
    mixed) by Catmull–Clark's (each round makes a quad at every corner of
    every face, so after one round it is all quads). Either moves the points
    towards a smooth limit surface, and an open edge stays a smooth curve. A
    result of more than 4,000,000 faces is refused. The existing vertices
    keep their numbers, so a selection stays on the same vertex.
    """

    name = "subdivide"
    example = "cube(1) cast to mesh subdivide(2);"
    params = (Param("n", default=1.0, low=0.0, high=float(MAX_SUBDIVIDE_ROUNDS), unit="rounds"),)

    def apply(self, state: MeshState, args: tuple) -> None:
        rounds = _rounds(args[0], "subdivide", MAX_SUBDIVIDE_ROUNDS)
        if rounds == 0:
            return
        loop = state.all_triangles
        first = state.face_count * 4 if loop else len(state.indices)   # faces after one round
        total = first * 4 ** (rounds - 1)
        if total > MAX_SUBDIVIDED_FACES:
            raise CharliEvaluationError(
                f"subdivide({rounds}): {state.face_count:,} faces would become {total:,}, more than "
                f"the {MAX_SUBDIVIDED_FACES:,} allowed")
        v, offsets, indices = state.vertices, state.offsets, state.indices
        colours = state.colours
        for _ in range(rounds):
            if colours is not None:
                colours = subdivided_colours(colours, offsets, indices, loop)
            if loop:
                v, f = loop_subdivide(v, indices.reshape(-1, 3))
                offsets, indices = np.arange(len(f) + 1, dtype=np.int64) * 3, f.reshape(-1)
            else:
                v, offsets, indices = catmull_clark(v, offsets, indices)
        state.colours = colours
        state.vertices, state.offsets, state.indices = v, offsets, indices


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
        state.vertices = taubin_smooth(state.vertices, state.offsets, state.indices, rounds)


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
