"""Kernel settings, and the cache of built geometry that depends on them.

Settings live on each kernel (there is no global configuration). Changing one
that affects what a traversal produces (fps, prototypes, resolution) makes
the kernel drop its compiled program and caches, so the next update is exact.
"""

from __future__ import annotations

from ..errors import CharliEvaluationError
from ..types.base import BuildSettings

GEOMETRY_CACHE_LIMIT = 4096


class Settings:
    """fps, use_prototypes, budgets, build resolution and the script's folder."""

    def __init__(self, fps: float = 24.0, max_records: int = 5_000_000, max_depth: int = 10_000,
                 use_prototypes: bool = False, resolution: int = 24, base_dir: str = ".") -> None:
        if not (fps > 0):
            raise CharliEvaluationError(f"fps must be positive, not {fps!r}")
        self.fps = float(fps)
        self.max_records = int(max_records)
        self.max_depth = int(max_depth)
        self.use_prototypes = bool(use_prototypes)
        self.build = BuildSettings(resolution=int(resolution), base_dir=str(base_dir))
        self._geometry: dict = {}

    def geometry(self, stype, params: tuple):
        """The built geometry of a primitive type for evaluated parameters, shared while it is cached."""
        key = (stype.name, params)
        g = self._geometry.get(key)
        if g is None and key not in self._geometry:
            g = stype.build(params, self.build)
            if len(self._geometry) >= GEOMETRY_CACHE_LIMIT:
                self._geometry.clear()
            self._geometry[key] = g
        return g
