"""The shipped conversions (`cast to`), and the search for a chain of them.

    SHIPPED_CONVERSIONS                          the `Conversion` entries to register
    find_chain(conversions, source, targets)     the cheapest chain from a type to any target type
    apply_chain(chain, pieces, settings)         run a chain on (Geometry, matrix) pieces

**The convert signature.** Every `Conversion.convert` here is called as

    convert(pieces: list[tuple[Geometry, np.ndarray]], settings) -> Geometry | list[Geometry]

pieces: the primitives being cast, all of the conversion's source type, each
its built Geometry (local coordinates) and a 4x4 matrix (column vectors,
`M @ [x, y, z, 1]`) placing it in the cast's coordinates — one pair with the
identity for a cast after a primitive, every primitive of the secondary
realisation for a cast after a model reference (thesis §4.5.2). settings:
the kernel's `BuildSettings` (or None for the defaults); optional fields
read with `getattr` when present: `blob_resolution`, `blob_threshold`,
`tube_radius`, `tube_segments`. Out: one Geometry, or a list of them (several
primitives of the target type, e.g. one polygon per face), in the cast's
coordinates; the caller places them under the cast's own matrix.

**Following change.** A conversion may also have a `follow(pieces, settings,
state) -> (result, state)`: the same result, computed from what it kept the
last time the same cast ran (`state`, None the first time). `apply_chain`
uses it when its caller passes a `memo` (one dict per cast, kept by the
kernel). The blob conversion follows change: a model of blobs of which one
moved is polygonised again only around that blob.

**A "mesh" Geometry is a welded polygon mesh**: faces are polygons of 3 or
more corners, kept as the source made them (a cube's squares, a grid's
quads; soft objects and tubes give triangles), vertices that coincide within
`conversions.DEFAULT_TOLERANCE` are one shared vertex (so a mesh operation
moves a corner without tearing the surface), no face repeats a vertex in a
row, no vertex is unused, and faces are counter-clockwise seen from their
front. It is what `MeshState.from_geometry` expects.

The shipped conversions (cost 1 each, so the cheapest chain is the shortest):

    polygon, cube, sphere, cylinder, cone, torus, grid, morph, lathe -> mesh
            all pieces placed, concatenated and welded into ONE mesh, their polygons
            kept (`conversions.polygons_to_mesh`): a model of 3,200 triangles becomes
            one mesh of shared vertices; a mirroring matrix keeps each face's front
    mesh -> polygon
            one polygon per face of every piece, placed (a list)
    line, polyline -> mesh
            every line of every piece placed, then a closed tube around each
            (`conversions.lines_to_tube`, radius `tube_radius` = 0.05 and
            `tube_segments` = resolution // 3 (at least 3) around), welded into one mesh
    blob -> mesh
            all the blobs of the pieces polygonised TOGETHER (so they blend) by
            `softobjects.polygonise_blobs`: each blob's centre placed by its matrix,
            its radius scaled by the matrix's mean scale |det|^(1/3) (a non-uniform
            scale does not make an ellipsoidal blob), its strength kept; following
            change through `softobjects.BlobSurfaces` (the same mesh)
"""

from __future__ import annotations

import heapq
import itertools
import math

import numpy as np

from ..errors import CharliEvaluationError
from .base import BuildSettings, Conversion, Geometry
from .conversions import DEFAULT_TOLERANCE, lines_to_tube, mesh_to_polygons, polygons_to_mesh, weld, place_vertices
from .softobjects import BlobGeometry, BlobSurfaces, blob_settings, polygonise_blobs

TUBE_RADIUS = 0.05
"""Radius of the tube a line becomes when cast to a mesh, in scene units (unless settings say)."""

Pieces = list[tuple[Geometry, np.ndarray]]
"""What every convert takes: the primitives being cast, each with its 4x4 placing matrix."""

_IDENTITY = np.eye(4)
_IDENTITY.flags.writeable = False


def _settings(settings) -> BuildSettings:
    return settings if settings is not None else BuildSettings()


_place = place_vertices  # (N, 3) vertices carried by a matrix: charli.types.conversions


def _frozen(v: np.ndarray) -> np.ndarray:
    v = np.ascontiguousarray(v, dtype=np.float64).reshape(-1, 3)
    v.flags.writeable = False
    return v


