"""glTF 2.0 export (`.glb` binary, `.gltf` JSON with the buffer embedded as a data URI), with pygltflib.

**Nodes.** The hierarchy of `charli.export.sampling`: one node per model
instance, named by its instance-path step (`arm#2`), and one per primitive
(`cube`, `line#2`) with its mesh, camera or light; each node's `extras.path`
is its instance path (`body/upper_body/arm#2/lower_arm/cube`). A node's local
matrix is written as `translation`/`rotation`/`scale`; since glTF allows
only T·R·S there, a matrix with a shear (a non-uniform scale under a
rotation in one statement, `rotatez(30) scale(2, 1, 1)`) is split into two
nodes, the node itself with T·R₁·S and a child `name:shear` with R₂ (a
singular value decomposition) that holds the mesh and the children. Meshes
are shared by every node whose primitive has the same geometry (by content)
and material.

**Geometry.** Surfaces are triangle lists (each polygon triangulated by
`Geometry.triangles`, glTF having no polygons) without normals, so that
viewers shade them flat (glTF §3.7.2.1), as Charli's gl renderer does; a
mesh read with vertex colours carries them as COLOR_0 (linear); lines and
polylines, and surfaces with the `wireframe` attribute, are `LINES`
primitives. A mesh's vertex data is written once and shared by the meshes
that draw it with other materials.

**Materials** (metallic-roughness approximation of Charli's Blinn–Phong):
`baseColorFactor` = (colour in linear light, opacity): glTF's colours are
linear, the script's sRGB (`charli.colour`), with the gl renderer's defaults (0.8
grey surfaces, 0.08 near-black lines); `metallicFactor` 0; `roughnessFactor`
= (2 / (shininess + 2))^¼ (a Blinn–Phong exponent n matches a GGX α² of
2/(n+2), and glTF's roughness is √α), and 1 when no shininess is set (Charli
then draws no highlight); `alphaMode` `BLEND` when opacity < 1; all
double-sided (Charli lights both sides). Lines and wireframes are
`KHR_materials_unlit`, as the renderer draws them unshaded.

**Cameras and lights.** `camera(fov)` becomes a perspective camera with
`yfov` = fov (radians), `znear` 0.01 and no `zfar` (both look down local −Z).
`pointlight` and `dirlight` become `KHR_lights_punctual` point and
directional lights with `color` = the light's colour attribute (linear) and
`intensity` in the extension's photometric units: lux, and candela for a
point light, chosen so that a physically based renderer lights the middle of
the scene as Charli does (`charli.export.sampling.LUX_PER_INTENSITY`;
measured with Blender 3.4, bench/blender_lights.py); `ambient` has no glTF
counterpart: its node is kept, with `extras.ambient` = its intensity and
colour. The scene's `extras` hold its frame range and rate (`frame_start`,
`frame_end`, `fps`): Blender 3.4's importer sets no timeline from a file, it
keeps them as the scene's custom properties.

**Animation.** Every frame of the animation is traversed (`sample`); one
animation, "charli", has one input accessor of the frame times (seconds,
the kernel's own: a `--frames 10:20` selection starts at 10/fps), and for
each node whose local matrix changes, `translation`, `rotation` (quaternions
made sign-continuous) and `scale` channels for the components that change.
Interpolation is `STEP` when every source of time feeding the node's
transforms is a `step` interpolation (see `Samples.interpolation`),
otherwise `LINEAR`: the channels are sampled every frame, so they equal the
kernel's values at every frame time, and between frames they interpolate the
frames linearly (`spline`, `ease` and the other curves are not written as
`CUBICSPLINE`: the samples every frame already follow them, and a curve
through the frames would need tangents the kernel does not expose). A moving
shear animates both of its nodes (the decomposition is exact at every frame;
between frames, where the singular values cross, it may blend differently
from the kernel). A camera's `yfov` and a light's `color` and `intensity` are
animated through `KHR_animation_pointer`. A primitive whose look (colour,
opacity, shininess) changes is a **material switch**, which every importer
plays (Blender 3.4's ignores KHR_animation_pointer): a child per distinct
look, colours to the nearest of 256 sRGB steps, each drawing the same vertex
data with its own material, shown at its frames by a STEP `scale`; one whose
shape changes as well keeps one material animated through the pointer. A
STEP channel has keys only where its value changes, so a switch costs a few
keys, whatever the frame count.

**Moving lines** are a child node per segment, a unit segment along +X
placed by `translation`, `rotation` and an x `scale` of its length: data that
grows with the frame count (morph targets with one weight per shape a frame
grow with its square).

**Shape changes.** A surface whose geometry changes but keeps its vertex
count and its faces (an animated `cube(size)`, `pull`, `twist`) becomes a
mesh with one **morph target** per further distinct shape, and a `weights`
channel that is one-hot at each frame (so, with `LINEAR`, the shape at every
frame is exact and in between it blends the two frames' shapes). A primitive
whose topology changes (an animated `sphere` resolution, a marching-cubes
`blob`) is **baked**: one child node per distinct shape (`cube:shape2`),
shown at its frames by a `STEP` `scale` channel of 1 and hidden by 0.

**Structure changes.** When the hierarchy differs between frames (an `if`
whose condition varies, a `limit` that grows), the nodes of every frame are
exported, and each node that is missing from some frames is hidden there by
a `STEP` `scale` channel of 0 (its other channels hold their nearest values).
"""

