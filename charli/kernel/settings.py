"""Kernel settings, and the cache of built geometry that depends on them.

Settings live on each kernel (there is no global configuration). Changing one
that affects what a traversal produces (fps, prototypes, resolution) makes
the kernel drop its compiled program and caches, so the next update is exact.
"""

from __future__ import annotations

import math

import numpy as np

from ..errors import MAX_FPS, CharliEvaluationError
from ..types.base import BuildSettings

IDENTITY = np.eye(4)
IDENTITY.setflags(write=False)
"""The one identity matrix: a transform that is the identity (`rotatey(0)`) has it as its matrix."""
_IDENTITY_BYTES = IDENTITY.tobytes()

GEOMETRY_CACHE_LIMIT = 4096


def check_fps(fps) -> float:
    """A frame rate as a float: a positive finite number of at most `MAX_FPS`, else an error."""
    if isinstance(fps, bool) or not isinstance(fps, (int, float)) or not 0 < fps <= MAX_FPS:
        raise CharliEvaluationError(f"fps must be a positive number of at most {MAX_FPS:g}, not {fps!r}")
    return float(fps)


def check_geometry(g):
    """`g` when its vertices are finite; else an error (DESIGN.md §8), placed by the caller at the
    statement that made it. One sum over the vertices when they are (see `first_not_finite`)."""
    v = getattr(g, "vertices", None)
    if v is not None and len(v) and not math.isfinite(np.sum(v)) and not np.isfinite(v).all():
        raise CharliEvaluationError("this makes vertices that are not finite: its numbers overflow")
    return g


def check_value(v):
    """An attribute's value when every number in it is finite, else an error (DESIGN.md §8)."""
    t = type(v)
    if (t is float and not math.isfinite(v)) or (t is tuple and not all(
            math.isfinite(x) for x in v if type(x) is float)):
        raise CharliEvaluationError(f"this attribute's value is not finite: {v!r}")
    return v


class Settings:
    """fps, use_prototypes, budgets, build resolution and the script's folder."""

    def __init__(self, fps: float = 24.0, max_records: int = 5_000_000, max_depth: int = 10_000,
                 use_prototypes: bool = False, resolution: int = 24, base_dir: str = ".", assets=None) -> None:
        self.fps = check_fps(fps)
        self.max_records = int(max_records)
        self.max_depth = int(max_depth)
        self.use_prototypes = bool(use_prototypes)
        self.build = BuildSettings(resolution=int(resolution), base_dir=str(base_dir), assets=assets)
        self._geometry: dict = {}
        self._matrices: dict = {}
        self._numbers: dict = {}

    def plain_numbers(self, stype) -> bool:
        """Whether every parameter of a type is a plain number (no points, strings or choices), once a type."""
        hit = self._numbers.get(stype.name)
        if hit is None or hit[0] is not stype:
            hit = self._numbers[stype.name] = (stype, all(p.kind == "number" and not p.choices
                                                          for p in stype.params))
        return hit[1]

    def matrix(self, stype, params: tuple):
        """A transform type's (read-only) matrix for evaluated parameters, shared while cached:
        a hundred statements turning by the same track share one matrix a frame."""
        key = (stype.name, params)
        hit = self._matrices.get(key)
        if hit is not None and hit[0] is stype:  # (a re-registered type of the same name is not it)
            return hit[1]
        m = stype.matrix(params)
        if m.tobytes() == _IDENTITY_BYTES:  # (to the bit: a -0.0 is kept)
            m = IDENTITY  # (`rotatey(0)`: products pass over it, `charli.kernel.records.chain`)
        else:
            m.setflags(write=False)
        if len(self._matrices) >= GEOMETRY_CACHE_LIMIT:
            self._matrices.clear()
        self._matrices[key] = (stype, m)
        return m

    def geometry(self, stype, params: tuple):
        """The built geometry of a primitive type for evaluated parameters, shared while it is cached."""
        key = (stype.name, params)
        hit = self._geometry.get(key)
        if hit is not None and hit[0] is stype:  # (a re-registered type of the same name is not it)
            return hit[1]
        g = check_geometry(stype.build(params, self.build))
        if len(self._geometry) >= GEOMETRY_CACHE_LIMIT:
            self._geometry.clear()
        self._geometry[key] = (stype, g)
        return g
