"""Wavefront OBJ export with MTL materials: one OBJ and one MTL file per frame.

**Files.** One frame (a static scene, or a one-frame `--frames N`) is written
to the path given, `scene.obj` with `scene.mtl`. Several frames are written
one pair per frame, named by the kernel's frame number with at least four
digits: `scene_0000.obj`/`scene_0000.mtl`, `scene_0001.obj`, ... (so frame
numbers of a `--frames 10:20` selection stay the kernel's, and a viewer or
Blender's OBJ-sequence importers read them in order). Each file is written
atomically.

**Contents.** Vertices in world space (each primitive's vertices times its
world matrix, 9 significant digits), faces as written (polygons kept, 1-based
indices), lines and polylines as `l` elements. Each primitive is an object
and a group (`o` and `g`) named by its instance path and its own step,
`body/upper_body/arm_2/lower_arm/cube_2` (OBJ reads `#` as a comment, so
`#n` becomes `_n`). A primitive whose world matrix mirrors (negative
determinant) has its faces reversed, so that they still face out. Cameras
and lights have no OBJ form: they are listed in comments.

**Materials** (`usemtl`, one per distinct look in the frame): `Kd` = colour
(the gl renderer's defaults), `d` = opacity, `Ns` = shininess with `Ks` 0.5
(Charli's highlight strength) when shininess is set, else `Ks` 0, `Ka` 0,
`illum 2`.
"""

from __future__ import annotations

import os

import numpy as np

from ..fileio import write_atomic
from .sampling import realise, fmt, frame_name, look, walk


def obj_name(path: str) -> str:
    """An OBJ group name for an instance path: `#` (a comment in OBJ) becomes `_`, spaces too."""
    return path.replace("#", "_").replace(" ", "_") or "root"


def frame_text(realisation, mtl_name: str, title: str = "") -> tuple[str, str]:
    """The OBJ and MTL text of one realisation."""
    obj = [f"# {title}".rstrip(), "# written by Charli", f"mtllib {mtl_name}"]
    mtl = ["# written by Charli"]
    materials: dict[tuple, str] = {}
    base = 1
    for e in walk(realisation):
        rec = e.record
        if rec is None:
            continue
        world = realisation.world[e.index]
        if e.kind in ("camera", "light"):
            m = np.asarray(world)
            obj.append(f"# {rec.text()} at {' '.join(fmt(x) for x in m[:3, 3])} ({e.path})")
            continue
        g = rec.geometry
        if g is None or not len(g.vertices):
            continue
        lk = look(e.attrs, e.kind)
        key = (lk.colour, lk.opacity, lk.shininess)
        name = materials.get(key)
        if name is None:
            name = materials[key] = f"charli_{len(materials) + 1}"
            mtl += ["", f"newmtl {name}", "Ka 0 0 0", "Kd " + " ".join(fmt(c) for c in lk.colour),
                    ("Ks 0.5 0.5 0.5" if lk.shininess is not None else "Ks 0 0 0"),
                    f"Ns {fmt(lk.shininess if lk.shininess is not None else 0)}", f"d {fmt(lk.opacity)}",
                    "illum 2"]
        v = np.asarray(g.vertices, dtype=np.float64).reshape(-1, 3)
        m = np.asarray(world, dtype=np.float64)
        w = v @ m[:3, :3].T + m[:3, 3]
        label = obj_name(e.path)
        obj += [f"o {label}", f"g {label}", f"usemtl {name}"]
        obj += [f"v {fmt(x)} {fmt(y)} {fmt(z)}" for x, y, z in w.tolist()]
        if e.kind == "line":
            for line in g.lines:
                obj.append("l " + " ".join(str(base + i) for i in line))
        else:
            flip = np.linalg.det(m[:3, :3]) < 0
            for f in g.faces:
                idx = reversed(f) if flip else f
                obj.append("f " + " ".join(str(base + i) for i in idx))
        base += len(v)
    return "\n".join(obj) + "\n", "\n".join(mtl) + "\n"


def write(kernel, path, frames: range, **options) -> list[str]:
    """Write one OBJ and one MTL per frame (see the module's doc); returns the files written."""
    path = os.fspath(path)
    several = len(frames) > 1
    width = max(4, len(str(max(abs(frames[0]), abs(frames[-1])))))
    written = []
    for f in frames:
        out = frame_name(path, f, several, width)
        stem = os.path.splitext(out)[0]
        mtl_path = stem + ".mtl"
        r = realise(kernel, f)
        obj_text, mtl_text = frame_text(r, os.path.basename(mtl_path),
                                        f"frame {f} (time {fmt(f / kernel.fps)} s)")
        write_atomic(mtl_path, mtl_text)
        write_atomic(out, obj_text)
        written += [out, mtl_path]
    return written
