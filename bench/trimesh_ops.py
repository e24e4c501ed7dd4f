"""Charli's Loop subdivision, Taubin smoothing and vertex merge against trimesh's, on one mesh.

Workload: a welded sphere of 9,024 triangles (resolution 96; its vertices shuffled and each
duplicated once for the merge). For each pair, the median of --runs alternated runs, the ratio
trimesh / charli, and whether trimesh gives the same result with the semantics the operations
promise (charli/types/operations.py): Loop keeping the old vertices first and the faces' children
in order (a selection is a vertex index and must survive), Taubin holding boundary vertices and
following the polygons' own edges, the merge keeping each group's first vertex in the order of
first occurrence. The code says, beside each, why it is not trimesh's.

    python bench/trimesh_ops.py [--runs 7]
"""

from __future__ import annotations

import argparse
import statistics
import time

import numpy as np
import trimesh

from charli.types.base import BuildSettings
from charli.types.conversions import merge_vertices, surface_to_mesh
from charli.types.operations import taubin_smooth
from charli.types.primitives import Sphere
from charli.types.subdivision import loop_subdivide

ROUNDS = 3   # smoothing rounds


def median_times(pairs: dict, runs: int) -> dict[str, float]:
    times: dict[str, list[float]] = {name: [] for name in pairs}
    for _ in range(runs):
        for name, fn in pairs.items():
            start = time.perf_counter()
            fn()
            times[name].append(time.perf_counter() - start)
    return {name: statistics.median(ts) for name, ts in times.items()}


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--runs", type=int, default=7)
    runs = ap.parse_args().runs
    mesh = surface_to_mesh(Sphere().build((1.0,), BuildSettings(resolution=96)))
    v, tris = np.array(mesh.vertices), np.array(mesh.triangles)
    offsets = np.arange(0, 3 * len(tris) + 1, 3)
    indices = tris.reshape(-1)
    rng = np.random.default_rng(0)
    doubled = np.concatenate([v, v])[rng.permutation(2 * len(v))]

    def trimesh_taubin():
        m = trimesh.Trimesh(v.copy(), tris, process=False)
        trimesh.smoothing.filter_taubin(m, lamb=0.5, nu=0.53, iterations=2 * ROUNDS)  # a step an iteration
        return m.vertices

    def trimesh_merge():
        m = trimesh.Trimesh(doubled, np.zeros((0, 3), dtype=np.int64), process=False)
        m.merge_vertices(digits_vertex=9)
        return m.vertices

    pairs = {"loop": (lambda: loop_subdivide(v, tris), lambda: trimesh.remesh.subdivide_loop(v, tris, iterations=1)),
             "taubin": (lambda: taubin_smooth(v, offsets, indices, ROUNDS), trimesh_taubin),
             "merge": (lambda: merge_vertices(doubled, 1e-9), trimesh_merge)}
    print(f"{len(tris):,} triangles, {len(v):,} vertices ({len(doubled):,} for the merge), {runs} runs")
    for name, (ours, theirs) in pairs.items():
        t = median_times({"charli": ours, "trimesh": theirs}, runs)
        a, b = ours(), theirs()
        a = a[0] if isinstance(a, tuple) else a
        b = b[0] if isinstance(b, tuple) else b
        same_order = a.shape == b.shape and bool(np.allclose(a, b, atol=1e-12))
        same_points = a.shape == b.shape and bool(np.allclose(np.sort(a, axis=0), np.sort(b, axis=0), atol=1e-9))
        print(f"  {name:7s} charli {t['charli'] * 1000:8.2f} ms   trimesh {t['trimesh'] * 1000:8.2f} ms   "
              f"trimesh/charli {t['trimesh'] / t['charli']:5.2f}   same points: {same_points}, "
              f"in the same order: {same_order}")


if __name__ == "__main__":
    main()
