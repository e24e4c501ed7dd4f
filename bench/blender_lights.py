"""Exported lights in Blender 3.4 against `charli render`: the brightness of the same frame (issue 18).

For each scene: `charli export` to .glb, Blender 3.4 (`blender -b --python-expr`, Debian's 3.4.1)
imports it with its default lighting conversion ("Standard": W = cd·4π/683, sun W/m² = lux/683)
and flat shading (Charli's; the importer's default "NORMALS" guess fails on a system NumPy 2,
which has no `np.bool`),
the world made black so that only the exported lights light it, the view transform "Standard"
(sRGB, no Filmic curve), Cycles at 64 samples, the film transparent; `charli render` (the gl
renderer) draws the same frame from the same camera. Over the pixels Blender covers (alpha = 1),
the mean luminance (Rec. 709, in linear light) of each picture, and their ratio Blender/Charli:
within 0.8 to 1.2 is the goal. The scenes:

  point     one pointlight over a white grid and a cube (nothing but the point light)
  sun       one dirlight over the same
  cup       examples/motion/cup.charli at frame 0, lit by its pointlight(0.9) and ambient(0.3)
  cup-no-ambient  the same without its ambient line (glTF has no ambient light to carry it)

    python bench/blender_lights.py [--size 160x90] [--samples 64] [--renderer-from DIR]
    python bench/blender_lights.py --usd-python /tmp/pictures3/bpyvenv/bin/python

--usd-python PY checks the USD export instead: `charli export` to .usda, imported with
`bpy.ops.wm.usd_import` (its default light conversion) by a Python that has the PyPI `bpy` wheel
(Blender as a module, built with USD; Debian's Blender 3.4 is built without it), rendered the same
way. The wheel is not a dependency of the project: install it in a venv of its own
(`python3.11 -m venv V && V/bin/pip install bpy`).

--renderer-from DIR renders the `charli render` side with the charli package of another checkout
(DIR holding `charli/`), e.g. a branch whose gl renderer shades in linear light (DESIGN.md §8);
the export is always this checkout's.
"""

from __future__ import annotations

import argparse
import os
import shutil
import subprocess
import sys
import tempfile
from pathlib import Path

import numpy as np
from PIL import Image

ROOT = Path(__file__).resolve().parents[1]
CHARLI = [sys.executable, "-m", "charli.cli"]

BASE = """camera(40) lookat(<3, 4, 6>, <0, 0.3, 0>);
grid(8, 8, 0.5) colour(1, 1, 1);
cube(1) translatey(0.5) colour(0.9, 0.5, 0.2);
"""
SCENES = {
    "point": BASE + "pointlight(1) translate(1, 3, 2);\n",
    "sun": BASE + "dirlight(1) lookat(<1, 3, 2>, <0, 0, 0>);\n",
}

# Cycles, CPU, no denoising, the picture as sRGB with its coverage in alpha (both scripts end so)
RENDER = """scene.render.engine = "CYCLES"
scene.cycles.device = "CPU"
scene.cycles.samples = {samples}
scene.cycles.use_denoising = False
scene.render.film_transparent = True
scene.view_settings.view_transform = "Standard"
scene.view_settings.look = "None"
scene.render.resolution_x, scene.render.resolution_y = {w}, {h}
scene.render.resolution_percentage = 100
scene.render.image_settings.file_format = "PNG"
scene.render.image_settings.color_mode = "RGBA"
scene.render.filepath = {png!r}
bpy.ops.render.render(write_still=True)
"""

BLENDER = """
import bpy
bpy.ops.wm.read_factory_settings(use_empty=True)
bpy.ops.import_scene.gltf(filepath={glb!r}, import_shading="FLAT")  # (flat, as Charli draws; see below)
scene = bpy.context.scene
cams = [o for o in scene.objects if o.type == "CAMERA"]
scene.camera = cams[0]
scene.world = bpy.data.worlds.new("black")
scene.world.color = (0, 0, 0)
""" + RENDER