from __future__ import annotations

import base64
import hashlib
import math
import os

import numpy as np

from ..errors import CharliError
from ..fileio import write_atomic
from ..colour import srgb_to_linear
from ..types.base import Geometry
from .sampling import (IDENTITY, LUX_PER_INTENSITY, Samples, continuous, decompose_many, edges, light_distance, look,
                       sample, segments, split_shear)

FLOAT, UINT = 5126, 5125
ARRAY_BUFFER, ELEMENT_ARRAY_BUFFER = 34962, 34963
TRIANGLES, LINES = 4, 1
ZNEAR = 0.01


def roughness(shininess: float | None) -> float:
    """glTF roughness for a Blinn–Phong exponent: (2 / (n + 2)) ** 0.25; 1 when unset."""
    if shininess is None:
        return 1.0
    return float((2.0 / (max(0.0, shininess) + 2.0)) ** 0.25)


def _pygltflib():
    try:
        import pygltflib
    except ImportError:  # pragma: no cover - a dependency
        raise CharliError("exporting glTF needs pygltflib", hint="pip install pygltflib") from None
    return pygltflib


class _Buffer:
    """The binary buffer: buffer views and accessors appended, each aligned to 4 bytes."""

    def __init__(self, g, lib) -> None:
        self.g, self.lib = g, lib
        self.blob = bytearray()

    def accessor(self, array: np.ndarray, type_: str, component: int = FLOAT, target: int | None = None,
                 minmax: bool = False) -> int:
        lib = self.lib
        dtype = np.float32 if component == FLOAT else np.uint32
        a = np.ascontiguousarray(array, dtype=dtype)
        widths = {"SCALAR": 1, "VEC2": 2, "VEC3": 3, "VEC4": 4, "MAT4": 16}
        count = a.size // widths[type_]
        data = a.tobytes()
        pad = (-len(self.blob)) % 4
        self.blob += b"\0" * pad
        offset = len(self.blob)
        self.blob += data
        view = lib.BufferView(buffer=0, byteOffset=offset, byteLength=len(data))
        if target is not None:
            view.target = target
        self.g.bufferViews.append(view)
        acc = lib.Accessor(bufferView=len(self.g.bufferViews) - 1, componentType=component, count=count,
                           type=type_)
        if minmax and count:
            flat = a.reshape(count, widths[type_]).astype(np.float64)
            acc.min = [float(x) for x in flat.min(axis=0)]
            acc.max = [float(x) for x in flat.max(axis=0)]
        self.g.accessors.append(acc)
        return len(self.g.accessors) - 1


