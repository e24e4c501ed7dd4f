"""Which shadow casters keep still between frames: a realisation's change reports in, a mask out.

The gl renderer draws its shadow map every frame. In a scene where most
things keep still (a field of cubes of which a hundred turn), it keeps the
depth of the casters that have not moved in a map of their own
(`GLRenderer`'s still map), copies it into the frame's map and draws only the
casters that moved over it. `StillCasters` follows which primitives those
are, from the kernel's change report (`Realisation.known_changes`): a frame
that patched the one drawn before adds the primitives whose transform or
geometry changed to the moving ones; anything it cannot follow (a rebuilt
realisation, a jump in time, a new layout) starts again with every caster
still, and that frame draws its map whole. A primitive that has moved once
stays among the moving ones until the next start: the still map then never
holds a caster anywhere but where it is.
"""

from __future__ import annotations

import numpy as np

MOST = 0.5   # the still map is kept while at most this fraction of the primitives has moved


class StillCasters:
    """The primitives that moved since the still map's start; `version` changes when they do."""

    def __init__(self) -> None:
        self.mask: np.ndarray | None = None   # by primitive: moved since the start
        self.version = 0

    def follow(self, realisation, follows: bool, relaid: bool) -> np.ndarray | None:
        """The mask of the primitives that moved, or None when this frame draws its shadow map whole.

        follows: the realisation is the one drawn last, patched once by the kernel since;
        relaid: the renderer laid its batches out again (instances may have new places).
        """
        n = len(realisation.prims)
        known = realisation.known_changes() if hasattr(realisation, "known_changes") else None
        if (not follows or relaid or known is None or known.rebuilt or self.mask is None
                or len(self.mask) != n):
            self.mask = np.zeros(n, dtype=bool)
            self.version += 1
            return None
        moved = [i for i, aspects in known.dirtied.items() if "transform" in aspects or "geometry" in aspects]
        if moved:
            at = np.asarray(moved, dtype=np.int64)
            if not self.mask[at].all():
                self.mask[at] = True
                self.version += 1
        if int(np.count_nonzero(self.mask)) > MOST * n:
            return None
        return self.mask
