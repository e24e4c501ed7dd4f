"""Squash and stretch driven by one variable: the character's volume is preserved at every frame."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import trimesh

import charli
from charli.render.loop import animation_frames

SQUASH = Path(__file__).parents[2] / "examples" / "motion" / "squash.charli"


def body_volume(r) -> float:
    """The volume of the body's sphere as placed in the world (its world matrix applied to its mesh)."""
    for rec, m, _ in r.primitives():
        if rec.name == "sphere" and rec.params == (1.0,):
            mesh = trimesh.Trimesh(rec.vertices, rec.geometry.triangles, process=False)
            mesh.apply_transform(m)
            return float(mesh.volume)
    raise AssertionError("no body")


def test_one_parameter_squashes_and_stretches_with_the_volume_kept():
    k = charli.load(SQUASH)
    frames = animation_frames(k)
    assert len(frames) == 59
    rest = body_volume(k.goto_frame(0))
    heights, volumes = [], []
    for n in frames:
        r = k.goto_frame(n)
        volumes.append(body_volume(r))
        heights.append(max(m[1, 1] for rec, m, _ in r.primitives() if rec.params == (1.0,)))
    assert max(abs(v - rest) for v in volumes) <= 1e-9 * rest
    # and it does squash and stretch: the body's height goes from 0.55 to 1.35 times its rest height
    assert min(heights) < 0.6 and max(heights) > 1.3
