"""Which parts of a picture the moving things can change: instances' bounds in, tiles of the picture out.

The gl renderer keeps the picture of what keeps still (`GLRenderer`'s kept
picture, beside the still casters' shadow map of `still.py`) and draws a
frame by copying it and drawing again only the *damaged* tiles: those where
a moving instance can show, or where its shadow can fall. This module works
that out on the CPU, conservatively, so that every pixel outside the
damaged tiles is, byte for byte, the kept picture's:

- an instance is the world box around its local box's corners (`boxes`);
- its shadow, from a directional light, is the cylinder along the light's
  rays through that box's bounding sphere, widened by the shadow filter's reach (its taps,
  the bilinear footprint, the normal offset) and cut to where receivers can
  be (the scene's box and the ground);
- a box's tiles are those its eight corners' picture covers, with a margin
  (a line's half width; a pixel or two for rasterisation), or every tile
  when a corner is behind the camera.

`Grid.mask` marks the damaged tiles; `widened` adds the tiles around them
(anti-aliasing reads a few pixels away); `touching` says which instances
(the still ones the kept picture already holds) reach marked tiles and must
be drawn again there; `runs` are marked tiles as rectangles (to read back),
`quads` rectangles as triangles (to draw).
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np

from .scene import instance_corners

TILE = 8           # pixels a side of a damage tile
MARGIN = 2         # pixels added around a projected box (rasterisation, the derivatives' 2x2 quads)
PIECES = 4         # boxes along a shadow's cylinder
LOOKUP = 3.0       # texels a shadow lookup reaches beyond its taps: bilinear footprint, raster rule, margin


def boxes(matrices: np.ndarray, corners: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """World boxes (lo, hi) (K, 3) of instances of one geometry: its local box's (8, 4) homogeneous
    corners moved by each world matrix (K, 4, 4)."""
    pts = instance_corners(matrices, corners)
    return pts.min(axis=1), pts.max(axis=1)


def radii(matrices: np.ndarray, corners: np.ndarray) -> np.ndarray:
    """The radii (K,) of spheres about the centres of instances' boxes holding them: the local box's
    half-diagonal stretched by each matrix's largest singular value (tighter than the world box's
    half-diagonal for a turned box)."""
    half = float(np.linalg.norm(corners[7, :3] - corners[0, :3])) / 2.0
    return half * np.linalg.norm(matrices[:, :3, :3], ord=2, axis=(1, 2))


class Grid(NamedTuple):
    """The tiles of a picture of `size` (w, h) pixels."""

    size: tuple[int, int]

    @property
    def shape(self) -> tuple[int, int]:
        w, h = self.size
        return (h + TILE - 1) // TILE, (w + TILE - 1) // TILE

    def tile_boxes(self, view, lo: np.ndarray, hi: np.ndarray, margins: np.ndarray) -> np.ndarray:
        """(N, 4) int tile ranges (tx0, ty0, tx1, ty1), inclusive, of world boxes (lo, hi) (N, 3)
        seen through `view`; every tile for a box reaching behind the camera, none (tx1 < tx0) for
        a box outside the picture."""
        n = len(lo)
        ty, tx = self.shape
        out = np.empty((n, 4), dtype=np.int64)
        if not n:
            return out
        corners = np.empty((n, 8, 3))
        for i in range(8):
            corners[:, i, 0] = hi[:, 0] if i & 1 else lo[:, 0]
            corners[:, i, 1] = hi[:, 1] if i & 2 else lo[:, 1]
            corners[:, i, 2] = hi[:, 2] if i & 4 else lo[:, 2]
        cam = view.to_camera(corners.reshape(-1, 3))
        behind = (-cam[:, 2] <= view.near * 0.5).reshape(n, 8).any(axis=1)
        px = view.camera_to_pixels(cam).reshape(n, 8, 2)
        with np.errstate(invalid="ignore"):
            x0 = np.floor(px[:, :, 0].min(axis=1) - margins)
            x1 = np.ceil(px[:, :, 0].max(axis=1) + margins)
            y0 = np.floor(px[:, :, 1].min(axis=1) - margins)
            y1 = np.ceil(px[:, :, 1].max(axis=1) + margins)
        w, h = self.size
        bad = behind | ~np.isfinite(x0 + x1 + y0 + y1)
        off = ~bad & ((x1 < 0) | (x0 >= w) | (y1 < 0) | (y0 >= h))
        with np.errstate(invalid="ignore"):
            out[:, 0] = np.nan_to_num(np.clip(x0, 0, w - 1)) // TILE
            out[:, 1] = np.nan_to_num(np.clip(y0, 0, h - 1)) // TILE
            out[:, 2] = np.nan_to_num(np.clip(x1, 0, w - 1)) // TILE
            out[:, 3] = np.nan_to_num(np.clip(y1, 0, h - 1)) // TILE
        out[off] = (0, 0, -1, -1)
        out[bad] = (0, 0, tx - 1, ty - 1)
        return out

    def mask(self, boxes: np.ndarray) -> np.ndarray:
        """The (ty, tx) mask of the tiles any of the tile ranges `boxes` (N, 4) covers."""
        ty, tx = self.shape
        keep = boxes[(boxes[:, 2] >= boxes[:, 0]) & (boxes[:, 3] >= boxes[:, 1])]
        acc = np.zeros((ty + 1, tx + 1), dtype=np.int64)   # a difference array, summed up
        np.add.at(acc, (keep[:, 1], keep[:, 0]), 1)
        np.add.at(acc, (keep[:, 1], keep[:, 2] + 1), -1)
        np.add.at(acc, (keep[:, 3] + 1, keep[:, 0]), -1)
        np.add.at(acc, (keep[:, 3] + 1, keep[:, 2] + 1), 1)
        return acc.cumsum(axis=0).cumsum(axis=1)[:ty, :tx] > 0


def shadow_boxes(lo: np.ndarray, hi: np.ndarray, towards: np.ndarray, widen: float, rlo: np.ndarray,
                 rhi: np.ndarray, radii: np.ndarray | None = None, pieces: int = PIECES):
    """World boxes (lo, hi) (N * pieces, 3) around the shadows of boxes (lo, hi) (N, 3): the cylinder
    along the rays of a directional light (`towards` the light, a unit vector) through each box's
    bounding sphere (centred in the box; of the radii given where they are smaller than its
    half-diagonal), `widen` world units wider, from the sphere on away from the light, cut to the
    box (rlo, rhi) where receivers are, in `pieces` boxes along its length (one box around a long
    slanting cylinder would hold much that it does not).

    Nothing nearer the light than the sphere (by more than `widen`, which holds the lookups' normal
    offset) can be shadowed by it: its depth in the map is nearer than the caster's, so the map's
    least depth there is what it was without the caster."""
    d = -np.asarray(towards, dtype=np.float64)
    c = (lo + hi) / 2.0
    r = np.linalg.norm(hi - lo, axis=1) / 2.0
    rho = (r if radii is None else np.minimum(r, radii)) + widen
    t0 = np.full(len(c), -np.inf)
    t1 = np.full(len(c), np.inf)
    for axis in range(3):
        a, b = rlo[axis] - rho, rhi[axis] + rho
        if abs(d[axis]) < 1e-12:
            inside = (c[:, axis] >= a) & (c[:, axis] <= b)
            t0 = np.where(inside, t0, np.inf)
            continue
        ta, tb = (a - c[:, axis]) / d[axis], (b - c[:, axis]) / d[axis]
        t0 = np.maximum(t0, np.minimum(ta, tb))
        t1 = np.minimum(t1, np.maximum(ta, tb))
    t0 = np.maximum(t0, 0.0)                            # (from the sphere's centre on)
    missed = ~(t0 <= t1)
    t0, t1 = np.where(missed, 0.0, t0), np.where(missed, 0.0, t1)   # (then the sphere alone)
    f = np.arange(pieces + 1) / pieces
    t = t0[:, None] + (t1 - t0)[:, None] * f            # (N, pieces + 1) along the axis
    p = c[:, None, :] + t[:, :, None] * d               # (N, pieces + 1, 3)
    a, b = p[:, :-1], p[:, 1:]
    r = rho[:, None, None]
    return (np.minimum(a, b) - r).reshape(-1, 3), (np.maximum(a, b) + r).reshape(-1, 3)


def touching(tiles: np.ndarray, boxes: np.ndarray) -> np.ndarray:
    """Which tile ranges (N, 4) reach a marked tile of `tiles`: a boolean mask (N,) (read from the
    mask's summed-area table)."""
    table = np.zeros((tiles.shape[0] + 1, tiles.shape[1] + 1), dtype=np.int64)
    table[1:, 1:] = tiles.cumsum(axis=0).cumsum(axis=1)
    x0, y0 = np.maximum(boxes[:, 0], 0), np.maximum(boxes[:, 1], 0)
    x1, y1 = boxes[:, 2], boxes[:, 3]
    empty = (x1 < x0) | (y1 < y0)
    x1, y1 = np.maximum(x1, x0), np.maximum(y1, y0)
    count = table[y1 + 1, x1 + 1] - table[y0, x1 + 1] - table[y1 + 1, x0] + table[y0, x0]
    return (count > 0) & ~empty


def widened(tiles: np.ndarray, reach: int) -> np.ndarray:
    """The marked tiles and those within `reach` tiles of them: `scipy.ndimage.binary_dilation` with
    a 3x3 square `reach` times, written out because importing scipy.ndimage takes 0.4-0.5 s here,
    a tenth of a W3 video's whole process, for eight lines of NumPy."""
    m = tiles
    for _ in range(reach):
        g = m.copy()
        g[1:, :] |= m[:-1, :]
        g[:-1, :] |= m[1:, :]
        g[:, 1:] |= g[:, :-1].copy()
        g[:, :-1] |= g[:, 1:].copy()
        m = g
    return m


def runs(grid: Grid, tiles: np.ndarray) -> np.ndarray:
    """The marked tiles as pixel rectangles (R, 4) of (x0, y0, x1, y1), one a run of a tile row,
    cut to the picture."""
    w, h = grid.size
    padded = np.zeros((tiles.shape[0], tiles.shape[1] + 2), dtype=np.int8)
    padded[:, 1:-1] = tiles
    edges = np.diff(padded, axis=1)
    rows, starts = np.nonzero(edges == 1)
    _, ends = np.nonzero(edges == -1)     # (row-major order: the ends pair with the starts)
    out = np.empty((len(rows), 4), dtype=np.int64)
    out[:, 0] = starts * TILE
    out[:, 1] = rows * TILE
    out[:, 2] = np.minimum(ends * TILE, w)
    out[:, 3] = np.minimum((rows + 1) * TILE, h)
    return out


def quads(rects: np.ndarray, size: tuple[int, int]) -> np.ndarray:
    """Pixel rectangles (R, 4) as two triangles each in normalised device coordinates, (R * 6, 2)
    float32; the picture's row y is the framebuffer's row y (the gl renderer draws upside down)."""
    w, h = size
    x0, y0 = rects[:, 0] * 2.0 / w - 1.0, rects[:, 1] * 2.0 / h - 1.0
    x1, y1 = rects[:, 2] * 2.0 / w - 1.0, rects[:, 3] * 2.0 / h - 1.0
    v = np.stack([x0, y0, x1, y0, x1, y1, x0, y0, x1, y1, x0, y1], axis=1)
    return np.ascontiguousarray(v.reshape(-1, 2), dtype=np.float32)
