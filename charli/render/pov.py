"""The `pov` renderer: POV-Ray, when it is installed (Debian package `povray`).

    with POVRenderer(size=(640, 360)) as pov:
        pixels = pov.render(kernel.goto_frame(0))

Each frame is written as a POV-Ray scene and rendered by the `povray`
program (which parses the scene again every frame, as POV-Ray does): each
geometry once as a `mesh2` (surfaces) or a union of thin cylinders (lines,
as wide as the gl renderer's lines at the depth of the scene's middle), each
instance an `object` with its world matrix and its colour, opacity
(as transmission) and shininess (`phong`); the camera and lights
are those of the gl renderer (the scene's, or the default rig of `look.py`:
the key casting soft shadows through an area light, fill and rim without
shadows, the hemisphere's mean as ambient light), the background a
`background`. Shading is in linear light, as the gl renderer's: colours
(sRGB as written) are converted to linear (`charli.colour`), POV-Ray works in
gamma 1.0 and writes sRGB (`File_Gamma=sRGB`). The gl renderer's
shadow-catching ground has no counterpart here. POV-Ray is left-handed: the scene is mirrored in
Z on the way (a `scale <1, 1, -1>` around everything), so the picture is the
same. Anti-aliasing: POV-Ray's adaptive supersampling (+A0.1).

This renderer writes a scene only to draw it; the POV-Ray exporter
(`charli export -o scene.pov`) is a separate, fuller piece of work.
"""

from __future__ import annotations

import math
import os
import shutil
import subprocess
import tempfile

import numpy as np

from ..errors import CharliError
from .base import CAMERAS_AND_LIGHTS, DEFAULT_BACKGROUND, DEFAULT_SIZE, LINES, SURFACES, Renderer
from ..colour import srgb_to_linear, srgb_to_linear_rgb
from .camera import Camera, view_for
from .lights import scene_lights
from .look import DEFAULT, line_pixels
from .scene import FILL, LINE, GeometryCache, contrast, layout

TIMEOUT = 600


def povray_path() -> str | None:
    """The `povray` program's path, or None when it is not installed."""
    return shutil.which("povray")


def _v(p) -> str:
    return "<%s>" % ", ".join(f"{float(x):.9g}" for x in p)