def _vec(v) -> list[float]:
    return [float(x) for x in v]


class _Builder:
    def __init__(self, samples: Samples) -> None:
        self.lib = lib = _pygltflib()
        self.s = samples
        self.g = lib.GLTF2(asset=lib.Asset(version="2.0", generator="Charli"), scene=0)
        self.buf = _Buffer(self.g, lib)
        self.materials: dict[tuple, int] = {}
        self.meshes: dict[tuple, int] = {}
        self.geo_keys: dict[int, tuple] = {}
        self.channels: list[tuple] = []   # (target dict, values (F, k) array, interpolation)
        self.lights: list[dict] = []
        self.extensions: set[str] = set()
        self.inner: dict[str, int] = {}   # node key -> the glTF node its children attach to
        self.vertex_data: dict[tuple, tuple] = {}  # geometry key -> its accessors (shared by meshes)
        self._unit_segment: Geometry | None = None
        self.static: dict[str, tuple] = {}  # node key -> decomposition of a node that does not move

    # ------------------------------------------------------------ materials and meshes
    def material(self, lk, unlit: bool, own: bool = False) -> int:
        key = (lk.rgba, lk.shininess, unlit)
        if not own and key in self.materials:
            return self.materials[key]
        lib = self.lib
        m = lib.Material(
            pbrMetallicRoughness=lib.PbrMetallicRoughness(baseColorFactor=_vec(lk.linear_rgba), metallicFactor=0.0,
                                                          roughnessFactor=roughness(lk.shininess)),
            doubleSided=True, alphaMode="BLEND" if lk.opacity < 1.0 else "OPAQUE")
        if unlit:
            m.extensions = {"KHR_materials_unlit": {}}
            self.extensions.add("KHR_materials_unlit")
        self.g.materials.append(m)
        i = len(self.g.materials) - 1
        if not own:
            self.materials[key] = i
        return i

    def geometry_key(self, geometry, role: str, wire: bool) -> tuple:
        """(content digest, mode, vertex count, topology digest) of a geometry drawn in a role."""
        k = (id(geometry), role, wire)
        got = self.geo_keys.get(k)
        if got is None:
            v = np.ascontiguousarray(geometry.vertices, dtype=np.float64)
            idx = self.indices(geometry, role, wire)
            topo = hashlib.blake2b(idx.tobytes(), digest_size=16).hexdigest()
            mode = LINES if role == "line" or wire else TRIANGLES
            digest = hashlib.blake2b(v.tobytes(), digest_size=16).hexdigest() + topo
            if _colours(geometry, role, wire) is not None:
                digest += hashlib.blake2b(np.ascontiguousarray(geometry.colours).tobytes(), digest_size=8).hexdigest()
            got = self.geo_keys[k] = (digest, mode, len(v), topo)
        return got

    @staticmethod
    def indices(geometry, role: str, wire: bool) -> np.ndarray:
        if role == "line":
            return segments(geometry)
        if wire:
            return edges(geometry)
        return np.asarray(geometry.triangles, dtype=np.int64).reshape(-1, 3)

    def primitive(self, geometry, role: str, wire: bool, material: int, targets=()):
        lib = self.lib
        v = np.asarray(geometry.vertices, dtype=np.float64).reshape(-1, 3)
        idx = self.indices(geometry, role, wire)
        if not len(v) or not len(idx):
            return None
        gkey = self.geometry_key(geometry, role, wire)
        shared = self.vertex_data.get(gkey) if not targets else None
        if shared is None:
            pos = self.buf.accessor(v, "VEC3", target=ARRAY_BUFFER, minmax=True)
            ind = self.buf.accessor(idx.reshape(-1), "SCALAR", UINT, target=ELEMENT_ARRAY_BUFFER)
            colours = _colours(geometry, role, wire)
            col = None if colours is None else self.buf.accessor(colours, "VEC4", target=ARRAY_BUFFER)
            shared = (pos, ind, col)
            if not targets:
                self.vertex_data[gkey] = shared
        pos, ind, col = shared
        attributes = lib.Attributes(POSITION=pos)
        if col is not None:
            attributes.COLOR_0 = col
        p = lib.Primitive(attributes=attributes, indices=ind, material=material,
                          mode=LINES if role == "line" or wire else TRIANGLES)
        if targets:
            p.targets = [lib.Attributes(POSITION=self.buf.accessor(t - v, "VEC3", target=ARRAY_BUFFER, minmax=True))
                         for t in targets]
        return p

    def mesh(self, name: str, geometry, role: str, wire: bool, material: int) -> int | None:
        key = (self.geometry_key(geometry, role, wire)[0], wire, material)
        if key in self.meshes:
            return self.meshes[key]
        p = self.primitive(geometry, role, wire, material)
        if p is None:
            self.meshes[key] = None
            return None
        self.g.meshes.append(self.lib.Mesh(name=name, primitives=[p]))
        i = self.meshes[key] = len(self.g.meshes) - 1
        return i

    # ------------------------------------------------------------ nodes
    def add_node(self, **kw) -> int:
        self.g.nodes.append(self.lib.Node(**kw))
        return len(self.g.nodes) - 1

    def transform(self, node, index: int) -> None:
        """Set the node's static transform, or add its TRS channels (a sheared node gets an inner one)."""
        s = self.s
        gnode = self.g.nodes[index]
        held = node.locals_held()
        animated = node.moves or not node.always
        if not animated:
            m = held[0]
            t, q, sc, ok = self.static[node.key]
            if ok:
                if m is not IDENTITY:
                    _set_trs(gnode, t, q, sc)
                return
            # glTF requires a node's matrix to be T·R·S: a shear is two nodes (see the module's doc)
            outer, inner = split_shear(np.asarray(m))
            _set_trs(gnode, *outer)
            child = self.add_node(name=f"{node.name}:shear")
            _set_trs(self.g.nodes[child], *inner)
            gnode.children.append(child)
            self.inner[node.key] = child
            return
        t, q, sc, ok = decompose_many(np.stack(held))
        visible = np.array(node.present, dtype=np.float64)
        interp = s.interpolation(node.items)
        if ok.all():
            self._trs_channels(index, t, q, sc, visible, interp)
        else:
            outer, inner = zip(*(split_shear(np.asarray(m)) for m in held))
            self._trs_channels(index, *_stack(outer), visible, interp)
            child = self.add_node(name=f"{node.name}:shear")
            self._trs_channels(child, *_stack(inner), np.ones(len(held)), interp)
            gnode.children.append(child)
            self.inner[node.key] = child

    def _trs_channels(self, index: int, t, q, sc, visible: np.ndarray, interp: str) -> None:
        gnode = self.g.nodes[index]
        q = continuous(q)
        f0 = int(np.argmax(visible > 0)) if visible.any() else 0
        _set_trs(gnode, t[f0], q[f0], sc[f0])
        if _varies(t):
            self.channels.append(({"node": index, "path": "translation"}, t, interp))
        if _varies(q):
            self.channels.append(({"node": index, "path": "rotation"}, q, interp))
        if not visible.all():
            self.channels.append(({"node": index, "path": "scale"}, sc * visible[:, None], "STEP"))
        elif _varies(sc):
            self.channels.append(({"node": index, "path": "scale"}, sc, interp))

    def pointer(self, pointer: str, values: np.ndarray, interp: str) -> None:
        self.extensions.add("KHR_animation_pointer")
        self.channels.append(({"pointer": pointer}, values, interp))

    def build_node(self, node) -> int:
        """The glTF node of a sampled node (its transform, and what it holds); returns its index."""
        index = self.add_node(name=node.name, extras={"path": node.path})
        self.transform(node, index)
        holder = self.inner.setdefault(node.key, index)  # the inner node of a sheared one
        kind = node.kind
        if kind in ("surface", "line"):
            self.attach_mesh(node, holder)
        elif kind == "camera":
            self.attach_camera(node, holder)
        elif kind == "light":
            self.attach_light(node, holder)
        return index

    def _looks(self, node):
        return node.held([look(a, node.kind) if p else None for a, p in zip(node.attrs, node.present)])

    def attach_mesh(self, node, index: int) -> None:
        s = self.s
        role = node.kind
        records = node.held(node.record)
        looks = self._looks(node)
        # material: shared when the look is constant, its own (animated) otherwise
        unlit = role == "line" or any(lk.wireframe for lk in looks)
        constant_look = all(lk == looks[0] for lk in looks)
        mat = self.material(looks[0], unlit) if constant_look else None
        # shapes
        shapes: dict[str, int] = {}
        shape_geo: list = []
        shape_wire: list = []
        per_frame = []
        for rec, lk in zip(records, looks):
            g = rec.geometry
            wire = role == "surface" and lk.wireframe
            key = self.geometry_key(g, role, wire)
            sk = f"{key[0]}:{int(wire)}"
            if sk not in shapes:
                shapes[sk] = len(shape_geo)
                shape_geo.append(g)
                shape_wire.append(wire)
            per_frame.append(shapes[sk])
        gnode = self.g.nodes[index]
        if not constant_look:
            if len(shape_geo) == 1 and len(set(shape_wire)) == 1:
                self.look_switch(node, index, shape_geo[0], shape_wire[0], looks, unlit)
                return
            mat = self.animated_material(node, looks, unlit)  # (a changing shape too: the pointer only)
        if len(shape_geo) == 1:
            m = self.mesh(node.name, shape_geo[0], role, shape_wire[0], mat)
            if m is not None:
                gnode.mesh = m
            return
        if role == "line" and self.segment_nodes(node, index, records, mat):
            return
        keys = [self.geometry_key(g, role, w) for g, w in zip(shape_geo, shape_wire)]
        same = all(k[1:] == keys[0][1:] for k in keys) and len(set(shape_wire)) == 1
        interp = s.interpolation([r.item for r in records if r is not None] + list(node.items.values()))
        if same and keys[0][2] > 0:
            targets = [np.asarray(g.vertices, dtype=np.float64) for g in shape_geo[1:]]
            p = self.primitive(shape_geo[0], role, shape_wire[0], mat, targets)
            if p is None:
                return
            n = len(targets)
            w = np.zeros((len(per_frame), n))
            for i, k in enumerate(per_frame):
                if k > 0:
                    w[i, k - 1] = 1.0
            # the mesh is this node's own, so its default weights are the node's at its first frame
            self.g.meshes.append(self.lib.Mesh(name=node.name, primitives=[p], weights=_vec(w[node.first()])))
            gnode.mesh = len(self.g.meshes) - 1
            self.channels.append(({"node": index, "path": "weights"}, w, interp))
            return
        # baked: a child per shape, shown at its frames
        for k, (g, wire) in enumerate(zip(shape_geo, shape_wire)):
            m = self.mesh(node.name, g, role, wire, mat)
            shown = np.array([1.0 if x == k else 0.0 for x in per_frame])
            child = self.add_node(name=f"{node.name}:shape{k + 1}", scale=[float(shown[node.first()])] * 3)
            if m is not None:
                self.g.nodes[child].mesh = m
            self.channels.append(({"node": child, "path": "scale"}, np.repeat(shown[:, None], 3, axis=1),
                                  "STEP"))
            gnode.children.append(child)

    def animated_material(self, node, looks, unlit: bool) -> int:
        """A material of the node's own whose colour, opacity and roughness follow the frames
        through KHR_animation_pointer."""
        mat = self.material(looks[0], unlit, own=True)
        interp = self.s.interpolation(node.attr_items)
        rgba = np.array([lk.linear_rgba for lk in looks])
        if _varies(rgba):
            self.pointer(f"/materials/{mat}/pbrMetallicRoughness/baseColorFactor", rgba, interp)
        rough = np.array([[roughness(lk.shininess)] for lk in looks])
        if _varies(rough):
            self.pointer(f"/materials/{mat}/pbrMetallicRoughness/roughnessFactor", rough, interp)
        if any(lk.opacity < 1.0 for lk in looks):
            self.g.materials[mat].alphaMode = "BLEND"
        return mat

    def look_switch(self, node, index: int, geometry, wire: bool, looks, unlit: bool) -> None:
        """A changing look as a switch of materials: a child per distinct look (colours to the
        nearest of 256 steps of sRGB, as a picture would show them), each with the same vertex data
        and its own material, shown at its frames by a STEP `scale` (keys only where it changes).
        Every importer plays it, Blender 3.4's included, which ignores KHR_animation_pointer."""
        def step(lk):
            return (tuple(int(round(c * 255)) for c in lk.rgba), roughness(lk.shininess))

        which: dict[tuple, int] = {}
        per_frame = [which.setdefault(step(lk), len(which)) for lk in looks]
        first_look = {k: looks[per_frame.index(k)] for k in range(len(which))}
        for k in range(len(which)):
            mat = self.material(first_look[k], unlit)
            m = self.mesh(node.name, geometry, node.kind, wire, mat)
            shown = np.array([1.0 if x == k else 0.0 for x in per_frame])
            child = self.add_node(name=f"{node.name}:look{k + 1}", scale=[float(shown[node.first()])] * 3)
            if m is not None:
                self.g.nodes[child].mesh = m
            self.channels.append(({"node": child, "path": "scale"}, np.repeat(shown[:, None], 3, axis=1), "STEP"))
            self.g.nodes[index].children.append(child)

    def unit_segment(self) -> Geometry:
        if self._unit_segment is None:
            v = np.array([[0.0, 0.0, 0.0], [1.0, 0.0, 0.0]])
            v.setflags(write=False)
            self._unit_segment = Geometry(v, lines=((0, 1),))
        return self._unit_segment

    def segment_nodes(self, node, index: int, records, mat: int) -> bool:
        """A moving line as a child node per segment, each a unit segment along +X placed by TRS
        channels (translation at its start, rotation onto its direction, its length as the x
        scale): data that grows with the frames, where morph targets with a weight per shape grow
        with their square. False when the frames' segment counts differ."""
        pairs = [segments(r.geometry) for r in records]
        if not pairs or any(len(p) != len(pairs[0]) for p in pairs) or not len(pairs[0]):
            return False
        ends = np.stack([np.asarray(r.geometry.vertices, dtype=np.float64)[p] for r, p in zip(records, pairs)])
        start, d = ends[:, :, 0], ends[:, :, 1] - ends[:, :, 0]          # (F, K, 3)
        length = np.linalg.norm(d, axis=2)
        q = _turns_from_x(d, length)
        mesh = self.mesh(f"{node.name}:segment", self.unit_segment(), "line", False, mat)
        interp = self.s.interpolation([r.item for r in records if r is not None] + list(node.items.values()))
        f0 = node.first()
        for k in range(len(pairs[0])):
            child = self.add_node(name=f"{node.name}:segment{k + 1}", mesh=mesh)
            scale = np.stack([length[:, k], np.ones(len(length)), np.ones(len(length))], axis=1)
            qk = continuous(list(q[:, k]))
            _set_trs(self.g.nodes[child], start[f0, k], qk[f0], scale[f0])
            for path, values in (("translation", start[:, k]), ("rotation", qk), ("scale", scale)):
                if _varies(values):
                    self.channels.append(({"node": child, "path": path}, values, interp))
            self.g.nodes[index].children.append(child)
        return True

    def attach_camera(self, node, index: int) -> None:
        lib = self.lib
        records = node.held(node.record)
        fovs = np.array([[_fov(r)] for r in records])
        cam = lib.Camera(type="perspective", perspective=lib.Perspective(yfov=float(fovs[node.first(), 0]),
                                                                         znear=ZNEAR))
        self.g.cameras.append(cam)
        i = len(self.g.cameras) - 1
        self.g.nodes[index].camera = i
        if _varies(fovs):
            self.pointer(f"/cameras/{i}/perspective/yfov", fovs,
                         self.s.interpolation([r.item for r in records]))

    def attach_light(self, node, index: int) -> None:
        records = node.held(node.record)
        attrs = node.held(node.attrs)
        name = records[node.first()].name
        intensity = np.array([[float(r.params[0]) if r.params else 1.0] for r in records])
        colour = np.array([list((a or {}).get("colour", (1.0, 1.0, 1.0))) for a in attrs], dtype=np.float64)
        colour = srgb_to_linear(np.clip(colour, 0.0, None))
        if name not in ("pointlight", "dirlight"):
            self.g.nodes[index].extras = {"path": node.path, name: float(intensity[node.first(), 0]),
                                          "colour": _vec(colour[node.first()])}
            return
        self.extensions.add("KHR_lights_punctual")
        f = node.first()
        # photometric: lux for a directional light, candela for a point light (see LUX_PER_INTENSITY)
        units = LUX_PER_INTENSITY * (light_distance(self.s, node) ** 2 if name == "pointlight" else 1.0)
        intensity = intensity * units
        self.lights.append({"type": "point" if name == "pointlight" else "directional",
                            "color": _vec(colour[f]), "intensity": float(intensity[f, 0]), "name": node.path})
        i = len(self.lights) - 1
        self.g.nodes[index].extensions = {"KHR_lights_punctual": {"light": i}}
        interp = self.s.interpolation([r.item for r in records] + list(node.attr_items.values()))
        if _varies(colour):
            self.pointer(f"/extensions/KHR_lights_punctual/lights/{i}/color", colour, interp)
        if _varies(intensity):
            self.pointer(f"/extensions/KHR_lights_punctual/lights/{i}/intensity", intensity, interp)

    # ------------------------------------------------------------ the whole
    def build(self):
        lib = self.lib
        s = self.s
        indices: dict[str, int] = {}
        still = [n for n in s.nodes.values() if not (n.moves or not n.always)]
        if still:  # the static nodes' decompositions, in one go
            t, q, sc, ok = decompose_many(np.stack([n.local[0] for n in still]))
            self.static = {n.key: (t[i], q[i], sc[i], ok[i]) for i, n in enumerate(still)}
        for key, node in s.nodes.items():
            indices[key] = self.build_node(node)
            if node.parent is not None:
                self.g.nodes[self.inner[node.parent]].children.append(indices[key])
        # the frame range: Blender 3.4's importer sets no timeline from a file (it reads the keys'
        # times at the scene's fps); it keeps a scene's extras as custom properties
        extras = {"fps": float(s.fps), "frame_start": int(s.frames[0]), "frame_end": int(s.frames[-1])}
        self.g.scenes = [lib.Scene(name="charli", nodes=[indices[k] for k in s.roots], extras=extras)]
        if self.lights:
            self.g.extensions = {**(self.g.extensions or {}), "KHR_lights_punctual": {"lights": self.lights}}
        if self.channels and len(s) > 1:
            times = self.buf.accessor(s.times, "SCALAR", minmax=True)
            anim = lib.Animation(name="charli")
            widths = {1: "SCALAR", 3: "VEC3", 4: "VEC4"}
            for target, values, interp in self.channels:
                values = np.asarray(values, dtype=np.float64).reshape(len(s), -1)
                type_ = widths.get(values.shape[1], "SCALAR")
                source = times
                if interp == "STEP":  # a key only where the value changes (and the first)
                    keep = np.ones(len(values), dtype=bool)
                    keep[1:] = np.any(values[1:] != values[:-1], axis=1)
                    if not keep.all():
                        values = values[keep]
                        source = self.buf.accessor(s.times[keep], "SCALAR", minmax=True)
                out = self.buf.accessor(values.reshape(-1), type_)
                anim.samplers.append(lib.AnimationSampler(input=source, output=out, interpolation=interp))
                if "pointer" in target:
                    t = lib.AnimationChannelTarget(path="pointer")
                    t.extensions = {"KHR_animation_pointer": {"pointer": target["pointer"]}}
                else:
                    t = lib.AnimationChannelTarget(node=target["node"], path=target["path"])
                anim.channels.append(lib.AnimationChannel(sampler=len(anim.samplers) - 1, target=t))
            self.g.animations = [anim]
        else:
            self.extensions.discard("KHR_animation_pointer")
        if self.extensions:
            self.g.extensionsUsed = sorted(self.extensions)
        return self.g


