"""RenderMan RIB export: every frame in one file, the realisation written as the RI stream it mirrors.

Each frame is a `FrameBegin n` … `FrameEnd` block (n the kernel's frame
number) with its `Display` (`scene.0012.tif`), `Format`, `Projection` and
camera transform, then `WorldBegin` … `WorldEnd` with the lights and the
realisation's records in order: `push`/`pop` → `AttributeBegin`/
`AttributeEnd`, a transform → `ConcatTransform`, `colour` → `Color`,
`opacity` → `Opacity`, `shininess` s → `Surface "plastic" "Ks" [0.5]
"roughness" [1/s]` (no shininess: `Surface "matte"`), surfaces →
`PointsPolygons` (their polygons as they are), lines and polylines →
`Curves "linear"` with a `constantwidth` of one pixel at the distance of the
centre of the scene's box from the camera (divided by the primitive's scale,
since RenderMan widths are in object space), surfaces with `wireframe` → `Curves` of their edges. A geometry drawn
more than once in a frame is defined once (`ObjectBegin`/`ObjectEnd`) and
drawn with `ObjectInstance`. `texture` is left out (a comment says so).
Blobs are polygonised together into one blended mesh, as the renderers draw
them; that mesh stands in world space, so it is placed with
`TransformBegin` `CoordSysTransform "world"` `ConcatTransform` … `TransformEnd`.

**Colour.** RenderMan's colours are linear: every `Color` and light colour is
the script's sRGB colour in linear light (`charli.colour`); lines and
polylines are drawn with `Surface "constant"` (unshaded, as Charli's
renderers draw them).

**Conventions.** RenderMan multiplies row vectors (p' = p·M), so each matrix
is written transposed: `ConcatTransform` takes Charli's column-vector
matrix M as Mᵀ in row-major order (the translation in the last row), and as
in Charli a transform given later applies to the objects first. RenderMan's
camera space is left-handed (x right, y up, z forward, into the picture),
Charli's right-handed looking down −Z: the camera transform is
`Scale 1 1 -1` followed by `ConcatTransform` of the inverse of the camera's
world matrix (its scale removed), so the world stays right-handed and Charli's
coordinates are used unchanged; RenderMan's default `Orientation "outside"`
follows the handedness of the current transform, so faces keep their sides.
`Projection "perspective" "fov"` is the angle of the picture's shorter side:
Charli's vertical fov for a landscape picture, converted for a portrait one.

**Camera and lights.** The scene's first camera; without one, the render
loop's default camera framing the whole run. Lights are declared in world
space right after `WorldBegin`: `pointlight` → `"pointlight"` (whose light
falls off with the square of the distance while Charli's does not, so its
intensity is multiplied by the squared distance from the light to the centre
of the scene's box), `dirlight` → `"distantlight"` (from the light's position
along its local −Z), `ambient` → `"ambientlight"`; `lightcolor` is the light's
colour attribute. A scene without lights gets the gl renderer's default rig
(two distant lights placed for the camera and an ambient light).
"""

from __future__ import annotations

import os

import numpy as np

from ..fileio import write_atomic
from ..colour import srgb_to_linear
from .sampling import (realise, DEFAULT_LINE, DEFAULT_SIZE, DEFAULT_SURFACE, camera_for, edges, fmt, held_camera,
                       pixel_size, scale_factor, scene_lights, world_bounds)

LINE_PIXELS = 1.0  # the width of lines, in pixels at the centre of the scene
SPECULAR = 0.5


def _nums(values) -> str:
    return "[" + " ".join(fmt(x) for x in values) + "]"


def _matrix(m) -> str:
    """A column-vector 4x4 matrix as RenderMan's row-vector one: Mᵀ, row-major."""
    return _nums(np.asarray(m, dtype=np.float64).T.reshape(-1))


def _polygons(g) -> str:
    faces = g.faces
    counts = _nums(len(f) for f in faces)
    verts = _nums(i for f in faces for i in f)
    return f'PointsPolygons {counts} {verts} "P" {_nums(np.asarray(g.vertices, dtype=np.float64).reshape(-1))}'


