"""USD export (`.usda` text, `.usdc` or `.usd` crate), with usd-core (`pxr`).

**Stage.** Y up, one metre a unit, `timeCodesPerSecond` = `framesPerSecond`
= the kernel's fps, and time codes are the kernel's frame numbers:
`startTimeCode`/`endTimeCode` are the first and last exported frames. The
default prim is `/World`.

**Prims.** The hierarchy of `charli.export.sampling`: an `Xform` per model
instance and, for the primitives, a `Mesh` (surfaces: `points`,
`faceVertexCounts`, `faceVertexIndices` of the polygons as they are,
`subdivisionScheme` "none" so that they stay flat, double-sided), a linear
`BasisCurves` (lines and polylines, and surfaces with the `wireframe`
attribute as their edges; constant `widths` of 0.3% of the scene's size in
world units, divided by the prim's scale so that deep levels of a recursion
are not thinner), a `Camera`, or a light. Names are the instance-path steps
made valid USD identifiers (`arm#2` → `arm_2`; a clash gets a further
`_n`); `customData.charliPath` holds the instance path.

**Transforms** are one `xformOp:transform` matrix per prim (USD's row-vector
`GfMatrix4d` is the transpose of Charli's column-vector matrix), so shears are
kept exactly; looks are `primvars:displayColor` and `primvars:displayOpacity`
(constant), with the gl renderer's defaults; `displayColor` is in linear
light, as USD's colours are (the script's are sRGB, `charli.colour`), and
a mesh file's vertex colours are a `vertex` displayColor.

**Time samples.** Everything that changes between the exported frames —
transforms, points and topology, colours and opacities, widths, a camera's
apertures, a light's colour and intensity — is written as time samples at
the frames where it changes and the frames just before (so that USD's linear
interpolation between the samples gives every frame's value); what does not
change is a default value. A prim missing from some frames (an `if`, a
growing `limit`) has `visibility` samples: "invisible" there, "inherited"
elsewhere.

**Cameras**: `focalLength` 50 and `verticalAperture` = 2·50·tan(fov/2), so
the vertical field of view is Charli's; `horizontalAperture` is that times
the aspect ratio (`aspect`, default 16:9); `clippingRange` (0.01, 10000);
both look down local −Z with +Y up. **Lights**: `pointlight` → a
`SphereLight` with `treatAsPoint`, `dirlight` → a `DistantLight` (USD's shine
along local −Z too), `ambient` → a `DomeLight`; `color` is the light's colour
attribute in linear light. Intensities are UsdLux's (emitted luminance, in
nits, times 2^`exposure`; `normalize` on for the sphere and distant lights,
so that their size does not change their power), chosen so that a renderer
of physical units lights a diffuse surface as Charli does (ρ·intensity·cos θ,
no fall-off): a dome of luminance I reflects ρ·I, so an `ambient` is its
intensity; a normalized distant light's intensity is the illuminance E,
which a diffuse surface reflects as ρE/π, so a `dirlight` is π·I; a
normalized sphere light of intensity L lights a surface d away to L/(4d²),
so a `pointlight` is 4π·I·d², d its distance from the middle of the scene at
the first frame (as the glTF export's candela).

The split between `intensity` and `exposure` serves Blender 3.x too, whose
USD importer takes a light's energy as `intensity` alone (it reads no
`exposure`, `normalize` or area): `intensity` is the Blender watts that
light as Charli does (the glTF export's units through Blender's glTF
conversion: a point light 4π²·I·d² W, a sun π·I W/m²), and `exposure` is
log2 of UsdLux's value over them (−log2 π for a point light, 0 for a
distant light), constant per light, so that an animated intensity's samples
are all in one ratio. A `DomeLight` is I with exposure 0: Blender 3.x makes
it a point light of I W at its origin, not a world (measured in
bench/blender_lights.py, docs/models.md).
"""

from __future__ import annotations

import math
import os
import re