# the same render, of a USD file, by a Python with the `bpy` module (Blender 4 and later: the world
# is lit by its Background node, made black)
BPY = """
import bpy, sys
bpy.ops.wm.read_factory_settings(use_empty=True)
bpy.ops.wm.usd_import(filepath={usd!r})
scene = bpy.context.scene
cams = [o for o in scene.objects if o.type == "CAMERA"]
scene.camera = cams[0]
# the world the importer made of a DomeLight (Charli's ambient) is kept; without one, it is black
if scene.world is None:
    world = bpy.data.worlds.new("black")
    world.color = (0, 0, 0)
    if getattr(world, "node_tree", None) is not None:
        for node in world.node_tree.nodes:
            if node.type == "BACKGROUND":
                node.inputs["Strength"].default_value = 0.0
    scene.world = world
print("LIGHTS world", [(n.type, round(n.inputs["Strength"].default_value, 4)) for n in scene.world.node_tree.nodes
                      if n.type == "BACKGROUND"] if scene.world.node_tree else None)
# USD carries looks as displayColor, which the importer keeps as a colour attribute and binds to no
# material: each mesh gets a diffuse material reading it, as Charli shades (Lambert)
for o in scene.objects:
    if o.type != "MESH":
        continue
    mat = bpy.data.materials.new("displayColor")
    mat.use_nodes = True
    nt = mat.node_tree
    nt.nodes.clear()
    out = nt.nodes.new("ShaderNodeOutputMaterial")
    diffuse = nt.nodes.new("ShaderNodeBsdfDiffuse")
    nt.links.new(diffuse.outputs["BSDF"], out.inputs["Surface"])
    names = [a.name for a in o.data.color_attributes] + [a.name for a in o.data.attributes]
    colour = next((n for n in names if "displayColor" in n), None)
    if colour is not None:
        attr = nt.nodes.new("ShaderNodeAttribute")
        attr.attribute_name = colour
        nt.links.new(attr.outputs["Color"], diffuse.inputs["Color"])
    o.data.materials.clear()
    o.data.materials.append(mat)
print("LIGHTS", [(o.name, o.data.type, round(o.data.energy, 4)) for o in scene.objects if o.type == "LIGHT"])
""" + RENDER


def srgb_to_linear(c: np.ndarray) -> np.ndarray:
    from charli.colour import srgb_to_linear as f

    return np.asarray(f(c))


def luminance(rgb: np.ndarray) -> np.ndarray:
    return rgb @ np.array([0.2126, 0.7152, 0.0722])


def measure(name: str, script: Path, folder: Path, size: tuple[int, int], samples: int,
            renderer_from: str | None, usd_python: str | None = None) -> tuple[float, float]:
    glb, blend_png, charli_png = folder / f"{name}.glb", folder / f"{name}_blender.png", folder / f"{name}_charli.png"
    if usd_python:
        glb = folder / f"{name}.usda"
    subprocess.run([*CHARLI, "export", str(script), "-o", str(glb), "--frames", "0"], check=True,
                   capture_output=True)
    env = dict(os.environ, PYTHONPATH=renderer_from) if renderer_from else None
    subprocess.run([*CHARLI, "render", str(script), "-o", str(charli_png), "--frames", "0",
                    "--size", f"{size[0]}x{size[1]}"], check=True, capture_output=True, env=env, cwd=folder)
    if usd_python:
        expr = BPY.format(usd=str(glb), png=str(blend_png), samples=samples, w=size[0], h=size[1])
        done = subprocess.run([usd_python, "-c", expr], capture_output=True, text=True)
        for line in done.stdout.splitlines():
            if line.startswith("LIGHTS"):
                print(f"  {name}: Blender's lights {line[7:]}")
    else:
        expr = BLENDER.format(glb=str(glb), png=str(blend_png), samples=samples, w=size[0], h=size[1])
        done = subprocess.run(["blender", "-b", "--python-expr", expr], capture_output=True, text=True)
    if not blend_png.exists():
        raise SystemExit(f"blender failed:\n{done.stdout[-2000:]}\n{done.stderr[-2000:]}")
    b = np.asarray(Image.open(blend_png).convert("RGBA"), dtype=np.float64) / 255
    c = np.asarray(Image.open(charli_png).convert("RGB"), dtype=np.float64) / 255
    covered = b[..., 3] > 0.99
    lb = luminance(srgb_to_linear(b[..., :3]))[covered].mean()
    lc = luminance(srgb_to_linear(c))[covered].mean()
    return lb, lc


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--size", default="160x90")
    ap.add_argument("--samples", type=int, default=64)
    ap.add_argument("--renderer-from", default=None, metavar="DIR")
    ap.add_argument("--usd-python", default=None, metavar="PY",
                    help="check the USD export with this Python's bpy module")
    args = ap.parse_args()
    if args.usd_python is None and shutil.which("blender") is None:
        raise SystemExit("needs Blender 3.4 (apt-get install blender)")
    size = tuple(int(x) for x in args.size.split("x"))
    with tempfile.TemporaryDirectory() as tmp:
        folder = Path(tmp)
        scripts = {}
        for name, text in SCENES.items():
            scripts[name] = folder / f"{name}.charli"
            scripts[name].write_text(text)
        cup = (ROOT / "examples" / "motion" / "cup.charli").read_text()
        scripts["cup"] = ROOT / "examples" / "motion" / "cup.charli"
        scripts["cup-no-ambient"] = folder / "cup-no-ambient.charli"
        scripts["cup-no-ambient"].write_text(cup.replace("ambient(0.3);\n", ""))
        print(f"{'scene':16s} {'blender':>9s} {'charli':>9s} {'ratio':>7s}   (mean linear luminance, covered pixels)")
        for name, script in scripts.items():
            lb, lc = measure(name, script, folder, size, args.samples, args.renderer_from, args.usd_python)
            print(f"{name:16s} {lb:9.4f} {lc:9.4f} {lb / lc:7.3f}")


if __name__ == "__main__":
    os.environ.setdefault("PYTHONPATH", str(ROOT))
    main()
