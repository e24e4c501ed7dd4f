"""Casts following change in the kernel (thesis §3.4.4): a blob model in which one blob moves is
re-marched only around it, counts one cast, and is the mesh a cast from nothing makes."""

from __future__ import annotations

import random

import numpy as np

import charli
from charli.kernel.casts import CAST_CACHE_LIMIT
from charli.types.softobjects import BlobSurfaces


def creature(n: int = 8, seed: int = 3) -> str:
    rng = random.Random(seed)
    lines = ["def creature"]
    for i in range(n):
        x, y, z = (rng.uniform(-2, 2) for _ in range(3))
        r = rng.uniform(0.8, 1.6)
        if i == 0:
            x = f"{{ {x:.3f} at 0 sec linear {x + 3:.3f} at 1 sec }}"
        else:
            x = f"{x:.3f}"
        lines.append(f"    blob(<{x}, {y:.3f}, {z:.3f}>, {r:.3f}, 1);")
    return "\n".join(lines + ["end;"]) + "\n"


def mesh_of(realisation):
    (mesh,) = [r for r in realisation if r.kind == "primitive"]
    return mesh.geometry


def same(a, b) -> bool:
    return np.array_equal(a.vertices, b.vertices) and np.array_equal(a.triangles, b.triangles)


def surfaces(memo: dict) -> BlobSurfaces:
    (kept,) = [v for v in memo.values() if isinstance(v, BlobSurfaces)]
    return kept


def test_a_moving_blob_is_one_cast_followed_and_the_mesh_a_fresh_cast_makes():
    text = creature() + "creature cast to mesh;\n"
    k = charli.loads(text)
    k.goto_frame(0)
    full = surfaces(k._traversal.cast_caches[0]["follow"]).marched
    followed = 0
    for f in range(1, 25, 3):
        k.goto_frame(f)
        assert k.stats["casts_performed"] == 1  # following change counts as the cast it is
        kept = surfaces(k._traversal.cast_caches[0]["follow"])
        followed += kept.followed
        if kept.followed:
            assert 0 < kept.marched < full / 3
        fresh = charli.loads(text)
        assert same(mesh_of(k.goto_frame(f)), mesh_of(fresh.goto_frame(f)))
        assert k.stats["casts_performed"] == 0  # the same frame again: nothing feeding the cast changed
    assert followed >= 6


def test_blobs_left_for_automatic_casting_follow_change_too():
    text = creature().replace("def creature\n", "").replace("end;\n", "")
    k = charli.loads(text)
    for f in range(0, 25, 4):
        k.goto_frame(f)
        mine = k.realisation_for({"mesh"})
        fresh = charli.loads(text)
        fresh.goto_frame(f)
        theirs = fresh.realisation_for({"mesh"})
        (a,), (b,) = mine.prims, theirs.prims
        assert same(a.geometry, b.geometry)
    kept = surfaces(next(iter(k._autocaster.follow.values())))
    assert kept.followed and k._autocaster.casts_performed == 7


def test_a_cast_remembers_a_bounded_number_of_inputs_and_results():
    text = (creature(3) + "sphere(1) cast to mesh select(<0, 1, 0>) range(0.5) "
            "pull({ 0 at 0 sec linear 1 at 10 sec });\ncreature cast to mesh;\n")
    k = charli.loads(text)
    for f in range(0, 3 * CAST_CACHE_LIMIT):
        k.goto_frame(f)
    assert all(len(c) <= CAST_CACHE_LIMIT + 1 for c in k._traversal.cast_caches)
    assert "follow" in k._traversal.cast_caches[1]  # what follows change is never dropped