def _set_trs(gnode, t, q, s) -> None:
    t, q, s = _vec(t), _vec(q), _vec(s)
    gnode.translation = t if t != [0.0, 0.0, 0.0] else None
    gnode.rotation = q if q != [0.0, 0.0, 0.0, 1.0] else None
    gnode.scale = s if s != [1.0, 1.0, 1.0] else None


def _stack(decs):
    return tuple(np.array([d[i] for d in decs], dtype=np.float64) for i in range(3))


def _varies(a, tol: float = 1e-9) -> bool:
    """The rows of `a` differ by more than rounding (relative to the values' size)."""
    a = np.asarray(a, dtype=np.float64)
    if len(a) < 2:
        return False
    return float(np.abs(a - a[0]).max()) > tol * max(1.0, float(np.abs(a).max()))


def _colours(geometry, role: str, wire: bool) -> np.ndarray | None:
    """A surface's vertex colours for COLOR_0 (linear, with their opacity), or None."""
    c = getattr(geometry, "colours", None)
    if c is None or role != "surface" or wire or len(c) != len(geometry.vertices):
        return None
    c = np.asarray(c, dtype=np.float64)
    return np.concatenate([srgb_to_linear(c[:, :3]), c[:, 3:4]], axis=1)


def _turns_from_x(d: np.ndarray, length: np.ndarray) -> np.ndarray:
    """(..., 4) quaternions (x, y, z, w) turning +X onto the directions d (..., 3) of the given
    lengths (the shortest turn; a half turn about +Y for −X; the identity for a zero length)."""
    u = np.where(length[..., None] > 0, d / np.where(length > 0, length, 1.0)[..., None], (1.0, 0.0, 0.0))
    axis = np.stack([np.zeros_like(u[..., 0]), -u[..., 2], u[..., 1]], axis=-1)   # +X × u
    w = 1.0 + u[..., 0]
    q = np.concatenate([axis, w[..., None]], axis=-1)
    opposite = w < 1e-12
    q[opposite] = (0.0, 1.0, 0.0, 0.0)
    return q / np.linalg.norm(q, axis=-1, keepdims=True)


def _fov(record) -> float:
    fov = float(record.params[0]) if record.params else 45.0
    return math.radians(min(max(fov, 1e-3), 179.999))


def build(kernel, frames: range | None = None):
    """The pygltflib `GLTF2` document of a kernel's animation over `frames` (buffer not yet attached)."""
    b = _Builder(sample(kernel, frames))
    g = b.build()
    return g, bytes(b.buf.blob)


def write(kernel, path, frames: range | None = None, **options) -> list[str]:
    """Write `path` (.glb or .gltf) atomically; returns [path]."""
    lib = _pygltflib()
    path = os.fspath(path)
    g, blob = build(kernel, frames)
    if path.lower().endswith(".glb"):
        if blob:
            g.buffers = [lib.Buffer(byteLength=len(blob))]
            g.set_binary_blob(blob)
        data = b"".join(g.save_to_bytes())
    else:
        if blob:
            uri = "data:application/octet-stream;base64," + base64.b64encode(blob).decode("ascii")
            g.buffers = [lib.Buffer(byteLength=len(blob), uri=uri)]
        data = g.gltf_to_json()
    write_atomic(path, data)
    return [path]
