"""What renderers read from a realisation: batches of instances, their looks, the scene's bounds.

In: a `Realisation` (its primitive records, world matrices and attributes).
Out: `Batch`es — the drawable primitives grouped by shared geometry and by
how they are drawn (filled, wireframe, lines; opaque or transparent) with
the index of each instance in `realisation.prims` — and per-instance
colours (r, g, b, opacity), shininess and line widths, ready for instanced drawing; the
world-space bounding box of the scene.

Records are values shared across instances and frames, so one geometry
object stands for every instance of it: facts about a geometry (its local
bounds, its triangles and edges as index arrays) are computed once and kept
in a `GeometryCache`, keyed by `id(geometry)` and holding the geometry so
that the id stays valid. `prune()` forgets what the last frames did not use.
"""

from __future__ import annotations

import math
from operator import attrgetter
from typing import NamedTuple

import numpy as np

FILL, WIRE, LINE = "fill", "wire", "line"
CHUNK = 1 << 15   # instances worked on at a time in a frame's per-instance arrays: temporaries of a few MB

DEFAULT_SURFACE = (0.8, 0.8, 0.8)
DEFAULT_LINEWIDTH = 2.0   # pixels at 720 lines (charli.render.look.Look.linewidth)


def contrast(background) -> tuple[float, float, float]:
    """A near-black or near-white ink that shows on `background`."""
    r, g, b = background
    return (0.08, 0.08, 0.08) if 0.2126 * r + 0.7152 * g + 0.0722 * b > 0.5 else (0.92, 0.92, 0.92)


class GeometryInfo:
    """Facts about one geometry: local bounds, triangles, edges and segments as index arrays."""

    __slots__ = ("geometry", "lo", "hi", "_edges", "_segments", "_faces", "_closed", "_orientation", "used")

    def __init__(self, geometry) -> None:
        self.geometry = geometry  # holding it keeps id(geometry) valid
        v = np.asarray(geometry.vertices, dtype=np.float64)
        if len(v):
            self.lo, self.hi = v.min(axis=0), v.max(axis=0)
        else:
            self.lo = self.hi = np.zeros(3)
        self._edges = None
        self._segments = None
        self._faces = None
        self._closed = None
        self._orientation = None
        self.used = 0

    @property
    def triangles(self) -> np.ndarray:
        """(M, 3) vertex indices of the faces split into triangles."""
        return self.geometry.triangles

    @property
    def faces(self) -> list[np.ndarray]:
        """The polygons grouped by their number of corners: a list of (F, n) index arrays."""
        if self._faces is None:
            by_len: dict[int, list] = {}
            for f in self.geometry.faces:
                by_len.setdefault(len(f), []).append(f)
            self._faces = [np.asarray(fs, dtype=np.int64) for _, fs in sorted(by_len.items())]
        return self._faces

    def _directed_edges(self) -> np.ndarray:
        pairs = [np.stack([a, np.roll(a, -1, axis=1)], axis=-1).reshape(-1, 2) for a in self.faces]
        return np.concatenate(pairs) if pairs else np.zeros((0, 2), dtype=np.int64)

    @property
    def edges(self) -> np.ndarray:
        """(E, 2) vertex indices: every polygon edge once (quads keep their outline, no diagonals)."""
        if self._edges is None:
            e = self._directed_edges()
            self._edges = np.unique(np.sort(e, axis=1), axis=0) if len(e) else e
        return self._edges

    @property
    def closed(self) -> bool:
        """Whether the surface is closed: every edge is shared by exactly two faces."""
        if self._closed is None:
            e = self._directed_edges()
            if not len(e):
                self._closed = False
            else:
                _, counts = np.unique(np.sort(e, axis=1), axis=0, return_counts=True)
                self._closed = bool((counts == 2).all())
        return self._closed

    @property
    def orientation(self) -> int:
        """+1 for a closed surface whose faces all turn outwards, -1 all inwards, 0 otherwise.

        Consistently oriented and closed: every directed edge appears once and
        its reverse once; outwards: the enclosed volume is positive. Only such
        a surface may have its back faces culled.
        """
        if self._orientation is None:
            self._orientation = 0
            e = self._directed_edges()
            if len(e) and self.closed:
                n = int(e.max()) + 1
                code = e[:, 0] * n + e[:, 1]
                rev = e[:, 1] * n + e[:, 0]
                s = np.sort(code)  # (every directed edge once; not np.unique, which imports numpy.ma)
                if (s[1:] != s[:-1]).all() and np.isin(rev, code).all():
                    v = np.asarray(self.geometry.vertices, dtype=np.float64)
                    t = self.triangles
                    vol = float(np.einsum("ij,ij->i", v[t[:, 0]], np.cross(v[t[:, 1]], v[t[:, 2]])).sum())
                    self._orientation = 1 if vol > 0 else -1 if vol < 0 else 0
        return self._orientation

    @property
    def segments(self) -> np.ndarray:
        """(S, 2) vertex indices of the segments of a line primitive's polylines."""
        if self._segments is None:
            segs = [(a, b) for chain in self.geometry.lines for a, b in zip(chain, chain[1:])]
            self._segments = np.asarray(segs, dtype=np.int64).reshape(-1, 2)
        return self._segments

    def corners(self) -> np.ndarray:
        """(8, 4) homogeneous corners of the local bounding box."""
        lo, hi = self.lo, self.hi
        c = np.array([[hi[0] if i & 1 else lo[0], hi[1] if i & 2 else lo[1], hi[2] if i & 4 else lo[2], 1.0]
                      for i in range(8)])
        return c


