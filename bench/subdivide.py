"""Subdivision: Charli's Loop and Catmull–Clark against trimesh's Loop (issue 18).

Workloads: a welded sphere of 9,024 triangles (resolution 96) for Loop, the
same sphere's 4,416 quads and 192 pole triangles for Catmull–Clark, one round
each. trimesh (`trimesh.remesh.subdivide_loop`) has Loop but no Catmull–Clark,
so it is the baseline for Loop only; the two Loops give the same points. The
runs alternate, so that a busy machine slows them alike; medians of --runs.

    python bench/subdivide.py [--runs 7]
"""

from __future__ import annotations

import argparse
import statistics
import time

import numpy as np
import trimesh

from charli.types.base import BuildSettings
from charli.types.conversions import surface_to_mesh
from charli.types.primitives import Sphere
from charli.types.subdivision import catmull_clark, loop_subdivide


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--runs", type=int, default=7)
    runs = ap.parse_args().runs
    sphere = Sphere().build((1.0,), BuildSettings(resolution=96))
    mesh = surface_to_mesh(sphere)
    v = np.array(mesh.vertices)
    tris = np.array(mesh.triangles)
    offsets, indices = mesh.face_offsets, mesh.face_indices
    times: dict[str, list[float]] = {"charli loop": [], "trimesh loop": [], "charli catmull-clark": []}
    for _ in range(runs):
        for name, fn in (("charli loop", lambda: loop_subdivide(v, tris)),
                         ("trimesh loop", lambda: trimesh.remesh.subdivide_loop(v, tris, iterations=1)),
                         ("charli catmull-clark", lambda: catmull_clark(v, offsets, indices))):
            start = time.perf_counter()
            fn()
            times[name].append(time.perf_counter() - start)
    a, b = loop_subdivide(v, tris)[0], trimesh.remesh.subdivide_loop(v, tris, iterations=1)[0]
    same = np.allclose(np.sort(a, axis=0), np.sort(b, axis=0))
    print(f"{len(tris):,} triangles (Loop), {len(offsets) - 1:,} polygons (Catmull-Clark), {runs} runs")
    base = statistics.median(times["charli loop"])
    for name, ts in times.items():
        med = statistics.median(ts)
        print(f"  {name:22s} {med * 1000:8.2f} ms   {med / base:6.2f}x charli loop")
    print(f"  the two Loops give the same points: {same}")


if __name__ == "__main__":
    main()
