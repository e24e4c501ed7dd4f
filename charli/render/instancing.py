"""The instance data the gl renderer uploads: a frame's batches in, their drawing order and rows out.

In: a layout's batches (`scene.layout`), the world matrices, the view, which
primitives moved since the still casters' start (`still.StillCasters`) and
what the last frame left of the still ones. Out: each batch's instances in
the order they are drawn (opaque surfaces near to far, transparent ones far
to near; with moving instances known, those that keep still first), their
rows of instance data (`FLOATS` float32 each: the model matrix column by
column, the colour in linear light with its opacity, the shininess or line
width) and the handedness of their matrices (which faces may be culled).

With the camera and the still instances the same as last frame, the still
instances' order, rows and depth range are those of last frame: only the
moving ones are placed again (`place` with `kept`, `known_view`).
"""

from __future__ import annotations

import numpy as np

from .camera import View, depth_range
from .scene import CHUNK, FILL, depth_extent, handedness, rows

FLOATS = 21               # per instance: 16 model matrix, 4 colour, 1 shininess or line width (84 bytes)


def known_view(camera, size, batches, world, moving, known) -> View:
    """The view through a camera seen last frame: the depth range of the still instances kept
    (`known`: what `GLRenderer.prepare` keeps, its third part that range), with the moving ones' and
    those of the batches not kept (`view_for`'s range, worked out on fewer instances)."""
    probe = View(camera, size)
    again = [b for b in batches if id(b) not in known[1]]
    movers = [b._replace(indices=b.indices[moving[b.indices]]) for b in batches if id(b) in known[1]]
    extent = [e for e in (known[2], depth_extent(again + movers, world, probe, CHUNK)) if e is not None]
    return View(camera, size, *depth_range(
        (min(e[0] for e in extent), max(e[1] for e in extent)) if extent else None))


def place(b, block, world, lay, linear, view, moving, kept, keep):
    """A batch's instances in their drawing order, their instance data written into `block` (their
    rows): (the order, how many keep still at its head, the handedness of their matrices, how
    many rows were written). linear: every primitive's colour in linear light and opacity (P, 4).

    kept: what the last frame left of this batch's still instances (their order and handedness;
    their rows are in `block` already), or None; keep: where to leave this frame's, or None.
    """
    idx = b.indices
    k = len(idx)
    if kept is not None:
        # the still ones as last frame, the moving ones near to far after them
        movers = idx[moving[idx]]
        if len(movers) > 1:
            movers = movers[np.argsort(view.depth(world[movers, :3, 3]), kind="stable")]
        still = len(kept[0])
        return (np.concatenate([kept[0], movers]), still,
                kept[1] | gather(block[still:], b, movers, world, lay, linear), len(movers))
    if k > 1 and (b.transparent or b.kind == FILL):
        # opaque surfaces near to far, so that hidden fragments fail the depth test before they
        # are shaded; transparent ones far to near, so that they blend in order
        d = np.empty(k)
        for s in range(0, k, CHUNK):
            d[s:s + CHUNK] = view.depth(world[idx[s:s + CHUNK], :3, 3])
        if b.transparent:
            np.negative(d, out=d)
        idx = idx[np.argsort(d, kind="stable")]
        del d
    if moving is None or b.kind != FILL or b.transparent:
        return idx, k, gather(block, b, idx, world, lay, linear), k
    # the casters that keep still first, those that moved after them: the shadow pass draws the
    # first into the still map, the others over its copy
    still = k
    moves = moving[idx]
    if moves.any():
        idx = np.concatenate([idx[~moves], idx[moves]])
        still = k - int(np.count_nonzero(moves))
    if keep is None:
        return idx, still, gather(block, b, idx, world, lay, linear), k
    keep[id(b)] = (idx[:still], gather(block[:still], b, idx[:still], world, lay, linear))
    return idx, still, keep[id(b)][1] | gather(block[still:], b, idx[still:], world, lay, linear), k


def gather(block, b, idx, world, lay, linear) -> set:
    """Write the instance data of a batch's instances `idx` into `block` (its rows); the
    handedness of their matrices (`scene.handedness`), for a filled batch."""
    # gathered a chunk at a time: a million instances' float64 matrices would be a temporary of
    # 128 MB, a chunk's is 4 MB
    sides = set()
    per = lay.shininess if b.kind == FILL else lay.widths
    for s in range(0, len(idx), CHUNK):
        part = idx[s:s + CHUNK]
        m = rows(world, part)   # (a view, when the chunk is one run of the primitives)
        if b.kind == FILL:
            sides.add(handedness(m))
        out = block[s:s + len(part)]
        out[:, :16].reshape(len(part), 4, 4)[...] = m.transpose(0, 2, 1)  # (column-major, cast in one pass)
        out[:, 16:20] = linear[part]
        out[:, 20] = per[part]
    return sides
