"""The `mitsuba` renderer: a physically based path tracer (Mitsuba 3) for stills and short clips.

    with MitsubaRenderer(size=(640, 480), spp=64) as mts:
        pixels = mts.render(kernel.goto_frame(0))      # (480, 640, 3) uint8, sRGB

In: a realisation. Out: its picture, path traced at `spp` samples a pixel
(in passes, with a Rich progress bar when asked), tone-mapped as the gl
renderer's is (linear light clamped, written as sRGB, `charli.colour`).
Needs the optional extra `charli[pbr]` (`pip install mitsuba`); without it,
a CharliError says what to install.

The mapping (the same look as the gl renderer's, `look.py`):

- surfaces: each combination of geometry and look becomes one triangle mesh
  in world space (every instance's vertices transformed; flat normals, as the
  gl renderer draws), written as PLY for Mitsuba to load; colours (sRGB as
  written, converted to linear) as `diffuse`, or `roughplastic` where a
  `shininess` is set (Beckmann roughness sqrt(2 / (shininess + 2)), the
  Blinn–Phong lobe's match); `opacity` below 1 as a `mask`;
- lines and wireframe edges: thin square tubes, `linewidth` wide at the
  scene's middle depth (as the POV-Ray renderer draws them);
- the camera: the scene's or the default one (`camera=` holds one over an
  animation), as a `perspective` sensor with the same vertical field of view;
- lights: the gl renderer's (`lights.scene_lights`): directional lights as
  `directional` emitters, point lights as `point` emitters scaled by their
  squared distance to the scene's centre (Charli's point lights do not fall
  off; there they shine as the gl renderer's do), ambient light as a
  `constant` environment; the default rig's hemisphere ambient as an
  environment map from sky to ground colour — an environment light by
  default. Radiometric scales follow from a diffuse surface's radiance
  (albedo / pi times irradiance), so that a colour lit by a light reads as
  in the gl renderer. Charli has no spot light primitive, so none is mapped.
- the background: emitters are hidden from the camera and the picture is
  composited over the background colour by its alpha.

The ground that only catches shadows is the gl renderer's alone (a shadow
catcher needs a compositing pass Mitsuba does not have built in).

Variant: "scalar_rgb" (always works) unless `variant=` says otherwise or
`DRJIT_LIBLLVM_PATH` names an LLVM (16 or newer; Debian bookworm's 14 and 15
are too old for Dr.Jit 1.x) — then "llvm_ad_rgb", vectorised on every core.
"""

from __future__ import annotations

import math
import os
import tempfile

import numpy as np

from ..colour import linear_to_srgb, srgb_to_linear
from ..errors import CharliError
from .base import CAMERAS_AND_LIGHTS, DEFAULT_BACKGROUND, DEFAULT_SIZE, LINES, SURFACES, Renderer
from .camera import Camera, view_for
from .lights import scene_lights
from .look import DEFAULT, Look, line_pixels
from .scene import FILL, LINE, GeometryCache, contrast, layout, sphere_bounds

DEFAULT_SPP = 64
MAX_DEPTH = 6               # light bounces traced
PASSES = 16                 # a render is done in at most this many passes (the progress bar's steps)


def mitsuba_module(variant: str | None = None):
    """Mitsuba with its variant set, or a CharliError saying how to install it."""
    try:
        import mitsuba as mi
    except ImportError as exc:
        raise CharliError(f"the mitsuba renderer needs Mitsuba 3 ({exc})",
                          hint="pip install 'charli[pbr]' (or pip install mitsuba), or use --renderer gl") from None
    if variant is None:
        variant = "llvm_ad_rgb" if os.environ.get("DRJIT_LIBLLVM_PATH") else "scalar_rgb"
    try:
        mi.set_variant(variant)
    except (ImportError, AttributeError, ValueError) as exc:
        raise CharliError(f"Mitsuba has no variant {variant!r} here ({exc})",
                          hint=f"choose one of {', '.join(mi.variants())}") from None
    return mi


def roughness(shininess: float) -> float:
    """The Beckmann roughness matching a Blinn–Phong exponent: sqrt(2 / (s + 2))."""
    return float(min(max(math.sqrt(2.0 / (max(shininess, 0.0) + 2.0)), 0.01), 1.0))


