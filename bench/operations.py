"""Mesh operations on a grid of 100,352 triangles: the median time of each operation of the chain.

The workload is the hill's chain (select, range, decay, pull, extrude, smooth, twist, subdivide)
applied to a flat grid of 224 x 224 squares, each split into two triangles, as the kernel applies
it. Each run starts from a fresh grid; printed: the median per operation over --runs, and its
ratio to the goal of 0.5 s (the figure a test used to assert; about 50 ms at most when measured).

    python bench/operations.py [--runs 5]
"""

from __future__ import annotations

import argparse
import statistics
import time

import numpy as np

from charli.types.operations import SHIPPED_OPERATIONS, MeshState

GOAL = 0.5   # seconds an operation may take on 100k triangles
CHAIN = [("select", (13.4, 0, 23.87)), ("range", 5.0), ("decay", "bell"), ("pull", 3.0),
         ("extrude", 7, 1.0), ("smooth", 1), ("twist", 2.0), ("subdivide", 1)]


def grid(n: int = 224) -> MeshState:
    i, j = np.meshgrid(np.arange(n + 1.0), np.arange(n + 1.0), indexing="ij")
    vertices = np.stack([i.ravel(), np.zeros(i.size), j.ravel()], axis=1)
    a = (np.arange(n)[:, None] * (n + 1) + np.arange(n)[None, :]).ravel()
    faces = np.concatenate([np.stack([a, a + 1, a + n + 1], 1), np.stack([a + 1, a + n + 2, a + n + 1], 1)])
    return MeshState(vertices, faces)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--runs", type=int, default=5)
    runs = ap.parse_args().runs
    ops = {cls.name: cls() for cls in SHIPPED_OPERATIONS}
    times: dict[str, list[float]] = {name: [] for name, *_ in CHAIN}
    for _ in range(runs):
        state = grid()
        for name, *args in CHAIN:
            start = time.perf_counter()
            ops[name].apply(state, tuple(args))
            times[name].append(time.perf_counter() - start)
    print(f"mesh operations on 100,352 triangles, median of {runs} runs (goal: each under {GOAL * 1000:.0f} ms)")
    for name, values in times.items():
        median = statistics.median(values)
        print(f"  {name:10s} {median * 1000:8.1f} ms   {median / GOAL:5.2f} of the goal")


if __name__ == "__main__":
    main()
