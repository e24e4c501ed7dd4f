"""Path tracers on the W3 frame (issue 19): Mitsuba 3 (`--renderer mitsuba`) and Blender Cycles.

W3 is the W2 field of bench/update.py (10,000 cubes, every hundredth turning), here its frame 1
at 640x480, no camera or lights of its own: both renderers see it through the gl renderer's
default camera, lit by the default rig (key, fill and rim as directional lights, the hemisphere
ambient as an environment), over the background by the picture's alpha.

- Mitsuba: `MitsubaRenderer` (scalar_rgb, or llvm_ad_rgb when DRJIT_LIBLLVM_PATH names an LLVM of
  16 or newer; `--llvm PATH` sets it) at 16 samples a pixel (median of `--repeat` runs) and at
  1024 (the reference), in this process.
- Cycles (Blender, `blender -b`, Debian's 3.4.1: `apt-get install blender python3-numpy`, the
  numpy for its glTF importer): the frame exported as glTF (`charli.export`),
  imported by Blender's glTF importer, the same camera and rig as sun lamps and a world colour,
  CPU, no denoising, "Standard" view transform; 16 and 1024 samples. Timed inside Blender
  (the render call alone) and end to end (Blender's start, the import, the render).

Noise: the RMS difference (sRGB, 0 to 1) between the 16-sample picture and the 1024-sample one of
the same renderer (the reference's own noise is an eighth of it, so the figure is within 1% of
the 16-sample picture's own error), and the PSNR.

    python bench/pbr.py [--size 640x480] [--repeat 2] [--llvm /usr/lib/x86_64-linux-gnu/libLLVM-19.so.1]
"""

from __future__ import annotations

import argparse
import json
import math
import os
import shutil
import statistics
import subprocess
import tempfile
import time

import numpy as np

LOW, HIGH = 16, 1024

BLENDER_SCRIPT = r"""
import bpy, json, sys, time, mathutils
import numpy
if not hasattr(numpy, "bool"):   # Blender 3.4's glTF importer uses an alias that NumPy 1.24 (Debian's) dropped
    numpy.bool = bool
job = json.loads(open(sys.argv[-1]).read())
bpy.ops.wm.read_factory_settings(use_empty=True)
bpy.ops.import_scene.gltf(filepath=job["glb"])
scene = bpy.context.scene
cam = bpy.data.objects.new("camera", bpy.data.cameras.new("camera"))
cam.data.sensor_fit = "VERTICAL"
cam.data.angle = job["fov"]
cam.data.clip_start, cam.data.clip_end = job["near"], job["far"]
cam.matrix_world = mathutils.Matrix(job["camera"])
scene.collection.objects.link(cam)
scene.camera = cam
for i, light in enumerate(job["suns"]):
    sun = bpy.data.objects.new(f"sun{i}", bpy.data.lights.new(f"sun{i}", "SUN"))
    sun.data.energy = light["strength"]
    sun.data.color = light["colour"]
    sun.data.angle = 0.0
    sun.rotation_mode = "QUATERNION"
    sun.rotation_quaternion = mathutils.Vector(light["direction"]).to_track_quat("-Z", "Y")
    scene.collection.objects.link(sun)
world = bpy.data.worlds.new("world")
world.use_nodes = True
world.node_tree.nodes["Background"].inputs[0].default_value = (*job["world"], 1.0)
scene.world = world
scene.render.engine = "CYCLES"
scene.cycles.device = "CPU"
scene.cycles.samples = job["samples"]
scene.cycles.use_adaptive_sampling = False
scene.cycles.use_denoising = False
scene.cycles.max_bounces = 6
scene.render.film_transparent = True
scene.render.resolution_x, scene.render.resolution_y = job["size"]
scene.render.resolution_percentage = 100
scene.view_settings.view_transform = "Standard"
scene.view_settings.look = "None"
scene.render.image_settings.file_format = "PNG"
scene.render.image_settings.color_mode = "RGBA"
scene.render.filepath = job["out"]
t = time.perf_counter()
bpy.ops.render.render(write_still=True)
print("CHARLI_RENDER_SECONDS", time.perf_counter() - t)
"""


def w3_kernel():
    from update import grid_script   # bench/ is on sys.path: this script's own folder

    import charli

    k = charli.loads(grid_script(), "W3.charli")
    k.goto_frame(1)
    return k


def noise(picture: np.ndarray, reference: np.ndarray) -> tuple[float, float]:
    """(RMS difference, PSNR in dB) of two uint8 sRGB pictures."""
    d = picture.astype(np.float64) / 255.0 - reference.astype(np.float64) / 255.0
    rms = float(np.sqrt(np.mean(d * d)))
    return rms, (20.0 * math.log10(1.0 / rms) if rms > 0 else math.inf)


def mitsuba(size, repeat: int):
    from charli.render.look import animation_camera
    from charli.render.mitsuba import MitsubaRenderer

    k = w3_kernel()
    camera = animation_camera(k, range(1, 2), size)
    times, low = [], None
    for _ in range(repeat):
        with MitsubaRenderer(size=size, spp=LOW, camera=camera) as m:
            k.goto_frame(1)
            r = k.realisation_for(m.accepts)
            t = time.perf_counter()
            low = m.render(r)
            times.append(time.perf_counter() - t)
            variant = m.mi.variant()
    with MitsubaRenderer(size=size, spp=HIGH, camera=camera) as m:
        t = time.perf_counter()
        high = m.render(k.realisation_for(m.accepts))
        high_time = time.perf_counter() - t
    return variant, statistics.median(times), high_time, low, high


