"""The output boundary: a realisation in, an error when it reaches farther than renderers and exporters go.

Every value in a realisation is finite (DESIGN.md §8; the traversal refuses the
rest where it is made), but a finite value can still be too large for what
reads it: a GPU and glTF hold float32 (at most 3.4e38), and decomposing a world
matrix squares its entries. So before a realisation reaches a renderer, the
studio or an exporter, `check_extent` refuses, at the statement that made it,
a primitive whose world matrix has an entry beyond `LARGEST` or whose vertices
land farther than `LARGEST` from the origin. Checked once a realisation: one
pass over the world matrices and one over each distinct geometry's vertices.
"""

from __future__ import annotations

from operator import attrgetter

import numpy as np

from ..errors import LARGEST, CharliEvaluationError

_data = attrgetter("data")


def check_extent(realisation, source=None) -> None:
    """Raise a `CharliEvaluationError` at the first primitive that reaches beyond `LARGEST`."""
    if getattr(realisation, "extent_checked", False):
        return
    prims, world = realisation.prims, realisation.world
    if len(prims):
        with np.errstate(over="ignore", invalid="ignore"):  # (an overflow here is what is refused)
            _check(prims, world, source)
    try:
        realisation.extent_checked = True
    except AttributeError:  # (a realisation type of its own, with slots: checked again next time)
        pass


def _check(prims, world, source) -> None:
    scale = np.abs(world).max(axis=(1, 2))          # the largest entry of each world matrix
    reach = {}
    for g in set(map(_data, prims)):
        v = getattr(g, "vertices", None)
        reach[id(g)] = float(np.abs(v).max()) if v is not None and len(v) else 0.0
    # a vertex lands at most 3·scale·|v| + scale from the origin (a NaN, which nothing should bring
    # here, fails every comparison: it is refused too)
    most = 3.0 * max(reach.values()) + 1.0
    if float(scale.max()) * most <= LARGEST:
        return
    for i in np.nonzero(~(scale * most <= LARGEST))[0].tolist():
        far = float(scale[i]) * (3.0 * reach[id(prims[i].data)] + 1.0)
        if not (float(scale[i]) <= LARGEST and far <= LARGEST):
            raise _too_far(prims[i], far, source)


def _too_far(rec, far: float, source) -> CharliEvaluationError:
    item = rec.item
    where = (source, item.start, item.end) if source is not None and getattr(item, "start", -1) >= 0 else ()
    return CharliEvaluationError(
        f"`{rec.name}` reaches {far:.3g} from the origin here: renderers and exporters take scenes "
        f"within {LARGEST:g}", *where, hint="scale and translate by less")
