"""Sampling a kernel for the exporters: the frames of the animation, and the scene as a stable hierarchy.

    from charli.export.sampling import animation_frames, sample
    samples = sample(kernel, animation_frames(kernel))
    for node in samples.nodes.values(): node.path, node.parent, node.local[i], node.present[i]

`animation_frames` and `parse_frames` are the kernel's
(`charli.kernel.animation`): the animation runs from frame 0 to the frame of the
last constant cue time of any interpolation; a static scene is frame 0 alone.

**The hierarchy.** Walking a realisation's records, every `push` that comes
from a model instance opens a *group* node named by its instance-path step
(`arm`, `arm#2`: the numbering of `Realisation.instance_paths`); every
primitive is a node of its own (kind "surface", "line", "camera" or "light"),
named by its type (`cube`, `cube#2` within one parent). A node's `path` is
its instance path with that last step, `body/upper_body/arm#2/lower_arm/cube#2`.
A group's local matrix is the current matrix, relative to its parent group,
at its `push`, times the instance's own transforms (the ones that follow the
`push`); a primitive's local matrix is the current matrix relative to its
group at the primitive (its own transforms, and any bare transforms before
it in the body). The product of the local matrices along a primitive's path
is its world matrix. Pushes that do not come from an instance (a primitive
with transforms or attributes of its own) open no node. Groups with no
primitive beneath them in any sampled frame are left out.

**Across frames** the nodes of every sampled frame are merged by `key`: the
parent's key, the description item the node comes from, and which
occurrence of that item it is within the parent (a `for` repeats one item).
Keys do not shift when an `if` splices an instance of the same model in
before another (its path does: `a` becomes `a#2`), so a node's channels
follow one thing. Nodes are in order of first appearance, parents first; a
node missing from some frames (an `if` whose condition varies, a recursion
limit that grows) has `present[i]` False there, and its `path` is the one of
the first frame it is in.

**What is exported** at a frame is `realise(kernel, frame)`: the realisation
as the renderers draw it, where blobs are polygonised together into one
blended mesh (`Kernel.realisation_for`); every other primitive is exported
as the kernel built it (casts written in the script, `lathe`, `morph` and
the shipped types all carry their geometry). The blended mesh stands in world
space, so `walk(r, check=True)` gives it the local matrix that puts it there.

**Interpolation.** `Samples.interpolation(items)` is "STEP" when every
source of time the given description items read (through their own
expressions, and the variables and parameters those read, followed back to
their assignments and arguments) is an interpolation whose segments are all
`step`, or the `frame` pseudo-variable; otherwise (`linear`, `ease`,
`spline`, ..., `time`, a controller) "LINEAR".

**Looks.** `look(attrs, role)`: colour (default 0.8 grey for surfaces and
0.08 near-black for lines, as the gl renderer draws them), opacity (1),
shininess (None when unset) and wireframe.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from ..colour import srgb_to_linear_rgb
from ..kernel.extent import check_extent
from ..scene.expr import InterpolatorTrack, Pseudo, Track, walk_expr
from ..kernel.animation import animation_frames, parse_frames  # noqa: F401  (the kernel's, re-exported)
from ..render.lights import Light, default_rig, placed_lights, without_hemisphere
from ..scene import description as D
from ..scene.description import item_exprs
from ..scene import expr as E
from ..render.base import CAMERAS_AND_LIGHTS, LINES, SURFACES

DEFAULT_SURFACE = (0.8, 0.8, 0.8)
DEFAULT_LINE = (0.08, 0.08, 0.08)
DEFAULT_SIZE = (1280, 720)

IDENTITY = np.eye(4)
IDENTITY.setflags(write=False)


# ---------------------------------------------------------------------------- looks
@dataclass(frozen=True, slots=True)
class Look:
    """What a primitive looks like: colour (r, g, b), opacity, shininess (None: unset), wireframe."""

    colour: tuple[float, float, float]
    opacity: float = 1.0
    shininess: float | None = None
    wireframe: bool = False
    coloured: bool = False  # the colour was set by an attribute (not the default)

    @property
    def rgba(self) -> tuple[float, float, float, float]:
        return (*self.colour, self.opacity)

    @property
    def linear(self) -> tuple[float, float, float]:
        """The colour in linear light (the script's colour is sRGB: `charli.colour`)."""
        return srgb_to_linear_rgb(self.colour)

    @property
    def linear_rgba(self) -> tuple[float, float, float, float]:
        return (*self.linear, self.opacity)


def _clamp01(x: float) -> float:
    x = float(x)
    return 0.0 if not x > 0.0 else 1.0 if x > 1.0 else x


def look(attrs, role: str = "surface") -> Look:
    """The look of a primitive from the attributes in force at it."""
    attrs = attrs or {}
    c = attrs.get("colour")
    coloured = c is not None
    if c is None:
        c = DEFAULT_LINE if role == "line" else DEFAULT_SURFACE
    colour = tuple(_clamp01(x) for x in c)
    s = attrs.get("shininess")
    return Look(colour, _clamp01(attrs.get("opacity", 1.0)), None if s is None else max(0.0, float(s)),
                bool(attrs.get("wireframe", False)), coloured)


# ---------------------------------------------------------------------------- one frame
class Entry:
    """One node of one frame's hierarchy (see the module's doc): `key` identifies it across frames,
    `path` is its instance path in this frame."""

    __slots__ = ("key", "path", "name", "parent", "kind", "local", "record", "attrs", "items", "attr_items",
                 "index")

    def __init__(self, key, path, name, parent, kind, local, record=None, attrs=None, items=(),
                 attr_items=None, index=-1) -> None:
        self.key = key
        self.path = path
        self.name = name
        self.parent = parent
        self.kind = kind
        self.local = local
        self.record = record
        self.attrs = attrs
        self.items = items
        self.attr_items = attr_items
        self.index = index

    def __repr__(self) -> str:
        return f"<{self.kind} {self.path}>"


def realise(kernel, frame: int):
    """The kernel's realisation at a frame as the exporters write it: as the renderers draw it, with
    blobs polygonised together into one blended mesh (`Kernel.realisation_for`); every other primitive
    as it is (they all carry their built geometry)."""
    r = kernel.goto_frame(frame)
    check_extent(r, kernel.description.source)  # (what exporters take: charli.kernel.extent)
    blobs = [p for p in r.prims if isinstance(p.geometry, _lazy_geometry())]
    if not blobs or not hasattr(kernel, "realisation_for"):
        return r
    lazy = {p.name for p in blobs}
    accepts = ({p.name for p in r.prims} | SURFACES | LINES | CAMERAS_AND_LIGHTS) - lazy
    return kernel.realisation_for(accepts)


def _lazy_geometry():
    from ..types.softobjects import BlobGeometry

    return BlobGeometry


def walk(realisation, check: bool = False) -> list[Entry]:
    """The nodes of one realisation, parents before children, in record order.

    check: make each primitive's local matrix agree with the realisation's world matrix where the
    record stream does not say where it stands (a blended blob mesh, placed in world space)."""
    out = _walk(realisation)
    if check:
        worlds: dict[str, np.ndarray] = {}
        for e in out:
            parent = worlds.get(e.parent, IDENTITY) if e.parent is not None else IDENTITY
            if e.record is None:
                worlds[e.key] = parent @ e.local
                continue
            w = np.asarray(realisation.world[e.index])
            if not np.allclose(parent @ e.local, w, rtol=1e-9, atol=1e-9):
                try:
                    e.local = np.linalg.solve(parent, w)
                except np.linalg.LinAlgError:
                    pass
    return out


def _walk(realisation) -> list[Entry]:
    attrs_list = realisation.attributes()
    out: list[Entry] = []
    stack: list[tuple] = []
    key = path = ""
    rel = IDENTITY
    rel_items: tuple = ()
    counts: dict = {}      # name -> how many so far in this group (for paths: arm, arm#2)
    occurs: dict = {}      # id(item) -> how many so far in this group (for keys)
    attr_items: dict = {}
    pending: Entry | None = None
    pi = 0

    def step_of(name, item):
        n = counts[name] = counts.get(name, 0) + 1
        step = name if n == 1 else f"{name}#{n}"
        m = occurs[id(item)] = occurs.get(id(item), 0) + 1
        k = f"{key}/{id(item):x}.{m}" if key else f"{id(item):x}.{m}"
        return step, (f"{path}/{step}" if path else step), k

    for rec in realisation.records:
        k = rec.kind
        if k == "transform":
            if pending is not None:
                pending.local = pending.local @ rec.matrix
                pending.items = (*pending.items, rec.item)
            else:
                rel = rel @ rec.matrix
                rel_items = (*rel_items, rec.item)
        elif k == "push":
            stack.append((key, path, rel, rel_items, counts, occurs, attr_items))
            item = rec.item
            if getattr(item, "model", None) is not None:
                step, npath, nkey = step_of(item.name, item)
                pending = Entry(nkey, npath, step, key or None, "group", rel, items=rel_items)
                out.append(pending)
                key, path, rel, rel_items, counts, occurs = nkey, npath, IDENTITY, (), {}, {}
            else:
                pending = None
        elif k == "pop":
            key, path, rel, rel_items, counts, occurs, attr_items = stack.pop()
            pending = None
        elif k == "attribute":
            attr_items = {**attr_items, rec.key: rec.item}
        elif k == "primitive":
            pending = None
            step, ppath, pkey = step_of(rec.name, rec.item)
            out.append(Entry(pkey, ppath, step, key or None, rec.role or "surface", rel, rec, attrs_list[pi],
                             rel_items, attr_items, pi))
            pi += 1
    return out


# ---------------------------------------------------------------------------- many frames
class Node:
    """One node over the sampled frames: per frame, whether it is there, its local matrix,
    and (primitives) its record and attributes; `None` where it is absent."""

    __slots__ = ("key", "path", "name", "parent", "kind", "present", "local", "record", "attrs", "items",
                 "attr_items", "children")

    def __init__(self, key: str, path: str, name: str, parent: str | None, kind: str, nframes: int) -> None:
        self.key = key
        self.path = path
        self.name = name
        self.parent = parent
        self.kind = kind
        self.present = [False] * nframes
        self.local: list[np.ndarray | None] = [None] * nframes
        self.record: list[Any] = [None] * nframes
        self.attrs: list[Any] = [None] * nframes
        self.items: dict[int, Any] = {}       # id -> the description items its local matrix comes from
        self.attr_items: dict[int, Any] = {}  # id -> the items of the attributes in force at it
        self.children: list[str] = []

    @property
    def always(self) -> bool:
        """Present in every sampled frame."""
        return all(self.present)

    def first(self) -> int:
        """The first frame index where the node is present."""
        return self.present.index(True)

    def held(self, values: list) -> list:
        """Per-frame values with the gaps (frames where the node is absent) filled with the nearest
        earlier value (or the first one, before it first appears)."""
        out = list(values)
        last = out[self.first()]
        for i, p in enumerate(self.present):
            if p:
                last = out[i]
            else:
                out[i] = last
        return out

    def locals_held(self) -> list[np.ndarray]:
        return self.held(self.local)

    @property
    def moves(self) -> bool:
        """Its local matrix differs between frames where it is present."""
        ms = [m for m, p in zip(self.local, self.present) if p]
        m0 = ms[0]
        return any(m is not m0 and not np.array_equal(m, m0) for m in ms[1:])

    def __repr__(self) -> str:
        return f"<node {self.kind} {self.path}>"


@dataclass
class Samples:
    """A kernel sampled at `frames`: `times` (seconds), the merged `nodes` by key (in order of first
    appearance, parents first), the `roots`, and per frame the realisation's cameras and lights."""

    frames: range
    fps: float
    times: np.ndarray
    nodes: dict[str, Node]
    roots: list[str]
    description: Any = None
    structure_changes: bool = False
    size: float = 1.0            # the diagonal of the scene's world bounds at the first frame
    centre: Any = None           # the centre of those bounds, (3,) (None when there is nothing drawn)
    _sources: dict | None = field(default=None, repr=False)

    def __len__(self) -> int:
        return len(self.frames)

    def primitives(self):
        return [n for n in self.nodes.values() if n.kind != "group"]

    def interpolation(self, items) -> str:
        """"STEP" or "LINEAR" for values computed from these description items (see the module's doc)."""
        if self._sources is None:
            self._sources = _binding_sources(self.description) if self.description is not None else {}
        found = False
        seen: set = set()
        if isinstance(items, dict):
            items = items.values()
        todo = [e for item in items if item is not None for e in _item_exprs(item)]
        while todo:
            e = todo.pop()
            for x in walk_expr(e):
                t = type(x)
                if t is InterpolatorTrack:
                    found = True
                    if any(fn.name != "step" for fn in x.fns):
                        return "LINEAR"
                elif isinstance(x, Track):
                    return "LINEAR"
                elif t is Pseudo:
                    if x.id == "time":
                        return "LINEAR"
                    if x.id == "frame":
                        found = True
                elif t is E.VarRef:
                    b = x.binding
                    if id(b) not in seen:
                        seen.add(id(b))
                        todo.extend(self._sources.get(id(b), ()))
                elif t is E.ModelValue and type(x.model) is D.Parameter and id(x.model) not in seen:
                    seen.add(id(x.model))
                    todo.extend(self._sources.get(id(x.model), ()))
        return "STEP" if found else "LINEAR"


def _item_exprs(item):
    yield from item_exprs(item)
    if type(item) is D.Instance and type(item.model) is D.Parameter:
        yield E.VarRef(item.model.name, item.model)


def _binding_sources(description) -> dict[int, list]:
    """id(binding) -> the expressions that give it its values (initialisers, assignments, arguments)."""
    src: dict[int, list] = {}

    def add(binding, e) -> None:
        if e is not None:
            src.setdefault(id(binding), []).append(e)

    def call(model, args) -> None:
        if type(model) is D.Node:
            for p, a in zip(model.params, args or ()):
                add(p, a)

    def exprs(e) -> None:
        for x in walk_expr(e):
            if type(x) is E.ModelValue:
                call(x.model, x.args)

    for node in description.nodes():
        for v in node.variables:
            add(v, v.init)
        for item in node.walk_items():
            t = type(item)
            if t is D.Instance:
                call(item.model, item.args)
            elif t is D.Assign:
                add(item.target, item.value)
            elif t is D.For:
                add(item.var, item.first)
                add(item.var, item.last)
        for _, e in node.exprs():
            exprs(e)
    return src


def sample(kernel, frames: range | None = None) -> Samples:
    """Traverse the kernel at each of `frames` (default: `animation_frames`) and merge the hierarchies."""
    if frames is None:
        frames = animation_frames(kernel)
    n = len(frames)
    nodes: dict[str, Node] = {}
    size, centre = 1.0, None
    for i, f in enumerate(frames):
        r = realise(kernel, f)
        if i == 0:
            size = scene_size(r)
            bounds = world_bounds(r)
            centre = None if bounds is None else (bounds[0] + bounds[1]) / 2.0
        for e in walk(r, check=r is not kernel.realisation):
            node = nodes.get(e.key)
            if node is None:
                node = nodes[e.key] = Node(e.key, e.path, e.name, e.parent, e.kind, n)
                if e.parent is not None:
                    nodes[e.parent].children.append(e.key)
            node.present[i] = True
            node.local[i] = e.local
            for it in e.items:
                node.items[id(it)] = it
            if e.record is not None:
                node.record[i] = e.record
                node.attrs[i] = e.attrs
                for it in e.attr_items.values():
                    node.attr_items[id(it)] = it
    # leave out groups with nothing beneath them
    keep: dict[str, bool] = {}
    for key in reversed(list(nodes)):
        node = nodes[key]
        keep[key] = node.kind != "group" or any(keep[c] for c in node.children)
    nodes = {k: v for k, v in nodes.items() if keep[k]}
    for node in nodes.values():
        node.children = [c for c in node.children if c in nodes]
    roots = [k for k, v in nodes.items() if v.parent is None]
    changes = any(not v.always for v in nodes.values())
    times = np.array([f / kernel.fps for f in frames], dtype=np.float64)
    return Samples(frames, kernel.fps, times, nodes, roots, kernel.description, changes, size, centre)


# ---------------------------------------------------------------------------- matrices
def decompose(m: np.ndarray, tol: float = 1e-6):
    """(translation, rotation quaternion (x, y, z, w), scale) with m = T·R·S, or None when m has a shear
    or a projective part. A negative determinant puts the reflection in the x scale."""
    t, q, s, ok = decompose_many(np.asarray(m, dtype=np.float64)[None], tol)
    return (t[0], q[0], s[0]) if ok[0] else None


def decompose_many(ms: np.ndarray, tol: float = 1e-6):
    """`decompose` of a stack of matrices (F, 4, 4): translations (F, 3), quaternions (F, 4), scales
    (F, 3) and a mask (F,) of the matrices that are T·R·S (elsewhere the values are meaningless)."""
    ms = np.asarray(ms, dtype=np.float64).reshape(-1, 4, 4)
    a = ms[:, :3, :3]
    with np.errstate(all="ignore"):
        s = np.sqrt((a * a).sum(axis=1))                     # column norms (F, 3)
        det = np.linalg.det(a)
        s[:, 0] = np.where(det < 0, -s[:, 0], s[:, 0])
        zero = np.abs(s) < 1e-300
        r = a / np.where(zero, 1.0, s)[:, None, :]
        # a single zero scale: the missing axis completes the rotation
        for z in range(3):
            rows = zero[:, z] & (zero.sum(axis=1) == 1)
            if rows.any():
                r[rows, :, z] = np.cross(r[rows, :, (z + 1) % 3], r[rows, :, (z + 2) % 3])
        many = zero.sum(axis=1) > 1
        r[many] = np.eye(3)
        err = np.abs(np.einsum("fji,fjk->fik", r, r) - np.eye(3)).max(axis=(1, 2))
        ok = (err <= tol * 10) & np.isfinite(err) & (np.abs(ms[:, 3] - (0.0, 0.0, 0.0, 1.0)).max(axis=1) < 1e-12)
        r[~ok] = np.eye(3)
    return ms[:, :3, 3].copy(), quaternions(r), s, ok


def quaternion(r: np.ndarray) -> np.ndarray:
    """The unit quaternion (x, y, z, w) of a 3x3 rotation matrix (column vectors), w >= 0."""
    return quaternions(np.asarray(r, dtype=np.float64)[None])[0]


def quaternions(r: np.ndarray) -> np.ndarray:
    """Unit quaternions (F, 4) (x, y, z, w) of rotation matrices (F, 3, 3), w >= 0 (scipy's Rotation);
    a matrix with a non-finite entry gives the identity."""
    from scipy.spatial.transform import Rotation  # (imported when an export first decomposes)

    r = np.asarray(r, dtype=np.float64).reshape(-1, 3, 3)
    q = np.tile((0.0, 0.0, 0.0, 1.0), (len(r), 1))
    finite = np.all(np.isfinite(r), axis=(1, 2))
    if finite.any():
        q[finite] = Rotation.from_matrix(r[finite]).as_quat()
    q[q[:, 3] < 0] *= -1
    return q


def rotation_matrix(q) -> np.ndarray:
    """The 3x3 rotation of a unit quaternion (x, y, z, w)."""
    from scipy.spatial.transform import Rotation

    return Rotation.from_quat(np.asarray(q, dtype=np.float64)).as_matrix()


def trs_matrix(t, q, s) -> np.ndarray:
    m = np.eye(4)
    m[:3, :3] = rotation_matrix(q) * np.asarray(s, dtype=np.float64)
    m[:3, 3] = t
    return m


def split_shear(m: np.ndarray):
    """Any affine m as two TRS matrices, m = outer · inner, outer = T·R1·S and inner = R2
    (a singular value decomposition of the linear part: R1 Σ R2)."""
    a = m[:3, :3]
    u, sig, vt = np.linalg.svd(a)
    sig = sig.copy()
    if np.linalg.det(u) < 0:
        u[:, 0] = -u[:, 0]
        sig[0] = -sig[0]
    if np.linalg.det(vt) < 0:
        vt[0] = -vt[0]
        sig[0] = -sig[0]
    return (m[:3, 3].copy(), quaternion(u), sig), (np.zeros(3), quaternion(vt), np.ones(3))


def continuous(quats: list[np.ndarray]) -> np.ndarray:
    """Quaternions with their signs chosen so that each is on the side of the previous (shortest arcs)."""
    out = np.array(quats, dtype=np.float64).reshape(-1, 4)
    for i in range(1, len(out)):
        if float(np.dot(out[i - 1], out[i])) < 0:
            out[i] = -out[i]
    return out


def scale_factor(m: np.ndarray) -> float:
    """How much a matrix scales lengths, on average (the cube root of its linear part's |determinant|)."""
    d = abs(float(np.linalg.det(np.asarray(m)[:3, :3])))
    return d ** (1.0 / 3.0) if d > 1e-300 else 0.0


# ---------------------------------------------------------------------------- lights
LUMENS_PER_WATT = 683.0
"""Luminous efficacy, lm/W: the factor glTF importers (Blender's) convert photometric units by."""

LUX_PER_INTENSITY = LUMENS_PER_WATT * math.pi
"""Illuminance (lux) of a Charli light of intensity 1, for the formats with photometric lights.

Charli lights a diffuse surface of (linear) albedo ρ to ρ·intensity·cos θ, with no fall-off; a
renderer of physical units (Blender's Cycles, measured: bench/blender_lights.py) lights it to
ρ·E·cos θ/π for an irradiance E in W/m², and glTF importers take E = lux / 683. So a directional
light of intensity I is 683π·I lux, and a point light, whose light falls off with the square of
the distance d, is 683π·I·d² candela, d its distance from the middle of the scene at the first
frame (`light_distance`): as bright as Charli's there, brighter nearer, dimmer further.
"""


def world_at(samples: "Samples", node: "Node", frame: int | None = None) -> np.ndarray:
    """A node's world matrix at a frame (its first present frame by default): its locals composed."""
    i = node.first() if frame is None else frame
    m = np.eye(4)
    n: Node | None = node
    while n is not None:
        m = np.asarray(n.locals_held()[i]) @ m
        n = samples.nodes.get(n.parent) if n.parent is not None else None
    return m


def light_distance(samples: "Samples", node: "Node") -> float:
    """The distance from a light to the middle of the scene at its first frame (at least a
    hundredth of the scene's size; the scene's size when nothing is drawn)."""
    if samples.centre is None:
        return max(samples.size, 1e-6)
    position = world_at(samples, node)[:3, 3]
    return max(float(np.linalg.norm(position - np.asarray(samples.centre))), 0.01 * samples.size, 1e-6)


# ---------------------------------------------------------------------------- bounds
def world_bounds(realisation) -> tuple[np.ndarray, np.ndarray] | None:
    """(lo, hi) of the world-space corners of every drawable primitive's box, or None when there is none."""
    boxes: dict[int, np.ndarray] = {}
    pts = []
    for rec, world, _ in realisation.primitives():
        g = rec.geometry
        if g is None or not len(g.vertices):
            continue
        c = boxes.get(id(g))
        if c is None:
            v = np.asarray(g.vertices, dtype=np.float64)
            lo, hi = v.min(axis=0), v.max(axis=0)
            c = boxes[id(g)] = np.array([[x, y, z, 1.0] for x in (lo[0], hi[0]) for y in (lo[1], hi[1])
                                         for z in (lo[2], hi[2])])
        pts.append(c @ np.asarray(world).T)
    if not pts:
        return None
    p = np.concatenate(pts)[:, :3]
    p = p[np.all(np.isfinite(p), axis=1)]
    if not len(p):
        return None
    return p.min(axis=0), p.max(axis=0)


def scene_size(realisation) -> float:
    """The diagonal of the world bounds (1 when there is nothing to measure)."""
    b = world_bounds(realisation)
    if b is None:
        return 1.0
    d = float(np.linalg.norm(b[1] - b[0]))
    return d if d > 1e-9 else 1.0


def segments(geometry) -> np.ndarray:
    """(K, 2) vertex-index pairs: the segments of a line primitive's polylines."""
    pairs = [(a, b) for line in geometry.lines for a, b in zip(line[:-1], line[1:])]
    return np.asarray(pairs, dtype=np.int64).reshape(-1, 2)


def edges(geometry) -> np.ndarray:
    """(K, 2) the distinct edges of a surface's faces (for wireframe drawing)."""
    seen = set()
    out = []
    for f in geometry.faces:
        for a, b in zip(f, (*f[1:], f[0])):
            k = (a, b) if a < b else (b, a)
            if k not in seen:
                seen.add(k)
                out.append(k)
    return np.asarray(out, dtype=np.int64).reshape(-1, 2)


def frame_name(path: str, frame: int, several: bool, width: int = 4) -> str:
    """`scene.obj` for one frame, `scene_0012.obj` (the kernel's frame number) for each of several."""
    if not several:
        return path
    import os

    stem, ext = os.path.splitext(path)
    return f"{stem}_{frame:0{width}d}{ext}" if frame >= 0 else f"{stem}_m{-frame:0{width}d}{ext}"


# ---------------------------------------------------------------------------- cameras and lights
def held_camera(kernel, frames: range, size=DEFAULT_SIZE):
    """The render loop's default camera for a run (framing the scene at its first, middle and last
    frames), or None when the scene has a camera of its own."""
    from ..render.loop import hold_camera

    return hold_camera(kernel, frames, size)


def camera_for(realisation, default, size=DEFAULT_SIZE):
    """The camera a picture of this frame is seen through: the scene's first camera, else `default`,
    else one framing this frame (`charli.render.camera.frame`)."""
    from ..render.camera import Camera, frame

    cam = Camera.of(realisation)
    if cam is not None:
        return cam
    if default is not None:
        return default
    b = world_bounds(realisation)
    pts = np.array([b[0], b[1]]) if b is not None else np.zeros((0, 3))
    return frame(pts, size[0] / size[1])


SceneLight = Light  # a light in world space: charli.render.lights


def scene_lights(realisation, camera) -> list[SceneLight]:
    """The realisation's lights, or, when it has none, the gl renderer's default rig placed for `camera`."""
    return placed_lights(realisation) or without_hemisphere(default_rig(*camera.basis()))


def exact(x: float) -> str:
    """A number with every digit a float has (17 significant), no `-0`: for vectors whose
    relations must survive the text (a camera's orthogonal axes)."""
    x = float(x)
    if x == 0 or not math.isfinite(x):
        return "0"
    return repr(x)


def fmt(x: float) -> str:
    """A number for a text format: up to 9 significant digits, no `-0`."""
    x = float(x)
    if x == 0 or not math.isfinite(x):
        return "0"
    s = f"{x:.9g}"
    return s


def pixel_size(camera, size, point) -> float:
    """The width in world units that one pixel of a `size` picture covers at `point`, seen by `camera`."""
    right, up, back = camera.basis()
    d = float(np.dot(np.asarray(point, dtype=np.float64) - camera.eye, -back))
    if not d > 1e-9:
        d = 1.0
    return 2.0 * d * math.tan(math.radians(min(max(float(camera.fov), 1e-3), 179.0)) / 2.0) / float(size[1])