def _tubes(v: np.ndarray, pairs: np.ndarray, radius: float) -> tuple[np.ndarray, np.ndarray]:
    """Square tubes of half-width `radius` around segments: (vertices, triangles)."""
    a, b = v[pairs[:, 0]], v[pairs[:, 1]]
    d = b - a
    length = np.linalg.norm(d, axis=1)
    keep = length > 0
    a, b, d, length = a[keep], b[keep], d[keep], length[keep]
    if not len(a):
        return np.zeros((0, 3)), np.zeros((0, 3), dtype=np.int64)
    t = d / length[:, None]
    helper = np.where(np.abs(t[:, 1:2]) < 0.9, [[0.0, 1.0, 0.0]], [[1.0, 0.0, 0.0]])
    u = np.cross(t, helper)
    u /= np.linalg.norm(u, axis=1)[:, None]
    w = np.cross(t, u)
    ring = np.stack([u + w, u - w, -u - w, -u + w], axis=1) * radius          # (S, 4, 3)
    verts = np.concatenate([a[:, None] + ring - t[:, None] * radius, b[:, None] + ring + t[:, None] * radius], axis=1)
    quads = [(0, 1, 5, 4), (1, 2, 6, 5), (2, 3, 7, 6), (3, 0, 4, 7), (0, 3, 2, 1), (4, 5, 6, 7)]
    tri = np.array([(q[0], q[1], q[2]) for q in quads] + [(q[0], q[2], q[3]) for q in quads])
    base = (np.arange(len(a)) * 8)[:, None, None]
    return verts.reshape(-1, 3), (tri[None] + base).reshape(-1, 3)


