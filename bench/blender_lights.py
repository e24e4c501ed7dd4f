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
    python bench/blender_lights.py --usd34

--usd-python PY checks the USD export instead: `charli export` to .usda, imported with
`bpy.ops.wm.usd_import` (its default light conversion) by a Python that has the PyPI `bpy` wheel
(Blender as a module, built with USD; Debian's Blender 3.4 is built without it), rendered the same
way. The wheel is not a dependency of the project: install it in a venv of its own
(`python3.11 -m venv V && V/bin/pip install bpy`).

--usd34 checks the USD export as Blender 3.4 would import it. Debian's Blender 3.4 has no USD, so
the import is emulated from the 3.4 importer's source (blender/blender, the 3.x
source/blender/io/usd/intern/): this checkout's usd-core reads the .usda at frame 0 and hands
Debian's Blender 3.4 what that importer makes of it, then the same render. The lights follow
`USDLightReader::read_object_data` (usd_reader_light.cc) line for line: every prim that is a
`UsdLuxBoundableLightBase` or `UsdLuxNonboundableLightBase` becomes a light
(`USDStageReader::create_reader_if_allowed`, usd_reader_stage.cc); a SphereLight a point light of
its `radius` (`treatAsPoint` is not read), a DistantLight a sun of its `angle`, any other (a
DomeLight) a light of `BKE_light_add`'s default type, a point light; its energy is
`intensity * import_params_.light_intensity_scale` (`blight->energy = intensity *
this->import_params_.light_intensity_scale;`, the operator's default scale 1.0; `exposure` and
`diffuse` are under `#if 0`, "Not currently supported", and `normalize` is not read); its colour
and `specular` are read. Transforms are the prims' world matrices turned Z up by the 90° about X
of `convert_to_z_up` (usd_capi_import.cc). Meshes are their world-space polygons with a diffuse
material of their constant `displayColor` (as for --usd-python), the camera its focal length and
apertures; curves (lines) are left out, as Cycles draws none of the glTF's either.

--renderer-from DIR renders the `charli render` side with the charli package of another checkout
(DIR holding `charli/`), e.g. a branch whose gl renderer shades in linear light (DESIGN.md §8);
the export is always this checkout's.
"""

from __future__ import annotations

import argparse
import json
import math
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
# (Blender 4 and later lights have an exposure of their own, where the importer puts UsdLux's)
print("LIGHTS", [(o.name, o.data.type, round(o.data.energy, 4), round(getattr(o.data, "exposure", 0.0), 4))
                 for o in scene.objects if o.type == "LIGHT"])
""" + RENDER


# what Blender 3.4's USD importer would make of the file (emulated: see the module docstring), built
# in Debian's Blender 3.4 from a JSON description
BLENDER34 = """
import bpy, json
from mathutils import Matrix
bpy.ops.wm.read_factory_settings(use_empty=True)
scene = bpy.context.scene
got = json.load(open({scene_json!r}))
for m in got["meshes"]:
    mesh = bpy.data.meshes.new(m["name"])
    mesh.from_pydata(m["points"], [], m["faces"])
    mat = bpy.data.materials.new("displayColor")
    mat.use_nodes = True
    nt = mat.node_tree
    nt.nodes.clear()
    out = nt.nodes.new("ShaderNodeOutputMaterial")
    diffuse = nt.nodes.new("ShaderNodeBsdfDiffuse")
    diffuse.inputs["Color"].default_value = (*m["colour"], 1.0)
    nt.links.new(diffuse.outputs["BSDF"], out.inputs["Surface"])
    mesh.materials.append(mat)
    scene.collection.objects.link(bpy.data.objects.new(m["name"], mesh))
c = got["camera"]
cam = bpy.data.cameras.new("camera")
cam.lens = c["focal"]
cam.sensor_fit = "VERTICAL"
cam.sensor_height = c["vertical"]
cam.sensor_width = c["horizontal"]
cam.clip_start, cam.clip_end = c["clip"]
ob = bpy.data.objects.new("camera", cam)
ob.matrix_world = Matrix(c["matrix"])
scene.collection.objects.link(ob)
scene.camera = ob
for l in got["lights"]:
    light = bpy.data.lights.new(l["name"], l["type"])  # BKE_light_add: a point light unless set
    light.energy = l["energy"]
    light.color = l["colour"]
    light.specular_factor = l["specular"]
    if "radius" in l:
        light.shadow_soft_size = l["radius"]
    if "sun_angle" in l:
        light.angle = l["sun_angle"]
    ob = bpy.data.objects.new(l["name"], light)
    ob.matrix_world = Matrix(l["matrix"])
    scene.collection.objects.link(ob)
scene.world = bpy.data.worlds.new("black")
scene.world.color = (0, 0, 0)
print("LIGHTS", [(o.name, o.data.type, round(o.data.energy, 4)) for o in scene.objects if o.type == "LIGHT"])
""" + RENDER

# Blender's Z up from USD's Y up: 90 degrees about X (convert_to_z_up), for column vectors
Z_UP = np.array([[1.0, 0, 0, 0], [0, 0, -1, 0], [0, 1, 0, 0], [0, 0, 0, 1]])