class GeometryCache:
    """`GeometryInfo` by `id(geometry)`; entries unused for `keep` frames are dropped by `prune()`."""

    def __init__(self, keep: int = 2) -> None:
        self.entries: dict[int, GeometryInfo] = {}
        self.frame = 0
        self.keep = keep

    def info(self, geometry) -> GeometryInfo:
        e = self.entries.get(id(geometry))
        if e is None or e.geometry is not geometry:
            e = self.entries[id(geometry)] = GeometryInfo(geometry)
        e.used = self.frame
        return e

    def prune(self) -> list[GeometryInfo]:
        """Advance a frame; drop and return the entries not used in the last `keep` frames."""
        old = [k for k, e in self.entries.items() if self.frame - e.used >= self.keep]
        dropped = [self.entries.pop(k) for k in old]
        self.frame += 1
        return dropped


class Batch(NamedTuple):
    """Instances of one geometry drawn the same way: `indices` into `realisation.prims`."""

    info: GeometryInfo
    kind: str            # FILL, WIRE or LINE
    transparent: bool
    indices: np.ndarray  # int64


class Layout(NamedTuple):
    """The batches of a realisation and the look of every primitive (indexed like `prims`)."""

    batches: list[Batch]
    colours: np.ndarray   # (P, 4) float32: r, g, b (sRGB, as written), opacity
    shininess: np.ndarray  # (P,) float32: the Phong exponent, or -1 when none is set
    widths: np.ndarray     # (P,) float32: line width in pixels at 720 lines (`linewidth`)