class MitsubaRenderer(Renderer):
    """Path tracing through Mitsuba 3.

    size: (width, height); background: (r, g, b) (sRGB); camera: a `Camera`
    used when the scene has none; spp: samples per pixel; variant: Mitsuba's
    (see the module's documentation); look: a `look.Look` (its line width);
    progress: a Rich progress bar over the passes (True, False, or None for
    when standard error is a terminal); seed: of the first pass.
    """

    name = "mitsuba"
    accepts = SURFACES | LINES | CAMERAS_AND_LIGHTS

    def __init__(self, size=DEFAULT_SIZE, background=DEFAULT_BACKGROUND, *, camera: Camera | None = None,
                 spp: int = DEFAULT_SPP, variant: str | None = None, look: Look = DEFAULT,
                 progress: bool | None = False, seed: int = 0, **_ignored) -> None:
        super().__init__(size, background)
        if int(spp) < 1:
            raise CharliError(f"samples per pixel are at least 1, not {spp}")
        self.mi = mitsuba_module(variant)
        self.camera = camera
        self.spp = int(spp)
        self.look = look
        self.progress = progress
        self.seed = int(seed)
        self._cache = GeometryCache()
        self._scratch = tempfile.TemporaryDirectory(prefix="charli-mitsuba-")
        self.stats: dict[str, int] = {}

    def close(self) -> None:
        if self._scratch is not None:
            self._scratch.cleanup()
            self._scratch = None

    # ---------------------------------------------------------------- the scene
    def scene_dict(self, realisation) -> dict:
        """Mitsuba's scene description of a realisation (its meshes written as PLY files)."""
        import trimesh

        mi = self.mi
        if self._scratch is None:
            raise CharliError("this mitsuba renderer is closed")
        self.check_types(realisation)
        lay = layout(realisation.prims, realisation.attributes(), self._cache,
                     line_default=contrast(self.background), width_default=self.look.linewidth)
        self._cache.prune()
        view = view_for(realisation, self.size, lay.batches, self.camera)
        w, h = self.size
        scene: dict = {"type": "scene",
                       "integrator": {"type": "path", "max_depth": MAX_DEPTH, "hide_emitters": True},
                       "sensor": {"type": "perspective", "fov": float(view.camera.fov), "fov_axis": "y",
                                  "near_clip": float(view.near), "far_clip": float(view.far),
                                  "to_world": mi.ScalarTransform4f().look_at(
                                      origin=view.eye.tolist(), target=(view.eye + view.forward).tolist(),
                                      up=view.up.tolist()),
                                  "film": {"type": "hdrfilm", "width": w, "height": h, "pixel_format": "rgba",
                                           "rfilter": {"type": "gaussian"}},
                                  "sampler": {"type": "multijitter", "sample_count": self.spp}}}
        # lines as wide as the gl renderer's, at the depth of the middle of the scene
        depth = (view.near + view.far) / 2.0
        half = math.tan(math.radians(min(max(view.camera.fov, 1e-3), 179.0)) / 2.0)
        world_per_pixel = 2.0 * depth * half / h
        world = realisation.world
        groups: dict[tuple, list] = {}
        for b in lay.batches:
            for i in b.indices:
                r, g, bl, a = (float(x) for x in lay.colours[i])
                s = float(lay.shininess[i]) if b.kind == FILL else -1.0
                width = float(lay.widths[i]) if b.kind != FILL else 0.0
                groups.setdefault((id(b.info.geometry), b.kind, (r, g, bl), a, s, width), [b, []])[1].append(i)
        meshes = 0
        for n, ((_, kind, rgb, opacity, shine, width), (b, idx)) in enumerate(groups.items()):
            v = np.asarray(b.info.geometry.vertices, dtype=np.float64)
            if kind == FILL:
                verts, tris = v, b.info.triangles
            else:
                pairs = b.info.segments if kind == LINE else b.info.edges
                radius = max(line_pixels(width, self.size), 0.5) / 2.0 * world_per_pixel
                verts, tris = _tubes(v, np.asarray(pairs).reshape(-1, 2), radius)
            if not len(tris):
                continue
            m = world[np.asarray(idx)]                                         # (K, 4, 4)
            placed = np.einsum("kij,vj->kvi", m[:, :3, :3], verts) + m[:, None, :3, 3]
            faces = (np.asarray(tris)[None] + (np.arange(len(idx)) * len(verts))[:, None, None]).reshape(-1, 3)
            path = os.path.join(self._scratch.name, f"mesh{n}.ply")
            trimesh.Trimesh(placed.reshape(-1, 3), faces, process=False).export(path)
            linear = [float(c) for c in srgb_to_linear(rgb)]
            bsdf = ({"type": "roughplastic", "diffuse_reflectance": {"type": "rgb", "value": linear},
                     "alpha": roughness(shine)} if shine >= 0 else
                    {"type": "diffuse", "reflectance": {"type": "rgb", "value": linear}})
            if opacity < 1.0:
                bsdf = {"type": "mask", "opacity": {"type": "rgb", "value": [opacity] * 3}, "material": bsdf}
            scene[f"mesh{n}"] = {"type": "ply", "filename": path, "face_normals": True, "bsdf": bsdf}
            meshes += 1
        lo, hi = realisation_box(lay.batches, world)
        centre = (lo + hi) / 2.0 if lo is not None else np.zeros(3)
        # each path samples one emitter: weighted by how much light each gives, the weak ones
        # (fill, rim, ambient) cost fewer of the samples
        for n, light in enumerate(scene_lights(realisation, view)):
            c = np.asarray(light.colour, dtype=np.float64)
            weight = max(float(c.mean()), 1e-3)
            if light.kind == "dir":
                scene[f"light{n}"] = {"type": "directional", "direction": list(light.direction),
                                      "irradiance": {"type": "rgb", "value": (c * math.pi).tolist()},
                                      "sampling_weight": weight}
            elif light.kind == "point":
                d2 = float(np.sum((np.asarray(light.position) - centre) ** 2)) or 1.0
                scene[f"light{n}"] = {"type": "point", "position": list(light.position),
                                      "intensity": {"type": "rgb", "value": (c * math.pi * d2).tolist()},
                                      "sampling_weight": weight}
            elif light.kind == "ambient":
                scene[f"light{n}"] = {"type": "constant", "radiance": {"type": "rgb", "value": c.tolist()},
                                      "sampling_weight": weight}
            elif light.kind == "hemisphere":
                scene[f"light{n}"] = {"type": "envmap", "bitmap": self._hemisphere(c, light.ground),
                                      "sampling_weight": max(float((c + np.asarray(light.ground)).mean()) / 2, 1e-3)}
        self.stats = {"meshes": meshes, "instances": int(sum(len(b.indices) for b in lay.batches))}
        return scene

    def _hemisphere(self, sky, ground):
        """A latitude-longitude environment from `sky` overhead to `ground` underfoot (linear)."""
        rows, cols = 32, 8
        up = np.cos(np.linspace(0.0, math.pi, rows) + math.pi / rows / 2)[:, None, None]   # +1 at the top row
        colour = np.asarray(ground)[None, None] + (np.asarray(sky) - np.asarray(ground))[None, None] * (0.5 + 0.5 * up)
        return self.mi.Bitmap(np.ascontiguousarray(np.broadcast_to(colour, (rows, cols, 3)), dtype=np.float32))

    # ---------------------------------------------------------------- render
    def render(self, realisation) -> np.ndarray:
        """The picture: path traced in passes (averaged), composited over the background, as sRGB."""
        mi = self.mi
        try:
            scene = mi.load_dict(self.scene_dict(realisation))
        except RuntimeError as exc:
            raise CharliError(f"Mitsuba could not load the scene: {exc}") from None
        passes = min(PASSES, self.spp)
        counts = [self.spp // passes + (1 if i < self.spp % passes else 0) for i in range(passes)]
        from .loop import progress_bar

        bar = progress_bar(self.progress, self.spp, "mitsuba", "samples a pixel")
        total = None
        try:
            for i, n in enumerate(counts):
                img = np.asarray(mi.render(scene, spp=n, seed=self.seed * PASSES + i), dtype=np.float64)
                total = img * n if total is None else total + img * n
                if bar is not None:
                    bar.advance(bar.task, n)
        finally:
            if bar is not None:
                bar.stop()
        img = total / self.spp
        rgb, alpha = img[..., :3], np.clip(img[..., 3:4], 0.0, 1.0)
        background = srgb_to_linear(np.asarray(self.background))
        linear = rgb + (1.0 - alpha) * background          # (premultiplied by the film)
        out = linear_to_srgb(np.clip(linear, 0.0, 1.0))
        return np.ascontiguousarray(np.round(out * 255.0), dtype=np.uint8)


def realisation_box(batches, world):
    """(lo, hi) of the scene's instances' bounding spheres, or (None, None)."""
    got = sphere_bounds(batches, world)
    return got if got is not None else (None, None)
