"""POV-Ray export: one scene file (`.pov`, POV-Ray 3.7) per frame.

**Files.** As OBJ: one frame is written to the path given, several to
`scene_0000.pov`, `scene_0001.pov`, ... by the kernel's frame number (at
least four digits). `povray +Iscene_0012.pov +Oscene_0012.png +W1280 +H720`
renders one.

**Coordinates.** POV-Ray is left-handed with y up; Charli is right-handed
with y up. Every point is mirrored in z: a primitive's geometry is declared
once per file in its local coordinates (`#declare Charli_N = mesh2 {...}`)
and placed with `matrix <...>` = F·M, its world matrix M after the mirror
F = diag(1, 1, −1) (POV's `matrix` takes row vectors: the transposed 3x3
part, then the translation). The camera is placed in the mirrored world as
well — `location` F·eye, `direction` F·(its −Z) with the length that gives
Charli's vertical fov, `up` F·(its +Y), `right` F·(its +X) times the aspect
ratio — so the picture is the one Charli's camera sees, not its mirror
image. (POV-Ray's mesh triangles have no back face, so the mirror does not
turn any surface inside out.)

**Looks.** `pigment { color rgbt <r, g, b, 1 − opacity> }` with the gl
renderer's default colours; `finish { ambient 1 diffuse 1 }` so that
POV-Ray's `ambient_light` is the scene's ambient light, plus `specular 0.5
roughness 1/s` (POV-Ray's Blinn highlight, exponent 1/roughness, Charli's
strength) when shininess is set. Lines and polylines, and wireframe
surfaces' edges, are cylinders 1.5 pixels wide at the distance of the
centre of the scene's box from the camera (as the gl renderer draws lines
one pixel wide, antialiased; 1.5 so that every line covers pixel centres),
with `emission 1 diffuse 0` (unshaded) and no shadow.
`texture` is left out.

**Colour** (DESIGN.md §8, `charli.colour`): every colour is written in linear
light (the script's are sRGB) and the scene says `assumed_gamma 1.0`, so
POV-Ray shades in linear light as `charli render` does; render it with
`File_Gamma=sRGB` (POV-Ray 3.7's default for PNG output) for a picture in
sRGB, as `charli render` writes it. The camera's vectors are made exactly
orthonormal and written with every digit, so POV-Ray finds them
perpendicular.

**Camera and lights.** The scene's first camera, else the render loop's
default camera. `pointlight` → `light_source` (POV-Ray's point lights do not
fade, like Charli's), `dirlight` → a `parallel` light coming from far along
the direction it shines from, `ambient` → `global_settings { ambient_light }`
(summed); the light's colour attribute times its intensity. Without lights,
the gl renderer's default rig. The background is white unless `background`
is given.
"""

from __future__ import annotations

import math
import os

import numpy as np

from ..colour import srgb_to_linear
from ..fileio import write_atomic
from .sampling import (realise, DEFAULT_SIZE, camera_for, edges, exact, fmt, frame_name, held_camera,
                       look, pixel_size, scene_lights, scene_size, walk, world_bounds)

MIRROR = np.diag([1.0, 1.0, -1.0, 1.0])
LINE_PIXELS = 1.5  # the width of lines, in pixels at the centre of the scene (1.5: every line covers a pixel centre)
SPECULAR = 0.5


def _v(p) -> str:
    x, y, z = (float(c) for c in p)
    return f"<{fmt(x)}, {fmt(y)}, {fmt(z)}>"


def _pov_point(p) -> str:
    """A Charli point in POV-Ray's (mirrored) coordinates."""
    x, y, z = (float(c) for c in p[:3])
    return _v((x, y, -z))