def layout(prims, attrs, cache: GeometryCache, surface_default=DEFAULT_SURFACE,
           line_default=(0.08, 0.08, 0.08), width_default: float = DEFAULT_LINEWIDTH) -> Layout:
    """Group the drawable primitives into batches and gather their colours and shininess.

    A million primitives share a handful of (geometry, attributes, type)
    combinations, mostly in long runs: the runs are found with arrays of the
    objects' ids, each distinct combination's look is worked out once, and
    the batches and per-primitive looks are gathered from those.
    """
    n = len(prims)
    colours = np.zeros((n, 4), dtype=np.float32)
    shine = np.full(n, -1.0, dtype=np.float32)
    if not n:
        return Layout([], colours, shine, np.zeros(0, dtype=np.float32))
    geoms = list(map(_data, prims))
    types = list(map(_type, prims))
    ids = np.empty((3, n), dtype=np.int64)  # (ids are addresses: they fit in int64 on every platform)
    ids[0] = np.fromiter(map(id, geoms), dtype=np.int64, count=n)
    ids[1] = np.fromiter(map(id, attrs), dtype=np.int64, count=n)
    ids[2] = np.fromiter(map(id, types), dtype=np.int64, count=n)
    starts = np.flatnonzero(np.concatenate([[True], (ids[:, 1:] != ids[:, :-1]).any(axis=0)]))
    ends = np.append(starts[1:], n)
    sd, ld = tuple(surface_default), tuple(line_default)
    combos: dict[tuple, int] = {}          # (geometry id, attributes id, type id) -> combination
    looks: list[tuple] = []                # combination -> (batch key or None, colour, shininess)
    run_combo = np.empty(len(starts), dtype=np.intp)
    infos: dict[int, GeometryInfo] = {}
    for r, i in enumerate(starts.tolist()):
        key = (int(ids[0, i]), int(ids[1, i]), int(ids[2, i]))
        c = combos.get(key)
        if c is None:
            c = combos[key] = len(looks)
            looks.append(_look(prims[i], geoms[i], attrs[i], sd, ld, width_default, cache, infos))
        run_combo[r] = c
    combo = np.repeat(run_combo, ends - starts)          # each primitive's combination
    colours[:] = np.array([lk[1] for lk in looks], dtype=np.float32)[combo]
    shine[:] = np.array([lk[2] for lk in looks], dtype=np.float32)[combo]
    widths = np.array([lk[3] for lk in looks], dtype=np.float32)[combo]
    # batches: combinations drawn alike (same geometry, kind, transparency), in order of first use
    batch_of: dict[tuple, int] = {}
    combo_batch = np.full(len(looks), -1, dtype=np.intp)
    for c, lk in enumerate(looks):
        if lk[0] is not None:
            combo_batch[c] = batch_of.setdefault(lk[0], len(batch_of))
    per_prim = combo_batch[combo]
    drawn = np.flatnonzero(per_prim >= 0)
    order = drawn[np.argsort(per_prim[drawn], kind="stable")]
    counts = np.bincount(per_prim[drawn], minlength=len(batch_of))
    pieces = np.split(order, np.cumsum(counts)[:-1]) if len(batch_of) else []
    first = [int(p[0]) for p in pieces]
    batches = [Batch(infos[gid], kind, transparent, pieces[b].astype(np.int64, copy=False))
               for (gid, kind, transparent), b in sorted(batch_of.items(), key=lambda kv: first[kv[1]])]
    return Layout(batches, colours, shine, widths)


_data, _type = attrgetter("data"), attrgetter("type")


def _look(rec, geometry, a, sd, ld, wd, cache: GeometryCache, infos: dict) -> tuple:
    """(batch key or None when not drawn, colour (r, g, b, opacity), shininess, line width) of one
    combination."""
    role = rec.role
    if (role != "surface" and role != "line") or geometry is None:
        return None, (0.0, 0.0, 0.0, 0.0), -1.0, 0.0
    c = a.get("colour")
    op = float(a.get("opacity", 1.0))
    op = 0.0 if op < 0.0 else 1.0 if op > 1.0 else op
    s = a.get("shininess")
    s = -1.0 if s is None else max(0.0, float(s))
    if role == "line":
        kind = LINE
        colour = (*c, op) if c is not None else (*ld[:3], op)
    else:
        kind = WIRE if a.get("wireframe", False) else FILL
        colour = (*c, op) if c is not None else ((*sd[:3], op) if kind == FILL else (*ld[:3], op))
    width = max(0.0, float(a.get("linewidth", wd)))
    gid = id(geometry)
    if gid not in infos:
        infos[gid] = cache.info(geometry)
    return (gid, kind, op < 1.0), colour, s, width


def touch(batches, cache: GeometryCache) -> None:
    """Mark the geometries of reused batches as used this frame."""
    for b in batches:
        b.info.used = cache.frame


def rows(world: np.ndarray, indices: np.ndarray) -> np.ndarray:
    """world[indices], as a view when the indices are one increasing run (a field's cubes, all the
    lines of an H: no copy of a million matrices)."""
    k = len(indices)
    if k and int(indices[-1]) - int(indices[0]) == k - 1 and (k < 3 or bool((np.diff(indices) == 1).all())):
        return world[int(indices[0]):int(indices[0]) + k]
    return world[indices]