def _curves(v: np.ndarray, polylines, width: float) -> str | None:
    polylines = [p for p in polylines if len(p) >= 2]
    if not polylines:
        return None
    counts = _nums(len(p) for p in polylines)
    pts = np.asarray(v, dtype=np.float64).reshape(-1, 3)[[i for p in polylines for i in p]]
    return (f'Curves "linear" {counts} "nonperiodic" "P" {_nums(pts.reshape(-1))} '
            f'"constantwidth" [{fmt(width)}]')


def _surface(shininess) -> str:
    if shininess is None:
        return 'Surface "matte"'
    return f'Surface "plastic" "Ks" [{fmt(SPECULAR)}] "roughness" [{fmt(1.0 / max(float(shininess), 1.0))}]'


def frame_text(realisation, frame: int, camera, size=DEFAULT_SIZE, display: str = "charli.tif",
               check: bool = False) -> str:
    """One frame's `FrameBegin` … `FrameEnd` block.

    check: follow the current matrix, and place a primitive whose world matrix is not the one its
    place in the stream gives (a blended blob mesh, in world space) by `CoordSysTransform "world"`."""
    w, h = size
    out = [f"FrameBegin {frame}", f'  Display "{display}" "file" "rgba"', f"  Format {w} {h} 1"]
    vfov = float(camera.fov)
    if w >= h:
        fov = vfov
    else:
        fov = float(np.degrees(2 * np.arctan(np.tan(np.radians(vfov) / 2) * w / h)))
    out.append(f'  Projection "perspective" "fov" [{fmt(fov)}]')
    right, up, back = camera.basis()
    cam = np.eye(4)
    cam[:3, 0], cam[:3, 1], cam[:3, 2], cam[:3, 3] = right, up, back, camera.eye
    out += ["  Scale 1 1 -1", f"  ConcatTransform {_matrix(np.linalg.inv(cam))}", "  WorldBegin"]
    ind = "    "
    # lights, in world space
    bounds = world_bounds(realisation)
    centre = (bounds[0] + bounds[1]) / 2 if bounds is not None else np.zeros(3)
    for n, light in enumerate(scene_lights(realisation, camera), start=1):
        c = _nums(np.asarray(light.colour, dtype=np.float64))
        if light.kind == "point":
            d2 = float(np.sum((np.asarray(light.position) - centre) ** 2))
            out.append(f'{ind}LightSource "pointlight" {n} "from" {_nums(light.position)} '
                       f'"intensity" [{fmt(max(d2, 1e-6))}] "lightcolor" {c}')
        elif light.kind == "dir":
            p = np.asarray(light.position)
            out.append(f'{ind}LightSource "distantlight" {n} "from" {_nums(p)} '
                       f'"to" {_nums(p + np.asarray(light.direction))} "intensity" [1] "lightcolor" {c}')
        else:
            out.append(f'{ind}LightSource "ambientlight" {n} "intensity" [1] "lightcolor" {c}')
    out += [f"{ind}Color {_nums(srgb_to_linear(DEFAULT_SURFACE))}", f"{ind}Opacity [1 1 1]", f"{ind}{_surface(None)}"]
    # geometry drawn more than once: objects
    attrs = realisation.attributes()
    uses: dict[int, int] = {}
    for i, rec in enumerate(realisation.prims):
        if rec.role == "surface" and rec.geometry is not None and not attrs[i].get("wireframe", False):
            uses[id(rec.geometry)] = uses.get(id(rec.geometry), 0) + 1
    objects: dict[int, int] = {}
    for rec in realisation.prims:
        g = rec.geometry
        if g is not None and uses.get(id(g), 0) > 1 and id(g) not in objects and g.face_count:
            objects[id(g)] = len(objects) + 1
            out += [f"{ind}ObjectBegin {objects[id(g)]}", f"{ind}  {_polygons(g)}", f"{ind}ObjectEnd"]
    width = LINE_PIXELS * pixel_size(camera, size, centre)
    depth = 2
    pi = 0
    ctm = np.eye(4)
    ctms: list[np.ndarray] = []
    for rec in realisation.records:
        k = rec.kind
        pad = "  " * depth
        if k == "push":
            out.append(pad + "AttributeBegin")
            depth += 1
            if check:
                ctms.append(ctm)
        elif k == "pop":
            depth -= 1
            out.append("  " * depth + "AttributeEnd")
            if check:
                ctm = ctms.pop()
        elif k == "transform":
            out.append(f"{pad}ConcatTransform {_matrix(rec.matrix)}")
            if check:
                ctm = ctm @ rec.matrix
        elif k == "attribute":
            key = rec.key
            if key == "colour":
                out.append(f"{pad}Color {_nums(srgb_to_linear(np.asarray(rec.value, dtype=np.float64)))}")
            elif key == "opacity":
                a = fmt(rec.value)
                out.append(f"{pad}Opacity [{a} {a} {a}]")
            elif key == "shininess":
                out.append(pad + _surface(rec.value))
            else:
                out.append(f"{pad}# {rec.text()}: not carried to RenderMan")
        elif k == "primitive":
            a = attrs[pi]
            g = rec.geometry
            world = realisation.world[pi]
            pi += 1
            if rec.role in ("camera", "light") or g is None or not len(g.vertices):
                out.append(f"{pad}# {rec.text()}")
                continue
            if check and not np.allclose(ctm, world, rtol=1e-9, atol=1e-9):
                out += [pad + "TransformBegin", f'{pad}  CoordSysTransform "world"',
                        f"{pad}  ConcatTransform {_matrix(world)}"]
                out += _primitive(rec, g, a, world, width, objects, pad + "  ")
                out.append(pad + "TransformEnd")
                continue
            out += _primitive(rec, g, a, world, width, objects, pad)
    out += ["  WorldEnd", "FrameEnd"]
    return "\n".join(out) + "\n"