import numpy as np

from ..fileio import atomic_path
from ..errors import CharliError, CharliFileError
from ..colour import srgb_to_linear
from .sampling import (DEFAULT_SIZE, LUMENS_PER_WATT, LUX_PER_INTENSITY, edges, light_distance, look, sample,
                       scale_factor)

FOCAL = 50.0
LINE_WIDTH = 0.003  # of the scene's size


def _pxr():
    try:
        from pxr import Gf, Sdf, Usd, UsdGeom, UsdLux, Vt
    except ImportError:  # pragma: no cover - a dependency
        raise CharliError("exporting USD needs usd-core", hint="pip install usd-core") from None
    return Gf, Sdf, Usd, UsdGeom, UsdLux, Vt


_INVALID = re.compile(r"[^A-Za-z0-9_]")


def identifier(name: str) -> str:
    """A valid USD prim name for an instance-path step: `arm#2` -> `arm_2`."""
    s = _INVALID.sub("_", name) or "_"
    return "_" + s if s[0].isdigit() else s


def _runs(values, same) -> list[int]:
    """The frame indices to sample: where a value differs from the one before or the one after."""
    n = len(values)
    keep = []
    for i in range(n):
        if (i > 0 and not same(values[i], values[i - 1])) or (i + 1 < n and not same(values[i], values[i + 1])):
            keep.append(i)
    return keep


def _eq(a, b) -> bool:
    if a is b:
        return True
    if isinstance(a, np.ndarray) or isinstance(b, np.ndarray):
        return np.shape(a) == np.shape(b) and bool(np.array_equal(a, b))
    return a == b