def usd34_scene(usda: Path, frame: float = 0.0) -> dict:
    """What Blender 3.4's USD importer makes of a file at a frame (see the module docstring)."""
    from pxr import Usd, UsdGeom, UsdLux

    stage = Usd.Stage.Open(str(usda))
    stage.SetInterpolationType(Usd.InterpolationTypeHeld)  # as USDStageReader::collect_readers
    cache = UsdGeom.XformCache(frame)

    def world(prim) -> list:
        m = np.asarray(cache.GetLocalToWorldTransform(prim), dtype=np.float64).T  # column vectors
        return (Z_UP @ m).tolist()

    got: dict = {"meshes": [], "lights": [], "camera": None}
    for prim in stage.Traverse():
        if prim.IsA(UsdGeom.Imageable) and UsdGeom.Imageable(prim).ComputeVisibility(frame) == "invisible":
            continue  # import_visible_only
        if prim.IsA(UsdGeom.Camera) and got["camera"] is None:
            cam = UsdGeom.Camera(prim)
            got["camera"] = {"focal": cam.GetFocalLengthAttr().Get(frame),
                             "vertical": cam.GetVerticalApertureAttr().Get(frame),
                             "horizontal": cam.GetHorizontalApertureAttr().Get(frame),
                             "clip": list(cam.GetClippingRangeAttr().Get(frame)), "matrix": world(prim)}
        elif prim.IsA(UsdGeom.Mesh):
            mesh = UsdGeom.Mesh(prim)
            m = np.asarray(cache.GetLocalToWorldTransform(prim), dtype=np.float64).T
            points = np.asarray(mesh.GetPointsAttr().Get(frame), dtype=np.float64)
            points = (np.c_[points, np.ones(len(points))] @ (Z_UP @ m).T)[:, :3]
            counts = list(mesh.GetFaceVertexCountsAttr().Get(frame))
            flat = list(mesh.GetFaceVertexIndicesAttr().Get(frame))
            starts = np.cumsum([0] + counts)
            colour = mesh.GetDisplayColorPrimvar()
            values = colour.Get(frame) if colour else None
            constant = colour and colour.GetInterpolation() == "constant" and values is not None and len(values)
            got["meshes"].append({"name": prim.GetName(), "points": points.tolist(),
                                  "faces": [flat[a:b] for a, b in zip(starts[:-1], starts[1:])],
                                  "colour": list(values[0]) if constant else [0.8, 0.8, 0.8]})
        elif prim.IsA(UsdLux.BoundableLightBase) or prim.IsA(UsdLux.NonboundableLightBase):
            api = UsdLux.LightAPI(prim)
            light = {"name": prim.GetName(), "type": "POINT", "matrix": world(prim),
                     # blight->energy = intensity * this->import_params_.light_intensity_scale (1.0)
                     "energy": float(api.GetIntensityAttr().Get(frame)) * 1.0,
                     "colour": list(api.GetColorAttr().Get(frame)),
                     "specular": float(api.GetSpecularAttr().Get(frame))}
            if prim.IsA(UsdLux.SphereLight):
                light["radius"] = float(UsdLux.SphereLight(prim).GetRadiusAttr().Get(frame))
            elif prim.IsA(UsdLux.DistantLight):
                light["type"] = "SUN"
                light["sun_angle"] = float(UsdLux.DistantLight(prim).GetAngleAttr().Get(frame)) * math.pi / 180
            elif prim.IsA(UsdLux.RectLight) or prim.IsA(UsdLux.DiskLight):
                raise SystemExit(f"{prim.GetPath()}: area lights are not emulated (Charli writes none)")
            got["lights"].append(light)
    if got["camera"] is None:
        raise SystemExit(f"{usda}: no camera")
    return got


def srgb_to_linear(c: np.ndarray) -> np.ndarray:
    from charli.colour import srgb_to_linear as f

    return np.asarray(f(c))


def luminance(rgb: np.ndarray) -> np.ndarray:
    return rgb @ np.array([0.2126, 0.7152, 0.0722])


def measure(name: str, script: Path, folder: Path, size: tuple[int, int], samples: int,
            renderer_from: str | None, usd_python: str | None = None, usd34: bool = False) -> tuple[float, float]:
    glb, blend_png, charli_png = folder / f"{name}.glb", folder / f"{name}_blender.png", folder / f"{name}_charli.png"
    if usd_python or usd34:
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
    elif usd34:
        scene_json = folder / f"{name}.json"
        scene_json.write_text(json.dumps(usd34_scene(glb)))
        expr = BLENDER34.format(scene_json=str(scene_json), png=str(blend_png), samples=samples, w=size[0], h=size[1])
        done = subprocess.run(["blender", "-b", "--python-expr", expr], capture_output=True, text=True)
        for line in done.stdout.splitlines():
            if line.startswith("LIGHTS"):
                print(f"  {name}: Blender 3.4's lights (emulated import) {line[7:]}")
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
    ap.add_argument("--usd34", action="store_true",
                    help="check the USD export through Blender 3.4's USD import, emulated from its source")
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
            lb, lc = measure(name, script, folder, size, args.samples, args.renderer_from, args.usd_python,
                             args.usd34)
            print(f"{name:16s} {lb:9.4f} {lc:9.4f} {lb / lc:7.3f}")


if __name__ == "__main__":
    os.environ.setdefault("PYTHONPATH", str(ROOT))
    main()