class POVRenderer(Renderer):
    """Rendering through POV-Ray (`povray` on the PATH).

    size: (width, height); background: (r, g, b); camera: a `Camera` used when
    the scene has none; antialias: POV-Ray's +A threshold (None for none).
    """

    name = "pov"
    accepts = SURFACES | LINES | CAMERAS_AND_LIGHTS

    def __init__(self, size=DEFAULT_SIZE, background=DEFAULT_BACKGROUND, *, camera: Camera | None = None,
                 antialias: float | None = 0.1, **_ignored) -> None:
        super().__init__(size, background)
        self.program = povray_path()
        if self.program is None:
            raise CharliError("the pov renderer needs POV-Ray, and `povray` is not installed",
                              hint="apt-get install povray, or use --renderer gl")
        self.camera = camera
        self.antialias = antialias
        self._cache = GeometryCache()
        self.last_scene = ""

    def scene(self, realisation) -> str:
        """The POV-Ray scene of a realisation."""
        self.check_types(realisation)
        lay = layout(realisation.prims, realisation.attributes(), self._cache,
                     line_default=contrast(self.background), width_default=DEFAULT.linewidth)
        self._cache.prune()
        view = view_for(realisation, self.size, lay.batches, self.camera)
        w, h = self.size
        out = ["#version 3.7;",
               "global_settings { assumed_gamma 1.0 ambient_light rgb <1, 1, 1> max_trace_level 8 }",
               f"background {{ rgb {_v(srgb_to_linear_rgb(self.background))} }}"]
        # the camera, mirrored in Z with the scene
        f = np.array([1.0, 1.0, -1.0])
        eye, fwd, up, right = view.eye * f, view.forward * f, view.up * f, view.right * f
        half = math.tan(math.radians(min(max(view.camera.fov, 1e-3), 179.0)) / 2.0)
        out.append(f"camera {{ perspective location {_v(eye)} direction {_v(fwd)} "
                   f"up {_v(up * 2 * half)} right {_v(right * 2 * half * w / h)} }}")
        ambient = np.zeros(3)
        for light in scene_lights(realisation, view):
            c = _v(light.colour)
            shadow = "" if light.shadows else " shadowless"
            if light.kind == "ambient":
                ambient += light.colour
            elif light.kind == "hemisphere":
                ambient += (np.asarray(light.colour) + np.asarray(light.ground)) / 2.0
            elif light.kind == "point":
                out.append(f"light_source {{ {_v(np.asarray(light.position) * f)} color rgb {c}{shadow} }}")
            else:
                d = np.asarray(light.direction) * f
                far = view.eye * f - d * (view.far * 10 + 1.0)
                soft = ""
                if light.shadows:   # soft edges: an area light of about 0.4 degrees
                    u = np.cross(d, [0.0, 1.0, 0.0] if abs(d[1]) < 0.9 else [1.0, 0.0, 0.0])
                    u /= np.linalg.norm(u)
                    v = np.cross(d, u)
                    span = (view.far * 10 + 1.0) / 150.0
                    soft = f" area_light {_v(u * span)}, {_v(v * span)}, 5, 5 adaptive 1 jitter"
                out.append(f"light_source {{ {_v(far)} color rgb {c} parallel point_at {_v(far + d)}"
                           f"{soft}{shadow} }}")
        # lines as wide as the gl renderer draws them, at the depth of the middle of the scene
        depth = (view.near + view.far) / 2.0
        world_per_pixel = (2.0 * depth * half) / h
        world = realisation.world
        declared: dict[int, str] = {}
        body = []
        for b in lay.batches:
            gid = id(b.info.geometry)
            key = (gid, b.kind)
            name = declared.get(key)
            if name is None:
                name = declared[key] = f"G{len(declared)}"
                width = float(lay.widths[b.indices[0]]) if len(b.indices) else 0.0
                radius = max(line_pixels(width, self.size), 1.0) / 2.0 * world_per_pixel
                out.append(f"#declare {name} = " + self._shape(b, radius))
            for i in b.indices:
                m = world[i]
                r, g, bl = (float(x) for x in srgb_to_linear(lay.colours[i][:3]))
                a = float(lay.colours[i][3])
                s = float(lay.shininess[i])
                finish = f"ambient rgb {_v(ambient)} diffuse 1"
                if s >= 0 and b.kind == FILL:
                    finish += f" phong 0.5 phong_size {max(s, 1.0):.6g}"
                if b.kind != FILL:
                    finish = "ambient 1 diffuse 0"
                mat = ", ".join(f"{x:.9g}" for x in (*m[:3, 0], *m[:3, 1], *m[:3, 2], *m[:3, 3]))
                body.append(f"object {{ {name} matrix <{mat}> texture {{ pigment {{ rgbt <{r:.6g}, {g:.6g}, "
                            f"{bl:.6g}, {1 - a:.6g}> }} finish {{ {finish} }} }} }}")
        out.append("union {")
        out.extend(body)
        out.append("scale <1, 1, -1> }" if body else "sphere { 0, 0 } scale <1, 1, -1> }")
        return "\n".join(out) + "\n"

    @staticmethod
    def _shape(batch, radius: float) -> str:
        v = np.asarray(batch.info.geometry.vertices, dtype=np.float64)
        if batch.kind == FILL:
            t = batch.info.triangles
            if not len(t):
                return "sphere { 0, 0 }"
            verts = ", ".join(_v(p) for p in v)
            faces = ", ".join(f"<{a}, {b}, {c}>" for a, b, c in t.tolist())
            return (f"mesh2 {{ vertex_vectors {{ {len(v)}, {verts} }} "
                    f"face_indices {{ {len(t)}, {faces} }} }}")
        pairs = batch.info.segments if batch.kind == LINE else batch.info.edges
        parts = [f"cylinder {{ {_v(v[a])}, {_v(v[b])}, {radius:.6g} }}" for a, b in pairs.tolist()
                 if np.linalg.norm(v[a] - v[b]) > 0]
        return ("union { " + " ".join(parts) + " }") if parts else "sphere { 0, 0 }"

    def render(self, realisation) -> np.ndarray:
        from PIL import Image

        text = self.scene(realisation)
        self.last_scene = text
        w, h = self.size
        with tempfile.TemporaryDirectory(prefix="charli-pov-") as d:
            src, png = os.path.join(d, "scene.pov"), os.path.join(d, "frame.png")
            with open(src, "w", encoding="utf-8") as f:
                f.write(text)
            args = [self.program, f"+I{src}", f"+O{png}", f"+W{w}", f"+H{h}", "+FN8", "-D", "-V",
                    "-GA", "-P", "File_Gamma=sRGB"]
            if self.antialias is not None:
                args.append(f"+A{self.antialias:g}")
            try:
                done = subprocess.run(args, cwd=d, capture_output=True, text=True, timeout=TIMEOUT)
            except (OSError, subprocess.TimeoutExpired) as exc:
                raise CharliError(f"povray failed: {exc}") from None
            if done.returncode != 0 or not os.path.exists(png):
                tail = "\n".join((done.stderr or done.stdout).strip().splitlines()[-5:])
                raise CharliError(f"povray failed (exit {done.returncode}): {tail}")
            with Image.open(png) as im:
                return np.asarray(im.convert("RGB"), dtype=np.uint8).copy()