class _Writer:
    def __init__(self, samples, aspect: float) -> None:
        self.Gf, self.Sdf, self.Usd, self.UsdGeom, self.UsdLux, self.Vt = _pxr()
        self.s = samples
        self.aspect = aspect
        self.codes = [float(f) for f in samples.frames]
        self.stage = self.Usd.Stage.CreateInMemory()
        self.paths: dict[str, str] = {}
        self.names: dict[str, set] = {}
        self._look_cache: dict[str, list] = {}

    def timed(self, attr, values, convert, same=_eq) -> None:
        """Set an attribute to per-frame values: a default when they are all the same, else samples."""
        keep = _runs(values, same)
        if not keep:
            attr.Set(convert(values[0]))
            return
        for i in keep:
            attr.Set(convert(values[i]), self.codes[i])

    # ------------------------------------------------------------ conversions
    def matrix(self, m):
        return self.Gf.Matrix4d(np.asarray(m, dtype=np.float64).T.tolist())

    def vec3f_array(self, a):
        return self.Vt.Vec3fArray.FromNumpy(np.ascontiguousarray(a, dtype=np.float32).reshape(-1, 3))

    def int_array(self, a):
        return self.Vt.IntArray.FromNumpy(np.ascontiguousarray(a, dtype=np.int32).reshape(-1))

    # ------------------------------------------------------------ prims
    def prim_path(self, node) -> str:
        parent = self.paths[node.parent] if node.parent is not None else "/World"
        taken = self.names.setdefault(parent, set())
        base = name = identifier(node.name)
        n = 1
        while name in taken:
            n += 1
            name = f"{base}_{n}"
        taken.add(name)
        path = self.paths[node.key] = f"{parent}/{name}"
        return path

    def type_name(self, node) -> str:
        """The USD schema type of a node's prim."""
        kind = node.kind
        if kind == "group":
            return "Xform"
        if kind == "surface":
            return "BasisCurves" if all(lk.wireframe for lk in self._looks(node)) else "Mesh"
        if kind == "line":
            return "BasisCurves"
        if kind == "camera":
            return "Camera"
        name = node.record[node.first()].name
        return {"pointlight": "SphereLight", "dirlight": "DistantLight"}.get(name, "DomeLight")

    def _looks(self, node):
        got = self._look_cache.get(node.key)
        if got is None:
            got = self._look_cache[node.key] = node.held(
                [look(a, node.kind) if p else None for a, p in zip(node.attrs, node.present)])
        return got

    def transform(self, node, prim) -> None:
        xf = self.UsdGeom.Xformable(prim)
        op = xf.AddTransformOp()
        if node.moves:
            self.timed(op.GetAttr(), node.locals_held(), self.matrix)
        else:
            op.Set(self.matrix(node.local[node.first()]))
        if not node.always:
            vis = self.UsdGeom.Imageable(prim).CreateVisibilityAttr()
            values = ["inherited" if p else "invisible" for p in node.present]
            self.timed(vis, values, lambda v: v)

    def looks(self, node, gprim, looks) -> None:
        if all(lk == looks[0] for lk in looks):
            looks = looks[:1]
        geometry = node.record[node.first()].geometry if node.kind == "surface" else None
        own = getattr(geometry, "colours", None)
        if own is not None and len(looks) == 1 and not looks[0].coloured and len(own) == len(geometry.vertices):
            # a mesh file's vertex colours (linear), when no colour attribute overrides them
            colour = gprim.CreateDisplayColorPrimvar(self.UsdGeom.Tokens.vertex)
            colour.GetAttr().Set(self.vec3f_array(srgb_to_linear(np.asarray(own, dtype=np.float64)[:, :3])))
        else:
            colour = gprim.CreateDisplayColorPrimvar(self.UsdGeom.Tokens.constant)
            self.timed(colour.GetAttr(), [lk.linear for lk in looks],
                       lambda c: self.Vt.Vec3fArray([self.Gf.Vec3f(*c)]))
        if any(lk.opacity < 1.0 for lk in looks):
            op = gprim.CreateDisplayOpacityPrimvar(self.UsdGeom.Tokens.constant)
            self.timed(op.GetAttr(), [lk.opacity for lk in looks], lambda a: self.Vt.FloatArray([a]))

    def mesh(self, node, mesh) -> None:
        records = node.held(node.record)
        geos = [r.geometry for r in records]
        mesh.CreateSubdivisionSchemeAttr().Set(self.UsdGeom.Tokens.none)
        mesh.CreateDoubleSidedAttr().Set(True)
        self.timed(mesh.CreatePointsAttr(), geos, lambda g: self.vec3f_array(g.vertices), _same_points)
        self.timed(mesh.CreateFaceVertexCountsAttr(), geos,
                   lambda g: self.int_array([len(f) for f in g.faces]), _same_faces)
        self.timed(mesh.CreateFaceVertexIndicesAttr(), geos,
                   lambda g: self.int_array([i for f in g.faces for i in f]), _same_faces)
        self.extent(mesh, geos)
        self.looks(node, mesh, self._looks(node))

    def extent(self, gprim, geos) -> None:
        def ext(g):
            v = np.asarray(g.vertices, dtype=np.float64).reshape(-1, 3)
            if not len(v):
                return self.Vt.Vec3fArray([self.Gf.Vec3f(0, 0, 0), self.Gf.Vec3f(0, 0, 0)])
            return self.Vt.Vec3fArray([self.Gf.Vec3f(*v.min(axis=0).tolist()), self.Gf.Vec3f(*v.max(axis=0).tolist())])

        self.timed(gprim.CreateExtentAttr(), geos, ext, _same_points)

    def curves(self, node, curves) -> None:
        records = node.held(node.record)
        geos = [r.geometry for r in records]
        curves.CreateTypeAttr().Set(self.UsdGeom.Tokens.linear)
        if node.kind == "line":
            def counts(g):
                return self.int_array([len(line) for line in g.lines])

            def points(g):
                v = np.asarray(g.vertices, dtype=np.float64).reshape(-1, 3)
                idx = [i for line in g.lines for i in line]
                return self.vec3f_array(v[idx] if idx else np.zeros((0, 3)))
        else:
            def counts(g):
                return self.int_array([2] * len(edges(g)))

            def points(g):
                v = np.asarray(g.vertices, dtype=np.float64).reshape(-1, 3)
                e = edges(g)
                return self.vec3f_array(v[e.reshape(-1)] if len(e) else np.zeros((0, 3)))

        self.timed(curves.CreateCurveVertexCountsAttr(), geos, counts, _same_faces)
        self.timed(curves.CreatePointsAttr(), geos, points, _same_points)
        self.extent(curves, geos)
        # widths: a constant world width, whatever the prim's scale
        worlds = self.world_scales(node)
        width = LINE_WIDTH * self.s.size
        curves.SetWidthsInterpolation(self.UsdGeom.Tokens.constant)
        self.timed(curves.CreateWidthsAttr(), [width / w if w > 0 else width for w in worlds],
                   lambda w: self.Vt.FloatArray([w]), lambda a, b: abs(a - b) <= 1e-12 * max(abs(a), 1e-300))
        self.looks(node, curves, self._looks(node))

    def world_scales(self, node) -> list[float]:
        """Per frame, the scale factor of the node's world matrix (held where it is absent)."""
        nodes = self.s.nodes
        chain = []
        n = node
        while n is not None:
            chain.append(n.locals_held())
            n = nodes.get(n.parent) if n.parent is not None else None
        out = []
        for i in range(len(self.codes)):
            m = np.eye(4)
            for locals_ in reversed(chain):
                m = m @ locals_[i]
            out.append(scale_factor(m))
        return out

    def camera(self, node, cam) -> None:
        records = node.held(node.record)
        fovs = [float(r.params[0]) if r.params else 45.0 for r in records]
        cam.CreateProjectionAttr().Set(self.UsdGeom.Tokens.perspective)
        cam.CreateFocalLengthAttr().Set(FOCAL)
        vert = [2.0 * FOCAL * math.tan(math.radians(min(max(f, 1e-3), 179.999)) / 2.0) for f in fovs]
        self.timed(cam.CreateVerticalApertureAttr(), vert, float)
        self.timed(cam.CreateHorizontalApertureAttr(), [v * self.aspect for v in vert], float)
        cam.CreateClippingRangeAttr().Set(self.Gf.Vec2f(0.01, 10000.0))

    def light(self, node, light) -> None:
        records = node.held(node.record)
        attrs = node.held(node.attrs)
        intensity = [float(r.params[0]) if r.params else 1.0 for r in records]
        colour = [tuple(float(c) for c in srgb_to_linear(np.clip((a or {}).get("colour", (1.0, 1.0, 1.0)), 0, None)))
                  for a in attrs]
        # UsdLux units (module docstring): intensity·2^exposure is UsdLux's value, `intensity` alone
        # Blender 3.x's watts (its importer reads no exposure)
        spec, watts = _units(light, self.UsdLux, light_distance(self.s, node))
        exposure = math.log2(spec / watts)
        light.CreateExposureAttr().Set(exposure)
        self.timed(light.CreateIntensityAttr(), [i * watts for i in intensity], float)
        self.timed(light.CreateColorAttr(), colour, lambda c: self.Gf.Vec3f(*c))
        if not isinstance(light, self.UsdLux.DomeLight):
            light.CreateNormalizeAttr().Set(True)
        if isinstance(light, self.UsdLux.SphereLight):
            light.CreateTreatAsPointAttr().Set(True)
            light.CreateRadiusAttr().Set(0.0)

    def build(self):
        UsdGeom = self.UsdGeom
        stage = self.stage
        s = self.s
        UsdGeom.SetStageUpAxis(stage, UsdGeom.Tokens.y)
        UsdGeom.SetStageMetersPerUnit(stage, 1.0)
        stage.SetTimeCodesPerSecond(s.fps)
        stage.SetFramesPerSecond(s.fps)
        stage.SetStartTimeCode(self.codes[0])
        stage.SetEndTimeCode(self.codes[-1])
        world = UsdGeom.Xform.Define(stage, "/World")
        stage.SetDefaultPrim(world.GetPrim())
        # the prims, made as specs in one change block (defining them one by one through the
        # Usd API costs time in the number of siblings)
        layer = stage.GetRootLayer()
        paths = []
        with self.Sdf.ChangeBlock():
            for node in s.nodes.values():
                path = self.prim_path(node)
                spec = self.Sdf.CreatePrimInLayer(layer, path)
                spec.specifier = self.Sdf.SpecifierDef
                spec.typeName = self.type_name(node)
                spec.customData = {"charliPath": node.path}
                paths.append(path)
        schemas = {"Xform": UsdGeom.Xform, "Mesh": UsdGeom.Mesh, "BasisCurves": UsdGeom.BasisCurves,
                   "Camera": UsdGeom.Camera, "SphereLight": self.UsdLux.SphereLight,
                   "DistantLight": self.UsdLux.DistantLight, "DomeLight": self.UsdLux.DomeLight}
        for node, path in zip(s.nodes.values(), paths):
            prim = stage.GetPrimAtPath(path)
            schema = schemas[str(prim.GetTypeName())](prim)
            self.transform(node, prim)
            if isinstance(schema, UsdGeom.Mesh):
                self.mesh(node, schema)
            elif isinstance(schema, UsdGeom.BasisCurves):
                self.curves(node, schema)
            elif isinstance(schema, UsdGeom.Camera):
                self.camera(node, schema)
            elif node.kind == "light":
                self.light(node, schema)
        return stage


