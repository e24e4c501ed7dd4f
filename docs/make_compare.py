"""Regenerate docs/compare.md: three scenes, each drawn by the gl, Mitsuba and POV-Ray renderers.

    .venv/bin/python docs/make_compare.py [--spp 64]

Each scene is rendered at the same instant through the same camera (the default one, fitted over
the scene's animation as `charli render` fits it) by the three renderers, in the same look
(`charli/render/look.py`: the key, fill and rim rig; colours as sRGB, shading in linear light),
into docs/compare/. Mitsuba needs the pbr extra (`pip install -e '.[pbr]'`); POV-Ray the Debian
package `povray`. The timings printed beside the pictures were taken on the machine that ran the
script, with whatever else it was running.
"""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))

import charli  # noqa: E402
from charli.fileio import write_atomic  # noqa: E402
from charli.render import render  # noqa: E402
from charli.render.loop import animation_frames, hold_camera  # noqa: E402

SIZE = (400, 300)
SCENES = [("examples/thesis/body_fixed.charli", None, "the thesis's body (figure 3.2, its slips fixed): 15 cubes"),
          ("examples/demo/tree.charli", 3.5, "the demo at 3.5 s: the recursive tree on its cast hill, "
                                             "the flock about it"),
          ("examples/modelling/creature.charli", None, "soft objects cast together to one mesh")]
RENDERERS = [("gl", {}), ("mitsuba", {}), ("pov", {})]


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--spp", type=int, default=64, help="Mitsuba's samples per pixel")
    args = ap.parse_args()
    out = ROOT / "docs" / "compare"
    out.mkdir(parents=True, exist_ok=True)
    rows = ["# gl, Mitsuba and POV-Ray side by side", "",
            "The same scenes, instants and cameras in Charli's three renderers of shaded pictures: "
            "`gl` (the default, OpenGL on Mesa's llvmpipe: per-pixel shading in linear light, soft "
            "shadow maps, FXAA, the ground that only catches shadows), `mitsuba` (Mitsuba 3, path "
            f"traced at {args.spp} samples a pixel) and `pov` (POV-Ray 3.7, ray traced, the key's shadow "
            "from an area light). All three light a scene without lights of its own with the rig of "
            "`charli/render/look.py`. Regenerate with `.venv/bin/python docs/make_compare.py`.", "",
            "| scene | gl | Mitsuba | POV-Ray |", "|---|---|---|---|"]
    for script, seconds, what in SCENES:
        path = ROOT / script
        k = charli.load(path)
        frames = animation_frames(k)
        frame = frames[len(frames) // 2] if seconds is None else min(round(seconds * k.fps), frames[-1])
        camera = hold_camera(k, frames, SIZE, ground=True)
        cells = []
        for name, options in RENDERERS:
            image = out / f"{path.stem}_{name}.png"
            opts = dict(options)
            if name == "mitsuba":
                opts["spp"] = args.spp
            try:
                t = time.perf_counter()
                render(k, str(image), frames=range(frame, frame + 1), size=SIZE, camera=camera, renderer=name,
                       **opts)
                took = time.perf_counter() - t
            except charli.CharliError as err:
                print(f"{script} with {name}: skipped ({err.message})")
                cells.append(f"skipped: {err.message}")
                continue
            print(f"rendered {script} (frame {frame}) with {name} in {took:.1f} s -> {image.relative_to(ROOT)}")
            cells.append(f"![{path.stem}, {name}](compare/{image.name})<br>{took:.1f} s")
        rows.append(f"| `{script}` frame {frame}: {what} | " + " | ".join(cells) + " |")
    rows += ["", "Differences to expect: the path tracer's light bounces between surfaces (a warmer, "
             "softer shade in the creases), its noise at a few samples a pixel; POV-Ray's and Mitsuba's "
             "shadows need no bias, where the gl renderer's shadow map has a texel's resolution; only "
             "the gl renderer draws the shadow-catching ground.", ""]
    write_atomic(ROOT / "docs" / "compare.md", "\n".join(rows))


if __name__ == "__main__":
    main()