def pov_matrix(m) -> str:
    """`matrix <...>` for a Charli world matrix: F·M in POV-Ray's row-vector order."""
    n = MIRROR @ np.asarray(m, dtype=np.float64)
    vals = [n[0, 0], n[1, 0], n[2, 0], n[0, 1], n[1, 1], n[2, 1], n[0, 2], n[1, 2], n[2, 2],
            n[0, 3], n[1, 3], n[2, 3]]
    return "matrix <" + ", ".join(fmt(x) for x in vals) + ">"


def _mesh2(g) -> str | None:
    v = np.asarray(g.vertices, dtype=np.float64).reshape(-1, 3)
    tris = np.asarray(g.triangles, dtype=np.int64).reshape(-1, 3)
    if len(tris):
        a, b, c = v[tris[:, 0]], v[tris[:, 1]], v[tris[:, 2]]
        area = np.linalg.norm(np.cross(b - a, c - a), axis=1)
        scale = max(float(np.abs(v).max()), 1e-300)
        tris = tris[area > 1e-12 * scale * scale]
    if not len(tris):
        return None
    verts = ",\n    ".join(_v(p) for p in v.tolist())
    faces = ",\n    ".join(f"<{a}, {b}, {c}>" for a, b, c in tris.tolist())
    return (f"mesh2 {{\n  vertex_vectors {{ {len(v)},\n    {verts}\n  }}\n"
            f"  face_indices {{ {len(tris)},\n    {faces}\n  }}\n}}")


def _texture(lk, line: bool) -> str:
    r, g, b = lk.linear
    pigment = f"pigment {{ color rgbt <{fmt(r)}, {fmt(g)}, {fmt(b)}, {fmt(1.0 - lk.opacity)}> }}"
    if line:
        finish = "finish { emission 1 ambient 0 diffuse 0 }"
    elif lk.shininess is not None:
        finish = (f"finish {{ ambient 1 diffuse 1 specular {fmt(SPECULAR)} "
                  f"roughness {fmt(1.0 / max(lk.shininess, 1.0))} }}")
    else:
        finish = "finish { ambient 1 diffuse 1 }"
    return f"texture {{ {pigment} {finish} }}"


def _orthonormal(right, up, back) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The camera's axes made exactly orthonormal (Gram–Schmidt from its back and up axes)."""
    b = np.asarray(back, dtype=np.float64)
    b = b / np.linalg.norm(b)
    u = np.asarray(up, dtype=np.float64) - b * float(np.dot(up, b))
    u = u / np.linalg.norm(u)
    r = np.cross(u, b)
    if float(np.dot(r, right)) < 0:  # (a mirrored camera keeps its handedness)
        r = -r
    return r, u, b


def _ve(p) -> str:
    x, y, z = (float(c) for c in p)
    return f"<{exact(x)}, {exact(y)}, {exact(z)}>"


def _camera(cam, size) -> str:
    w, h = size
    right, up, back = _orthonormal(*cam.basis())
    forward = -back
    d = 0.5 / math.tan(math.radians(min(max(float(cam.fov), 1e-3), 179.0)) / 2.0)
    f = MIRROR[:3, :3]
    # every digit: POV-Ray warns of camera vectors that are not perpendicular at 9 significant digits
    return ("camera {\n  perspective\n"
            f"  location {_ve(f @ cam.eye)}\n"
            f"  direction {_ve(f @ forward * d)}\n"
            f"  up {_ve(f @ up)}\n"
            f"  right {_ve(f @ right * (w / h))}\n}}")