def _empty_mesh() -> Geometry:
    return Geometry.from_triangles(_frozen(np.zeros((0, 3))), np.zeros((0, 3), dtype=np.int64))


# -- the conversions ------------------------------------------------------------------------
def surfaces_to_mesh(pieces: Pieces, settings=None) -> Geometry:
    """Surface pieces (polygons, cubes, spheres, grids, ...) placed and welded into one mesh."""
    g = polygons_to_mesh(pieces)
    return g if len(g.vertices) else _empty_mesh()  # nothing with faces: still triangle-backed


def mesh_to_polygon(pieces: Pieces, settings=None) -> list[Geometry]:
    """One polygon per face of every mesh piece, placed in the cast's coordinates, in order."""
    out: list[Geometry] = []
    for g, matrix in pieces:
        if g.face_count == 0:
            continue
        faces = g.faces
        if np.linalg.det(np.asarray(matrix, dtype=np.float64)[:3, :3]) < 0.0:
            faces = tuple(f[::-1] for f in faces)  # a mirror: keep each face's front
        placed = Geometry(_frozen(_place(g.vertices, matrix)), faces=faces)
        placed.colours = getattr(g, "colours", None)
        out.extend(mesh_to_polygons(placed))
    return out


def lines_to_mesh(pieces: Pieces, settings=None) -> Geometry:
    """Every line and polyline of the pieces, placed, made into closed tubes in one welded mesh."""
    s = _settings(settings)
    radius = float(getattr(s, "tube_radius", TUBE_RADIUS))
    segments = int(getattr(s, "tube_segments", max(3, int(s.resolution) // 3)))
    vs, lines, offset = [], [], 0
    for g, matrix in pieces:
        if not g.lines:
            continue
        vs.append(_place(g.vertices, matrix))
        lines.extend(tuple(i + offset for i in line) for line in g.lines)
        offset += len(g.vertices)
    if not lines:
        return _empty_mesh()
    try:
        tube = lines_to_tube(Geometry(np.concatenate(vs), lines=tuple(lines)), radius, segments)
    except ValueError as exc:
        raise CharliEvaluationError(f"cast to mesh: {exc}") from None
    if len(tube.vertices) == 0:
        return _empty_mesh()
    vertices, faces = weld(tube.vertices, tube.triangles, DEFAULT_TOLERANCE, drop_unused=True)
    return Geometry.from_triangles(_frozen(vertices), faces)


def blob_data(pieces: Pieces) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(centres (B, 3), radii (B,), strengths (B,)) of blob pieces placed by their matrices."""
    for g, _ in pieces:
        if not isinstance(g, BlobGeometry):
            raise CharliEvaluationError(f"cast blob to mesh: {g!r} is not a blob")
    if not pieces:
        return np.zeros((0, 3)), np.zeros(0), np.zeros(0)
    m = np.array([matrix for _, matrix in pieces], dtype=np.float64).reshape(-1, 4, 4)
    c = np.array([g.centre for g, _ in pieces], dtype=np.float64)
    # all the blobs at once: centre carried by its matrix (as `place_vertices`), radius by its mean scale
    centres = np.einsum("bij,bj->bi", m[:, :3, :3], c) + m[:, :3, 3]
    projective = (m[:, 3] != (0.0, 0.0, 0.0, 1.0)).any(axis=1)
    if projective.any():
        w = np.einsum("bj,bj->b", m[:, 3, :3], c) + m[:, 3, 3]
        centres[projective] /= w[projective, None]
    scale = np.abs(np.linalg.det(m[:, :3, :3])) ** (1.0 / 3.0)
    radii = np.array([g.radius for g, _ in pieces], dtype=np.float64) * scale
    return centres, radii, np.array([g.strength for g, _ in pieces], dtype=np.float64)


def blobs_to_mesh(pieces: Pieces, settings=None) -> Geometry:
    """All the blobs of the pieces polygonised together into one welded mesh (they blend)."""
    resolution, threshold = blob_settings(settings)
    centres, radii, strengths = blob_data(pieces)
    return polygonise_blobs(centres, radii, strengths, resolution, threshold)


def follow_blobs_to_mesh(pieces: Pieces, settings, state: BlobSurfaces | None) -> tuple[Geometry, BlobSurfaces]:
    """`blobs_to_mesh` following change: the same mesh, re-marched only where blobs changed."""
    resolution, threshold = blob_settings(settings)
    centres, radii, strengths = blob_data(pieces)
    surfaces = state if isinstance(state, BlobSurfaces) else BlobSurfaces()
    return surfaces.polygonise(centres, radii, strengths, resolution, threshold), surfaces


SURFACE_TYPES = ("polygon", "cube", "sphere", "cylinder", "cone", "torus", "grid", "morph", "lathe")
"""The surface primitive types that `surfaces_to_mesh` casts to a mesh."""

# examples for the language reference where one cannot be made from the source's signature alone
_EXAMPLES = {
    "morph": "def a cube(1); end;\ndef b sphere(0.7); end;\nmorph(a, b, 0.5) cast to mesh subdivide(1);",
    "lathe": "def profile polyline(<0, 0, 0>, <0.5, 0.3, 0>, <0.3, 1, 0>, <0, 1, 0>); end;\n"
             "lathe(profile, 16) cast to mesh smooth(2);",
}
CASTING = "§3.3"  # the thesis's section on casting (its "Casting" part), for the language reference

SHIPPED_CONVERSIONS: list[Conversion] = [
    *(Conversion(t, "mesh", surfaces_to_mesh, 1.0, thesis=CASTING, example=_EXAMPLES.get(t, ""))
      for t in SURFACE_TYPES),
    Conversion("mesh", "polygon", mesh_to_polygon, 1.0, thesis=CASTING),
    Conversion("line", "mesh", lines_to_mesh, 1.0, thesis=CASTING),
    Conversion("polyline", "mesh", lines_to_mesh, 1.0, thesis=CASTING),
    Conversion("blob", "mesh", blobs_to_mesh, 1.0, follow=follow_blobs_to_mesh, thesis=CASTING),
]
"""The conversions Charli ships, for `Registry.register` (see the module docstring)."""


# -- chains ---------------------------------------------------------------------------------
def find_chain(conversions, source: str, targets) -> list[Conversion] | None:
    """The cheapest chain of conversions from type `source` to any type in `targets`.

    conversions: `Conversion` entries (costs >= 0). Dijkstra over the types,
    a chain's cost being the sum of its conversions' costs; among chains of
    equal cost the one of fewer steps, then the one using earlier-registered
    conversions, wins (so the answer is deterministic). [] when `source` is
    already a target; None when no chain exists.
    """
    targets = set(targets)
    if source in targets:
        return []
    out_edges: dict[str, list[tuple[int, Conversion]]] = {}
    for rank, conv in enumerate(conversions):
        cost = float(conv.cost)
        if not cost >= 0.0 or math.isnan(cost):
            raise ValueError(f"conversion {conv.source} -> {conv.target} has a negative cost {conv.cost!r}")
        out_edges.setdefault(conv.source, []).append((rank, conv))
    tie = itertools.count()
    # (cost, steps, ranks of the path, tiebreak, type, path)
    queue = [(0.0, 0, (), next(tie), source, ())]
    settled: set[str] = set()
    while queue:
        cost, steps, ranks, _, node, path = heapq.heappop(queue)
        if node in settled:
            continue
        settled.add(node)
        if node in targets:
            return list(path)
        for rank, conv in out_edges.get(node, ()):
            if conv.target not in settled:
                heapq.heappush(queue, (cost + float(conv.cost), steps + 1, ranks + (rank,), next(tie),
                                       conv.target, path + (conv,)))
    return None


def apply_chain(chain, pieces: Pieces, settings=None, memo: dict | None = None) -> list[Geometry]:
    """Run conversions in order: the first on `pieces`, each next one on the previous results
    (under identity matrices). Returns the last results as a list (the pieces' geometries
    themselves for an empty chain). With `memo` (a dict the caller keeps for one cast), the
    conversions that can follow change do, keeping their state in it."""
    current: list = list(pieces)
    results: list[Geometry] = [g for g, _ in current]
    for step, conv in enumerate(chain):
        if memo is not None and conv.follow is not None:
            out, memo[step, conv] = conv.follow(current, settings, memo.get((step, conv)))
        else:
            out = conv.convert(current, settings)
        results = list(out) if isinstance(out, (list, tuple)) else [out]
        current = [(g, _IDENTITY) for g in results]
    return results