def cycles_job(size, samples: int, folder: str) -> dict:
    from charli.export import export
    from charli.render.camera import View
    from charli.render.lights import default_rig
    from charli.render.look import animation_camera

    k = w3_kernel()
    glb = os.path.join(folder, "w3.glb")
    if not os.path.exists(glb):
        export(k, glb, frames=range(1, 2))
    camera = animation_camera(k, range(1, 2), size)
    view = View(camera, size)
    rig = default_rig(view.right, view.up, -view.forward)
    suns, world = [], (0.0, 0.0, 0.0)
    for light in rig:
        c = np.asarray(light.colour, dtype=np.float64)
        if light.kind == "dir":
            peak = float(c.max())
            # a sun's strength is its irradiance: a diffuse surface facing it has radiance albedo/pi times it
            suns.append({"strength": peak * math.pi, "colour": (c / peak).tolist(), "direction": list(light.direction)})
        elif light.kind == "hemisphere":
            world = tuple(((c + np.asarray(light.ground)) / 2.0).tolist())
    r = k.goto_frame(1)
    from charli.render.gl import GLRenderer  # noqa: F401  (the same view as the gl renderer's)
    from charli.render.scene import GeometryCache, depth_extent, layout
    from charli.render.camera import depth_range

    lay = layout(r.prims, r.attributes(), GeometryCache())
    near, far = depth_range(depth_extent(lay.batches, r.world, view))
    # Blender's glTF importer turns glTF's Y up into Blender's Z up: (x, y, z) -> (x, -z, y)
    to_blender = np.array([[1.0, 0, 0, 0], [0, 0, -1.0, 0], [0, 1.0, 0, 0], [0, 0, 0, 1.0]])
    for sun in suns:
        sun["direction"] = (to_blender[:3, :3] @ np.asarray(sun["direction"])).tolist()
    return {"glb": glb, "fov": math.radians(camera.fov), "near": near, "far": far,
            "camera": (to_blender @ camera.matrix).tolist(), "suns": suns, "world": list(world), "samples": samples,
            "size": list(size), "out": os.path.join(folder, f"cycles_{samples}.png")}


def cycles(size, samples: int, folder: str):
    from PIL import Image

    from charli.colour import linear_to_srgb, srgb_to_linear

    job = cycles_job(size, samples, folder)
    spec, script = os.path.join(folder, f"job_{samples}.json"), os.path.join(folder, "cycles.py")
    with open(spec, "w") as f:
        json.dump(job, f)
    with open(script, "w") as f:
        f.write(BLENDER_SCRIPT)
    t = time.perf_counter()
    done = subprocess.run(["blender", "-b", "--python", script, "--", spec], capture_output=True, text=True)
    wall = time.perf_counter() - t
    inner = [float(line.split()[1]) for line in done.stdout.splitlines() if line.startswith("CHARLI_RENDER_SECONDS")]
    if done.returncode != 0 or not inner:
        raise RuntimeError(f"blender failed: {done.stdout[-2000:]} {done.stderr[-2000:]}")
    rgba = np.asarray(Image.open(job["out"]).convert("RGBA"), dtype=np.float64) / 255.0
    rgb, alpha = srgb_to_linear(rgba[..., :3]), rgba[..., 3:4]
    over = rgb * alpha + (1.0 - alpha) * 1.0            # over the white background, in linear light
    return inner[0], wall, np.round(linear_to_srgb(over) * 255.0).astype(np.uint8)


def main() -> None:
    from charli.render.base import parse_size

    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--size", default="640x480")
    ap.add_argument("--repeat", type=int, default=2)
    ap.add_argument("--llvm", default=None, help="an LLVM (16 or newer) for Mitsuba's llvm_ad_rgb variant")
    ap.add_argument("--save", default=None, help="a folder to keep the four pictures in")
    args = ap.parse_args()
    if args.llvm:
        os.environ["DRJIT_LIBLLVM_PATH"] = args.llvm
    size = parse_size(args.size)
    rows = []
    try:
        variant, low_t, high_t, low, high = mitsuba(size, args.repeat)
        rms, psnr = noise(low, high)
        rows.append((f"Mitsuba 3 ({variant})", low_t, None, high_t, rms, psnr, low, high))
    except Exception as exc:  # the extra may be missing: say so and go on
        print(f"Mitsuba: skipped ({exc})")
    if shutil.which("blender") is None:
        print("Cycles: skipped (blender is not installed: apt-get install blender)")
    else:
        with tempfile.TemporaryDirectory() as d:
            low_t, low_wall, low = cycles(size, LOW, d)
            high_t, _, high = cycles(size, HIGH, d)
        rms, psnr = noise(low, high)
        rows.append(("Blender Cycles 3.4 (CPU)", low_t, low_wall, high_t, rms, psnr, low, high))
    print(f"W3 frame 1 at {size[0]}x{size[1]}, {os.cpu_count()} CPUs, load average {os.getloadavg()[0]:.1f}")
    for name, low_t, wall, high_t, rms, psnr, *_ in rows:
        extra = f" ({wall:.1f} s with Blender's start and the glTF import)" if wall else ""
        print(f"  {name}: {LOW} spp {low_t:.1f} s{extra}; {HIGH} spp {high_t:.1f} s; "
              f"noise at {LOW} spp against {HIGH}: RMS {rms:.4f}, PSNR {psnr:.1f} dB")
    if args.save:
        from PIL import Image

        os.makedirs(args.save, exist_ok=True)
        for name, *_, low, high in rows:
            stem = name.split()[0].lower()
            Image.fromarray(low).save(os.path.join(args.save, f"{stem}_{LOW}.png"))
            Image.fromarray(high).save(os.path.join(args.save, f"{stem}_{HIGH}.png"))


if __name__ == "__main__":
    main()
