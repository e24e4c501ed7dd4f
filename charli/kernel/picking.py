"""Picking (thesis appendix B, "Picking"): a ray in world space in, what it hits out, nearest first.

Each `Pick` gives the instance path of the primitive hit (in the format of
`Realisation.instance_paths()`), its record and index in the realisation, the
hit point and its distance along the ray, and the description item whose
statement made it with the definition holding that item, so an interface can
select the statement.

`parent_in_pick` follows the thesis's kernel function of that name, "shorten
path by one name and set item and node": with `parent_in_pick=1` a result is
the *instance* holding the primitive, named by the path without its last name,
whose item is the reference statement that made that instance (in the body of
the model one level up). Several primitives of one instance then give one
result, at the nearest hit. A primitive written in the script's own body has no
name to drop and is given as it is; `Pick.parent()` climbs one more level.

Surfaces are intersected as triangles (Möller–Trumbore, vectorised with NumPy
over every triangle in the realisation, both faces); lines, when a tolerance
is given, as segments passing within that distance of the ray. Only the
primitives whose world bounding box the ray meets are tested. The
world-space triangles are kept between picks and, when the realisation was
updated once since, rebuilt only for the primitives its change report marks
as moved or reshaped (`Picker.stats["primitives_rebuilt"]`). trimesh's ray
module was not used: without Embree it builds an R-tree (a dependency Charli
does not have) over the triangles, which would be rebuilt whenever they move.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any, Callable

import numpy as np

from ..errors import CharliError
from .realisation import POP, PRIMITIVE, PUSH, Realisation, Record

_NO_TRIS = np.zeros((0, 3, 3))
_NO_SEGS = np.zeros((0, 2, 3))


@dataclass(frozen=True, slots=True)
class Pick:
    """One thing a ray hit: where, how far, and which statement made it.

    path: instance path (`body/upper_body/arm#2/lower_arm`); index: of the
    primitive in `Realisation.prims`; record: that primitive's record;
    point: the hit in world coordinates; distance: along the (normalised) ray;
    item / node: the statement that made it and the definition holding it
    (with `parent_in_pick`, the reference that made the instance).
    """

    path: str
    index: int
    record: Record = field(repr=False)
    point: tuple[float, float, float]
    distance: float
    item: Any = field(repr=False)
    node: Any = field(repr=False)
    instances: tuple = field(default=(), repr=False, compare=False)  # references along the path, outermost first
    where: Callable | None = field(default=None, repr=False, compare=False)  # item -> node

    def parent(self) -> "Pick":
        """The instance one level up (the thesis's `parent_in_pick`); itself when no name is left to drop."""
        if not self.instances:
            return self
        ref = self.instances[-1]
        path = self.path.rsplit("/", 1)[0] if "/" in self.path else ""
        return Pick(path, self.index, self.record, self.point, self.distance, ref,
                    self.where(ref) if self.where is not None else None, self.instances[:-1], self.where)


def _normalised(v, what: str) -> np.ndarray:
    try:
        a = np.asarray(v, dtype=float).reshape(3)
    except (TypeError, ValueError):
        raise CharliError(f"a ray's {what} is three numbers (x, y, z), not {v!r}") from None
    if not np.isfinite(a).all():
        raise CharliError(f"a ray's {what} must be finite, not {tuple(a)}")
    return a


class Picker:
    """World-space triangles and segments of one kernel's realisation, kept between picks."""

    def __init__(self) -> None:
        self.realisation: Realisation | None = None
        self.update: int | None = None
        self.records: list = []       # the primitive record each per-primitive entry was built from
        self.tris: list = []          # per primitive: (M, 3, 3) world triangles
        self.segs: list = []          # per primitive: (K, 2, 3) world segments
        self.paths: list[str] = []
        self.chains: list[tuple] = []  # per primitive: the references along its path
        self._stacked: tuple | None = None
        self.stats: dict[str, int] = {"primitives_rebuilt": 0}

    # -------------------------------------------------------------------- keeping up
    def sync(self, r: Realisation) -> None:
        """Bring the world triangles up to date with a realisation (rebuilding what changed)."""
        self.stats = {"primitives_rebuilt": 0}
        if r is self.realisation and r.update == self.update:
            return
        n = len(r.prims)
        follows = (self.realisation is not None and r.update is not None and self.update is not None
                   and r.update == self.update + 1)
        if follows:
            ch = r.changes
            if ch.rebuilt:
                removed, added = set(ch.removed), set(ch.added)
                kept_old = [i for i in range(len(self.records)) if i not in removed]
                kept_new = [j for j in range(n) if j not in added]
                if len(kept_old) != len(kept_new):  # (not a report of these two realisations)
                    follows = False
                else:
                    tris, segs, recs = [_NO_TRIS] * n, [_NO_SEGS] * n, [None] * n
                    for i, j in zip(kept_old, kept_new):
                        tris[j], segs[j], recs[j] = self.tris[i], self.segs[i], self.records[i]
                    self.tris, self.segs, self.records = tris, segs, recs
                    self._stacked = None
                    todo = sorted(added | {j for j, a in ch.dirtied.items() if a & {"transform", "geometry"}})
                    self._paths(r)
            else:
                todo = sorted(j for j, a in ch.dirtied.items() if a & {"transform", "geometry"})
        if not follows:
            self.tris, self.segs, self.records = [_NO_TRIS] * n, [_NO_SEGS] * n, [None] * n
            self._stacked = None
            todo = range(n)
            self._paths(r)
        # primitives sharing one geometry (records are shared values) are placed with one batched product
        groups: dict[int, list[int]] = {}
        for j in todo:
            groups.setdefault(id(r.prims[j].geometry), []).append(j)
        world = r.world
        for js in groups.values():
            shapes = _world_shapes(r.prims[js[0]], world[js])
            for j, (tris, segs) in zip(js, shapes):
                old_len = (len(self.tris[j]), len(self.segs[j]))
                self.tris[j], self.segs[j] = tris, segs
                self.records[j] = r.prims[j]
                if self._stacked is not None:
                    if (len(tris), len(segs)) == old_len:
                        self._write_stacked(j)
                    else:
                        self._stacked = None
            self.stats["primitives_rebuilt"] += len(js)
        self.realisation, self.update = r, r.update

    def _paths(self, r: Realisation) -> None:
        """The instance path of each primitive and the references along it (as `instance_paths`)."""
        paths: list[str] = []
        chains: list[tuple] = []
        stack: list[tuple[str, dict, tuple]] = [("", {}, ())]
        for rec in r.records:
            k = rec.kind
            if k is PUSH:
                item = rec.item
                parent_path, counts, chain = stack[-1]
                name = getattr(item, "name", None) if getattr(item, "model", None) is not None else None
                if name is not None:
                    counts[name] = counts.get(name, 0) + 1
                    step = name if counts[name] == 1 else f"{name}#{counts[name]}"
                    stack.append((f"{parent_path}/{step}" if parent_path else step, {}, (*chain, item)))
                else:
                    stack.append((parent_path, counts, chain))
            elif k is POP:
                stack.pop()
            elif k is PRIMITIVE:
                paths.append(stack[-1][0])
                chains.append(stack[-1][2])
        self.paths, self.chains = paths, chains

    def _stack(self) -> tuple:
        """All triangles and segments in one array each, the primitive each belongs to, and each
        primitive's world bounding box ((n, 2, 3); empty primitives get an inverted box)."""
        if self._stacked is None:
            tri_counts = np.array([len(t) for t in self.tris], dtype=np.int64)
            seg_counts = np.array([len(s) for s in self.segs], dtype=np.int64)
            tris = np.concatenate(self.tris) if self.tris else _NO_TRIS
            segs = np.concatenate(self.segs) if self.segs else _NO_SEGS
            owners_t = np.repeat(np.arange(len(self.tris)), tri_counts)
            owners_s = np.repeat(np.arange(len(self.segs)), seg_counts)
            boxes = np.empty((len(self.tris), 2, 3))
            boxes[:, 0], boxes[:, 1] = np.inf, -np.inf
            for shapes, counts, k in ((tris, tri_counts, 3), (segs, seg_counts, 2)):
                has = np.nonzero(counts)[0]
                if len(has):  # (each primitive's shapes are contiguous: reduce over their runs)
                    pts = shapes.reshape(-1, 3)
                    starts = (np.cumsum(counts) - counts)[has] * k
                    boxes[has, 0] = np.minimum(boxes[has, 0], np.minimum.reduceat(pts, starts))
                    boxes[has, 1] = np.maximum(boxes[has, 1], np.maximum.reduceat(pts, starts))
            self._stacked = (tris, owners_t, np.concatenate([[0], np.cumsum(tri_counts)]),
                             segs, owners_s, np.concatenate([[0], np.cumsum(seg_counts)]), boxes)
        return self._stacked

    def _write_stacked(self, j: int) -> None:
        tris, _, tri_off, segs, _, seg_off, boxes = self._stacked
        tris[tri_off[j]:tri_off[j + 1]] = self.tris[j]
        segs[seg_off[j]:seg_off[j + 1]] = self.segs[j]
        pts = np.concatenate([self.tris[j].reshape(-1, 3), self.segs[j].reshape(-1, 3)])
        boxes[j] = (pts.min(axis=0), pts.max(axis=0)) if len(pts) else (np.inf, -np.inf)

    # -------------------------------------------------------------------- picking
    def hits(self, r: Realisation, origin, direction, tolerance: float = 0.0) -> list[tuple[int, float, tuple]]:
        """(primitive index, distance, world point) of the nearest hit on each primitive, nearest first."""
        o = _normalised(origin, "origin")
        d = _normalised(direction, "direction")
        length = float(np.linalg.norm(d))
        if length == 0.0:
            raise CharliError("a ray's direction must not be zero")
        d = d / length
        if not (isinstance(tolerance, (int, float)) and math.isfinite(tolerance) and tolerance >= 0):
            raise CharliError(f"a pick's tolerance is a distance, 0 or more, not {tolerance!r}")
        self.sync(r)
        tris, owners_t, _, segs, owners_s, _, boxes = self._stack()
        # only the triangles of primitives whose bounding box the ray meets
        near = _ray_boxes(o, d, boxes, tolerance)
        best: dict[int, tuple[float, np.ndarray]] = {}
        if len(tris):
            keep = np.nonzero(near[owners_t])[0]
            t, idx = _ray_triangles(o, d, tris[keep])
            owners_t = owners_t[keep]
        else:
            t, idx = _ray_triangles(o, d, tris)
        for prim, dist in zip(owners_t[idx], t):
            prim = int(prim)
            if prim not in best or dist < best[prim][0]:
                best[prim] = (float(dist), o + dist * d)
        if tolerance > 0 and len(segs):
            keep = np.nonzero(near[owners_s])[0]
            t, idx, points = _ray_segments(o, d, segs[keep], tolerance)
            for prim, dist, p in zip(owners_s[keep][idx], t, points):
                prim = int(prim)
                if prim not in best or dist < best[prim][0]:
                    best[prim] = (float(dist), p)
        out = [(prim, dist, tuple(float(x) for x in p)) for prim, (dist, p) in best.items()]
        out.sort(key=lambda h: (h[1], h[0]))
        return out

    def pick(self, r: Realisation, origin, direction, where: Callable, parent_in_pick: int = 0,
             tolerance: float = 0.0) -> list[Pick]:
        """The picks of a ray, nearest first (`where(item)` gives the node holding an item)."""
        levels = int(parent_in_pick)
        if levels < 0:
            raise CharliError(f"parent_in_pick drops names from a path: 0 or more, not {parent_in_pick!r}")
        out: list[Pick] = []
        seen: set = set()
        for prim, dist, point in self.hits(r, origin, direction, tolerance):
            rec = r.prims[prim]
            p = Pick(self.paths[prim], prim, rec, point, dist, rec.item, where(rec.item), self.chains[prim], where)
            for _ in range(levels):
                p = p.parent()
            key = (p.path, id(p.item))
            if key in seen:  # one result per instance: its nearest hit came first
                continue
            seen.add(key)
            out.append(p)
        return out


def _world_shapes(rec: Record, worlds: np.ndarray) -> list[tuple[np.ndarray, np.ndarray]]:
    """(world triangles (M, 3, 3), world segments (K, 2, 3)) of one primitive under each of (n, 4, 4)
    world matrices."""
    g = rec.geometry
    n = len(worlds)
    if g is None or rec.role not in ("surface", "line") or not len(g.vertices):
        return [(_NO_TRIS, _NO_SEGS)] * n
    v = np.asarray(g.vertices, dtype=float)
    wv = np.einsum("nij,vj->nvi", worlds[:, :3, :3], v) + worlds[:, None, :3, 3]  # (n, V, 3)
    tris = [_NO_TRIS] * n
    if rec.role == "surface" and len(g.triangles):
        tris = list(wv[:, g.triangles])
    segs = [_NO_SEGS] * n
    if g.lines:
        pairs = [(a, b) for line in g.lines for a, b in zip(line, line[1:])]
        if pairs:
            segs = list(wv[:, np.asarray(pairs, dtype=np.int64)])
    return list(zip(tris, segs))


def _ray_boxes(o: np.ndarray, d: np.ndarray, boxes: np.ndarray, pad: float) -> np.ndarray:
    """Which (n, 2, 3) boxes, grown by `pad`, a ray meets (the slab test), as a boolean array."""
    lo, hi = boxes[:, 0] - pad, boxes[:, 1] + pad
    with np.errstate(divide="ignore", invalid="ignore"):
        inv = 1.0 / d
        t1, t2 = (lo - o) * inv, (hi - o) * inv
        # a ray parallel to a slab meets it only when it starts between its planes
        parallel = d == 0
        inside = (o >= lo) & (o <= hi)
        t1 = np.where(parallel, np.where(inside, -np.inf, np.inf), t1)
        t2 = np.where(parallel, np.inf, t2)
    near = np.minimum(t1, t2).max(axis=1)
    far = np.maximum(t1, t2).min(axis=1)
    return (near <= far) & (far >= 0)


def _ray_triangles(o: np.ndarray, d: np.ndarray, tris: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Möller–Trumbore for one ray against (M, 3, 3) triangles: (distances, triangle indices) of the hits."""
    if not len(tris):
        return np.zeros(0), np.zeros(0, dtype=np.int64)
    v0 = tris[:, 0]
    e1 = tris[:, 1] - v0
    e2 = tris[:, 2] - v0
    p = np.cross(d, e2)
    det = np.einsum("ij,ij->i", e1, p)
    scale = np.linalg.norm(e1, axis=1) * np.linalg.norm(e2, axis=1)
    ok = np.abs(det) > 1e-12 * scale
    inv = np.divide(1.0, det, out=np.zeros_like(det), where=ok)
    s = o - v0
    u = np.einsum("ij,ij->i", s, p) * inv
    q = np.cross(s, e1)
    v = (q @ d) * inv
    t = np.einsum("ij,ij->i", e2, q) * inv
    eps = 1e-9
    hit = ok & (u >= -eps) & (v >= -eps) & (u + v <= 1 + eps) & (t > 1e-9)
    idx = np.nonzero(hit)[0]
    return t[idx], idx


def _ray_segments(o: np.ndarray, d: np.ndarray, segs: np.ndarray, tol: float):
    """Segments passing within `tol` of a ray: (distances along the ray, indices, nearest points on them)."""
    p0 = segs[:, 0]
    u = segs[:, 1] - p0
    w0 = p0 - o
    a = np.einsum("ij,ij->i", u, u)
    b = u @ d
    dd = np.einsum("ij,ij->i", u, w0)
    e = w0 @ d
    den = a - b * b
    safe_a = np.where(a > 0, a, 1.0)
    s = np.where(den > 1e-12 * np.maximum(a, 1e-300), (b * e - dd) / np.where(den > 0, den, 1.0), 0.0)
    s = np.clip(s, 0.0, 1.0)
    t = np.maximum(b * s + e, 0.0)
    s = np.where(a > 0, np.clip((t * b - dd) / safe_a, 0.0, 1.0), 0.0)
    t = np.maximum(b * s + e, 0.0)
    on_seg = p0 + s[:, None] * u
    on_ray = o + t[:, None] * d
    dist = np.linalg.norm(on_seg - on_ray, axis=1)
    idx = np.nonzero(dist <= tol)[0]
    return t[idx], idx, on_seg[idx]


def made_by(r: Realisation, items) -> list[int]:
    """Indices (in `r.prims`) of the primitives that statements made, directly or inside the instances
    they made: what an interface highlights when the cursor is on a statement."""
    wanted = {id(it) for it in items}
    out: list[int] = []
    inside: list[bool] = []
    j = -1
    for rec in r.records:
        k = rec.kind
        if k is PUSH:
            inside.append((inside[-1] if inside else False) or id(rec.item) in wanted)
        elif k is POP:
            inside.pop()
        elif k is PRIMITIVE:
            j += 1
            if id(rec.item) in wanted or (inside and inside[-1]):
                out.append(j)
    return out