def instance_corners(matrices: np.ndarray, corners: np.ndarray) -> np.ndarray:
    """(K, 8, 3): a local box's (8, 4) homogeneous corners moved by each world matrix (K, 4, 4)."""
    return np.einsum("kij,cj->kci", matrices[:, :3, :], corners)


def world_points(batches, world: np.ndarray) -> np.ndarray:
    """(M, 3): the corners of every instance's transformed local box (for framing a camera)."""
    parts = []
    for b in batches:
        if not len(b.indices):
            continue
        m = rows(world, b.indices)                    # (K, 4, 4)
        parts.append(instance_corners(m, b.info.corners()).reshape(-1, 3))
    if not parts:
        return np.zeros((0, 3))
    pts = np.concatenate(parts)
    return pts[np.isfinite(pts).all(axis=1)]


def world_bounds(batches, world: np.ndarray) -> tuple[np.ndarray, np.ndarray] | None:
    """The world-space box (lo, hi) around every instance's transformed local box, or None if empty."""
    pts = world_points(batches, world)
    if not len(pts):
        return None
    return pts.min(axis=0), pts.max(axis=0)


def handedness(m: np.ndarray) -> int:
    """+1 when every matrix of (K, 4, 4) keeps orientation, -1 when every one mirrors, 0 when mixed."""
    a = m[:, :3, :3]
    det = (a[:, 0, 0] * (a[:, 1, 1] * a[:, 2, 2] - a[:, 1, 2] * a[:, 2, 1])
           - a[:, 0, 1] * (a[:, 1, 0] * a[:, 2, 2] - a[:, 1, 2] * a[:, 2, 0])
           + a[:, 0, 2] * (a[:, 1, 0] * a[:, 2, 1] - a[:, 1, 1] * a[:, 2, 0]))
    if (det > 0).all():
        return 1
    if (det < 0).all():
        return -1
    return 0


def depth_extent(batches, world: np.ndarray, view, chunk: int = CHUNK) -> tuple[float, float] | None:
    """(nearest, farthest) depth before `view` (`View.depth`) that any instance's bounding sphere
    reaches, or None when there is no instance. A sphere, cheaply: centred at the instance's
    origin, reaching its local box's farthest corner however it is stretched (the Frobenius norm
    bounds the largest stretch). Worked out a chunk of instances at a time: a million instances'
    3x3 blocks squared would be a temporary of 72 MB."""
    lo, hi, seen = math.inf, -math.inf, False
    for b in batches:
        k = len(b.indices)
        if not k:
            continue
        reach = float(np.linalg.norm(np.maximum(np.abs(b.info.lo), np.abs(b.info.hi))))
        for s in range(0, k, chunk):
            m = rows(world, b.indices[s:s + chunk])
            d = view.depth(m[:, :3, 3])
            r = reach * np.sqrt((m[:, :3, :3] ** 2).sum(axis=(1, 2)))
            near, far = float((d - r).min()), float((d + r).max())
            if math.isnan(near) or math.isnan(far):
                return math.nan, math.nan
            lo, hi, seen = min(lo, near), max(hi, far), True
    return (lo, hi) if seen else None


def sphere_bounds(batches, world: np.ndarray, chunk: int = CHUNK) -> tuple[np.ndarray, np.ndarray] | None:
    """A world box (lo, hi) around every instance's bounding sphere (as `depth_extent` makes them),
    or None when there is no instance: looser than the boxes' corners, and a few array operations
    a frame (the shadow map and the ground are fitted to it)."""
    lo, hi = np.full(3, np.inf), np.full(3, -np.inf)
    for b in batches:
        k = len(b.indices)
        if not k:
            continue
        reach = float(np.linalg.norm(np.maximum(np.abs(b.info.lo), np.abs(b.info.hi))))
        for s in range(0, k, chunk):
            m = rows(world, b.indices[s:s + chunk])
            o = m[:, :3, 3]
            r = (reach * np.sqrt((m[:, :3, :3] ** 2).sum(axis=(1, 2))))[:, None]
            lo = np.minimum(lo, (o - r).min(axis=0))
            hi = np.maximum(hi, (o + r).max(axis=0))
    if not np.isfinite(lo).all() or not np.isfinite(hi).all():
        return None
    return lo, hi
