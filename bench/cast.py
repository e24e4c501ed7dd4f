"""Casting with caches versus recasting every frame (issue 6).

A model of 20 blobs cast to one mesh (polygonised by marching cubes at the
default resolution, at most 64 cells along the longest side), with one blob
moving, over 100 frames:
  cached   the kernel as it is: the cast is redone only when its input changed,
           and then following change (only the cubes around the moving blob
           are marched again, the rest of the surface is kept)
  recast   each frame computed from nothing, as Graphicsland recomputed every
           model every frame (thesis §2.4.2): a traversal with empty caches
  cast-only the same frames with only the cast caches emptied (the rest of
           Charli's caching kept): the cost of the cast alone
  static   the same frame again: nothing feeding the cast changed
The four are measured frame by frame in turn, so that a machine busy with
something else slows them alike. Goals: a static frame costs < 1% of a
recast; the moving-blob frame is no slower than one recast.

    python bench/cast.py [--frames 100]
"""

from __future__ import annotations

import argparse
import gc
import random
import statistics
import time

import charli
from charli.kernel.fragments import Instant
from charli.kernel.traverse import Traversal


def creature(n: int = 20, seed: int = 3) -> str:
    rng = random.Random(seed)
    lines = ["def creature"]
    for i in range(n):
        x, y, z = (rng.uniform(-2, 2) for _ in range(3))
        r = rng.uniform(0.8, 1.6)
        if i == 0:
            lines.append(f"    blob(<{{ {x:.3f} at 0 sec linear {x + 3:.3f} at 100/24 sec }}, {y:.3f}, {z:.3f}>, "
                         f"{r:.3f}, 1);")
        else:
            lines.append(f"    blob(<{x:.3f}, {y:.3f}, {z:.3f}>, {r:.3f}, 1);")
    lines += ["end;", "creature cast to mesh;"]
    return "\n".join(lines) + "\n"


def surfaces(k):
    """The `BlobSurfaces` a kernel's (only) cast keeps to follow change."""
    memo = k._traversal.cast_caches[0]["follow"]
    return next(iter(memo.values()))


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--frames", type=int, default=100)
    args = ap.parse_args()
    text = creature()
    k = charli.loads(text, "creature.charli")
    k.goto_frame(0)
    fresh = charli.loads(text, "creature.charli")
    fresh.goto_frame(0)
    program, settings = k._program, k.settings
    mesh = next(r for r in k.realisation if r.kind == "primitive")
    gc.collect()
    gc.freeze()
    cached, recast, static, cast_only, casts, marched, followed, whole = [], [], [], [], 0, [], 0, []
    for f in range(1, args.frames + 1):
        t = time.perf_counter()
        k.goto_frame(f)
        cached.append(time.perf_counter() - t)
        casts += k.stats["casts_performed"]
        marched.append(surfaces(k).marched)
        followed += surfaces(k).followed
        t = time.perf_counter()
        k.goto_frame(f)
        static.append(time.perf_counter() - t)
        assert k.stats["casts_performed"] == 0
        t = time.perf_counter()
        Traversal(program, settings).run(Instant.at_frame(f, settings.fps))
        recast.append(time.perf_counter() - t)
        for cache in fresh._traversal.cast_caches:
            cache.clear()
        t = time.perf_counter()
        fresh.goto_frame(f)
        cast_only.append(time.perf_counter() - t)
        whole.append(surfaces(fresh).marched)
        assert k.realisation.prims[0].geometry.vertices.tobytes() == \
            fresh.realisation.prims[0].geometry.vertices.tobytes()  # following change: the same mesh
    gc.unfreeze()
    med, mean = statistics.median, statistics.fmean
    c, r, s, o = med(cached), med(recast), med(static), med(cast_only)
    print(f"20 blobs cast to one mesh of {len(mesh.vertices):,} vertices / {len(mesh.faces):,} triangles; "
          f"{args.frames} frames, one blob moving for the first 100")
    print(f"cached (moving blob) median {c * 1e3:7.2f} ms per frame, mean {mean(cached) * 1e3:6.2f} "
          f"({casts} casts performed, {followed} following change)")
    print(f"recast every frame   median {r * 1e3:7.2f} ms per frame, mean {mean(recast) * 1e3:6.2f} "
          f"(each frame from nothing)")
    print(f"cast caches emptied  median {o * 1e3:7.2f} ms per frame, mean {mean(cast_only) * 1e3:6.2f} "
          f"(moving / this = {c / o:.2f})")
    print(f"cubes marched        median {med(marched):9,.0f} per moving frame of {med(whole):,.0f} "
          f"({100 * med(marched) / med(whole):.0f}%)")
    print(f"static frame         median {s * 1e3:7.3f} ms per frame = {100 * s / r:.3f}% of a recast "
          f"(goal < 1%)")
    print(f"moving frame / recast = {c / r:.2f} (goal <= 1)")


if __name__ == "__main__":
    main()
