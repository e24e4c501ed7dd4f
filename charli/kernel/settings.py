"""Kernel settings, and the cache of built geometry that depends on them.

Settings live on each kernel (there is no global configuration). Changing one
that affects what a traversal produces (fps, prototypes, resolution) makes
the kernel drop its compiled program and caches, so the next update is exact.
"""

from __future__ import annotations

import numpy as np

from ..errors import CharliEvaluationError
from ..types.base import BuildSettings

IDENTITY = np.eye(4)
IDENTITY.setflags(write=False)
"""The one identity matrix: a transform that is the identity (`rotatey(0)`) has it as its matrix."""
_IDENTITY_BYTES = IDENTITY.tobytes()

GEOMETRY_CACHE_LIMIT = 4096


class Settings:
    """fps, use_prototypes, budgets, build resolution and the script's folder."""

    def __init__(self, fps: float = 24.0, max_records: int = 5_000_000, max_depth: int = 10_000,
                 use_prototypes: bool = False, resolution: int = 24, base_dir: str = ".", assets=None) -> None:
        if not (fps > 0):
            raise CharliEvaluationError(f"fps must be positive, not {fps!r}")
        self.fps = float(fps)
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
        g = stype.build(params, self.build)
        if len(self._geometry) >= GEOMETRY_CACHE_LIMIT:
            self._geometry.clear()
        self._geometry[key] = (stype, g)
        return g