def frame_text(realisation, camera, size=DEFAULT_SIZE, background=(1.0, 1.0, 1.0), title: str = "",
               size_hint: float | None = None) -> str:
    """The POV-Ray scene of one realisation."""
    out = [f"// {title}".rstrip(), "// written by Charli (POV-Ray 3.7): colours in linear light (assumed_gamma 1.0); "
           "render with File_Gamma=sRGB for the sRGB picture charli render writes", "#version 3.7;"]
    lights = scene_lights(realisation, camera)
    ambient = np.zeros(3)
    for light in lights:
        if light.kind == "ambient":
            ambient += np.asarray(light.colour, dtype=np.float64)
    out.append(f"global_settings {{ assumed_gamma 1.0 ambient_light rgb {_v(ambient)} }}")
    out.append(f"background {{ color rgb {_v(srgb_to_linear(np.asarray(background, dtype=np.float64)))} }}")
    out.append(_camera(camera, size))
    bounds = world_bounds(realisation)
    size_ = size_hint if size_hint is not None else scene_size(realisation)
    centre = (bounds[0] + bounds[1]) / 2 if bounds is not None else np.zeros(3)
    for light in lights:
        c = _v(np.asarray(light.colour, dtype=np.float64))
        if light.kind == "point":
            out.append(f"light_source {{ {_pov_point(light.position)} color rgb {c} }}")
        elif light.kind == "dir":
            d = np.asarray(light.direction, dtype=np.float64)
            far = centre - d * size_ * 10.0
            out.append(f"light_source {{ {_pov_point(far)} color rgb {c} parallel point_at "
                       f"{_pov_point(centre)} }}")
    declared: dict[int, str | None] = {}
    radius = LINE_PIXELS / 2 * pixel_size(camera, size, centre)
    for e in walk(realisation):
        rec = e.record
        if rec is None or e.kind in ("camera", "light"):
            continue
        g = rec.geometry
        if g is None or not len(g.vertices):
            continue
        world = np.asarray(realisation.world[e.index], dtype=np.float64)
        lk = look(e.attrs, e.kind)
        if e.kind == "line" or lk.wireframe:
            v = np.asarray(g.vertices, dtype=np.float64).reshape(-1, 3) @ world[:3, :3].T + world[:3, 3]
            if e.kind == "line":
                pairs = [(a, b) for line in g.lines for a, b in zip(line[:-1], line[1:])]
            else:
                pairs = [tuple(x) for x in edges(g).tolist()]
            parts = [f"  cylinder {{ {_pov_point(v[a])}, {_pov_point(v[b])}, {fmt(radius)} }}"
                     for a, b in pairs if np.linalg.norm(v[a] - v[b]) > radius * 1e-6]
            if not parts:
                continue
            body = "\n".join(parts)
            if len(parts) > 1:
                out.append(f"// {e.path}\nunion {{\n{body}\n  {_texture(lk, True)}\n  no_shadow\n}}")
            else:
                out.append(f"// {e.path}\nobject {{\n{body}\n  {_texture(lk, True)}\n  no_shadow\n}}")
            continue
        if abs(np.linalg.det(world[:3, :3])) < 1e-300:
            continue  # flattened to nothing: POV-Ray refuses singular matrices
        name = declared.get(id(g), "")
        if name == "":
            text = _mesh2(g)
            name = declared[id(g)] = None if text is None else f"Charli_{len(declared) + 1}"
            if text is not None:
                out.append(f"#declare {name} = {text}")
        if name is None:
            continue
        out.append(f"// {e.path}\nobject {{ {name} {pov_matrix(world)} {_texture(lk, False)} }}")
    return "\n".join(out) + "\n"


def write(kernel, path, frames: range, size=DEFAULT_SIZE, background=(1.0, 1.0, 1.0), **options) -> list[str]:
    """Write one POV-Ray scene per frame; returns the files written."""
    path = os.fspath(path)
    size = tuple(int(x) for x in size)
    several = len(frames) > 1
    width = max(4, len(str(max(abs(frames[0]), abs(frames[-1])))))
    default = held_camera(kernel, frames, size)
    written = []
    measured = None
    for f in frames:
        r = realise(kernel, f)
        if measured is None:
            measured = scene_size(r)
        cam = camera_for(r, default, size)
        text = frame_text(r, cam, size, background, f"frame {f} (time {fmt(f / kernel.fps)} s)", measured)
        out = frame_name(path, f, several, width)
        write_atomic(out, text)
        written.append(out)
    return written