def _units(light, UsdLux, distance: float) -> tuple[float, float]:
    """(UsdLux's value, Blender 3.x's watts) of a Charli light of intensity 1 (module docstring).

    Blender's watts are the glTF export's photometric units through its glTF importer's
    conversion (W = cd·4π/683, sun W/m² = lux/683), the one measured in Blender 3.4."""
    blender = LUX_PER_INTENSITY / LUMENS_PER_WATT  # W/m² of a sun lighting as Charli's intensity 1
    if isinstance(light, UsdLux.SphereLight):
        return 4.0 * math.pi * distance ** 2, 4.0 * math.pi * blender * distance ** 2
    if isinstance(light, UsdLux.DistantLight):
        return math.pi, blender
    return 1.0, 1.0  # a DomeLight: Blender 3.x makes no world of it (see the module docstring)


def _same_points(a, b) -> bool:
    if a is b:
        return True
    va, vb = np.asarray(a.vertices), np.asarray(b.vertices)
    return va.shape == vb.shape and bool(np.array_equal(va, vb))


def _same_faces(a, b) -> bool:
    if a is b:
        return True
    if a.face_count != b.face_count or len(a.lines) != len(b.lines):
        return False
    return a.lines == b.lines and (a.faces == b.faces)


def build(kernel, frames: range | None = None, aspect: float | None = None):
    """The in-memory `Usd.Stage` of a kernel's animation over `frames`."""
    aspect = aspect or DEFAULT_SIZE[0] / DEFAULT_SIZE[1]
    return _Writer(sample(kernel, frames), aspect).build()


def write(kernel, path, frames: range | None = None, aspect: float | None = None, **options) -> list[str]:
    """Write `path` (.usda, .usdc or .usd) atomically; returns [path]."""
    path = os.fspath(path)
    stage = build(kernel, frames, aspect)
    ext = os.path.splitext(path)[1]
    args = {"format": "usdc"} if ext.lower() == ".usd" else {}
    with atomic_path(path, suffix=ext) as tmp:  # usd-core writes the file itself; the suffix picks its format
        if not stage.GetRootLayer().Export(tmp, "written by Charli", args):
            raise CharliFileError("cannot write it", file=path)
    return [path]