def _primitive(rec, g, a, world, width: float, objects: dict, pad: str) -> list[str]:
    """The requests that draw one surface or line primitive."""
    wire = rec.role == "surface" and a.get("wireframe", False)
    if rec.role == "line" or wire:
        sf = scale_factor(world)
        lines = g.lines if rec.role == "line" else [tuple(e) for e in edges(g).tolist()]
        text = _curves(g.vertices, lines, width / sf if sf > 0 else width)
        if text is None:
            return []
        # lines are drawn unshaded, as Charli's renderers draw them: a constant surface
        colour = [] if "colour" in a else [f"{pad}  Color {_nums(srgb_to_linear(DEFAULT_LINE))}"]
        return [pad + "AttributeBegin", *colour, f'{pad}  Surface "constant"', f"{pad}  {text}", pad + "AttributeEnd"]
    if not g.face_count:
        return []
    if id(g) in objects:
        return [f"{pad}ObjectInstance {objects[id(g)]}"]
    return [pad + _polygons(g)]


def write(kernel, path, frames: range, size=DEFAULT_SIZE, **options) -> list[str]:
    """Write every frame into one RIB file; returns [path]."""
    path = os.fspath(path)
    size = tuple(int(x) for x in size)
    default = held_camera(kernel, frames, size)
    stem = os.path.splitext(os.path.basename(path))[0]
    width = max(4, len(str(max(abs(frames[0]), abs(frames[-1])))))
    parts = ["##RenderMan RIB", f"# written by Charli: frames {frames[0]} to {frames[-1]} at {fmt(kernel.fps)} "
             "frames per second", "version 3.04"]
    for f in frames:
        r = realise(kernel, f)
        cam = camera_for(r, default, size)
        parts.append(frame_text(r, f, cam, size, f"{stem}.{f:0{width}d}.tif",
                                check=r is not kernel.realisation).rstrip("\n"))
    write_atomic(path, "\n".join(parts) + "\n")
    return [path]
