"""The gl renderer's kept picture: what keeps still drawn once, and frames drawn again only where damaged.

In: a frame prepared by `GLRenderer` (its view, lights, shadow view, draws,
which instances moved: `still.StillCasters`) and the renderer's context.
Out: `KeptPicture.plan(...)`, a `KeptFrame` saying what the frame draws over
the kept picture (or None: it is drawn whole), and the GL side of drawing it:

- `canvas`: the picture of the instances that keep still (drawn by the
  renderer, with the still casters' shadow map, when what it shows
  changed), `smooth` its anti-aliased picture, and `pixels` that picture
  read back;
- `begin(canvas, slot, quads)`: a frame's canvas made ready for the tiles
  drawn again: the background and the far depth there (what is drawn
  elsewhere is never read: neither anti-aliasing nor the read-back reach
  beyond those tiles, so the rest of the canvas is left as it was);
- `finish(target, slot, quads)`: the renderer's FXAA drawn over the tiles
  anti-aliased again.

The renderer then reads back only those tiles and lays them over `pixels`.

Why that is the picture drawn whole, byte for byte: a pixel outside the
damaged tiles shows only instances that keep still, lit through the still
casters' part of the shadow map, as the kept picture shows it (`damage.py`
works the tiles out conservatively: moving instances' boxes, and their
shadows' cylinders along the light). Around the damaged tiles anti-aliasing
reads a few pixels further (FXAA: at most 5), so the tiles next to them are
anti-aliased again, and the tiles next to those drawn again (with every
instance that reaches them, in the frame's order).

It serves while its key stays the same (the layout, the still instances,
the view, the lights, the shadow map's view, the box shadows are fitted
to), from the second frame of a key on: a key that changes every frame (a
camera that moves) would have it drawn every frame. Not worked out, and so
drawn whole: frames in which a point light casts the shadows (a cone, not a
cylinder), or whose tiles drawn again would be most of the picture.
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np

from . import glsl
from .damage import LOOKUP, MARGIN, Grid, boxes, quads, radii, runs, shadow_boxes, touching, widened
from .glresources import capacity
from .look import line_pixels
from .scene import CHUNK, FILL, rows
from .shadows import ground_plane

MOST_DAMAGED = 0.5        # a frame over the kept picture draws at most this fraction of it again


class KeptFrame(NamedTuple):
    """A frame drawn over the kept picture: its key, what is drawn where."""

    key: tuple                # what the kept picture must show
    still_draws: list         # the draws of the kept picture (the instances that keep still) ...
    still_rows: np.ndarray    # ... and which rows of the frame's instance data they are
    draws: list               # the draws of the tiles drawn again ...
    rows: np.ndarray          # ... their rows
    reset: np.ndarray         # the tiles drawn again, as quads
    smooth: np.ndarray        # the tiles anti-aliased again, as quads
    shown: np.ndarray         # the rectangles (x0, y0, x1, y1) read back (`damage.runs`)
    tiles: int                # how many tiles are damaged


class KeptPicture:
    """The kept picture's textures, the reset program, each slot's quads, and what it holds."""

    def __init__(self, ctx, size: tuple[int, int], background, fxaa_program, look, fxaa: bool) -> None:
        self.ctx = ctx
        self.size = size
        self.look = look
        self.fxaa = fxaa
        w, h = size
        self.image = ctx.texture((w, h), 4)
        self.image.repeat_x = self.image.repeat_y = False
        self.canvas = ctx.framebuffer([self.image], ctx.depth_renderbuffer((w, h)))
        self.smooth = ctx.framebuffer([ctx.renderbuffer((w, h), 4)])
        self._background = ctx.texture((1, 1), 4)
        fill = ctx.framebuffer([self._background])
        fill.clear(*background, 1.0)   # (the bytes the canvas is cleared to)
        fill.release()
        self._reset = ctx.program(vertex_shader=glsl.RESET_VERTEX, fragment_shader=glsl.RESET_FRAGMENT)
        self._fxaa = fxaa_program
        self._quads: dict[tuple, tuple] = {}     # (what, slot) -> (buffer, vertex array, capacity, count)
        self.drawn = None                        # the key of what `canvas` shows
        self.pixels: np.ndarray | None = None    # its picture as read back (anti-aliased)
        self._seen = None                        # the key of the last frame planned
        self._tiles: tuple | None = None         # (key, (P, 4) tile ranges of every primitive's box)

    # ---------------------------------------------------------------- planning (no GL)
    def plan(self, job, lay, world, moving: np.ndarray, placed: list, serial: int) -> KeptFrame | None:
        """What frame `job` draws over the kept picture, or None when it is drawn whole.

        lay: the frame's layout; world: its world matrices; moving: by primitive, whether it moved
        since the still casters' start; placed: each draw's primitives in the order of its rows;
        serial: the layout's number.
        """
        shadow = job.shadow
        if shadow is not None and job.lights[shadow[1]].kind != "dir":
            return None
        key = (serial, job.still, job.vp, repr(job.lights),
               None if shadow is None else shadow[0].matrix.tobytes(),
               None if job.bounds is None else (job.bounds[0].tobytes(), job.bounds[1].tobytes()),
               tuple((d[3], d[4]) for d in job.draws))
        seen, self._seen = self._seen, key
        if key != seen:
            return None
        prims = np.concatenate(placed) if placed else np.zeros(0, dtype=np.int64)
        row_moving = moving[prims]
        grid = Grid(self.size)
        if self._tiles is None or self._tiles[0] != key:
            tiles = np.zeros((len(moving), 4), dtype=np.int64)
            for b in lay.batches:
                for at in range(0, len(b.indices), CHUNK):   # (temporaries of a few MB at a million instances)
                    part = b.indices[at:at + CHUNK]
                    lo, hi, margins = self._boxes(b, world, part, lay)
                    tiles[part] = grid.tile_boxes(job.view, lo, hi, margins)
            self._tiles = (key, tiles)
        receivers = None if shadow is None else self._receivers(job.bounds)
        hits = []
        for (b, first, k, _, _, _), idx in zip(job.draws, placed):
            movers = idx[row_moving[first:first + k]]
            if not len(movers):
                continue
            lo, hi, margins = self._boxes(b, world, movers, lay)
            hits.append(grid.tile_boxes(job.view, lo, hi, margins))
            if shadow is not None and b.kind == FILL and not b.transparent:
                sh, sv = self.look.shadows, shadow[0]
                slo, shi = shadow_boxes(lo, hi, sv.towards, (sh.softness + sh.bias + LOOKUP) * sv.texel,
                                        *receivers,
                                        radii=radii(rows(world, movers), b.info.corners()))
                hits.append(grid.tile_boxes(job.view, slo, shi, np.full(len(slo), float(MARGIN))))
        hit = grid.mask(np.concatenate(hits) if hits else np.zeros((0, 4), dtype=np.int64))
        shown = widened(hit, 1) if self.fxaa else hit
        fresh = widened(hit, 2) if self.fxaa else hit
        if fresh.mean() > MOST_DAMAGED:
            return None
        chosen = row_moving | touching(fresh, self._tiles[1][prims])
        still_rows = ~row_moving
        read = runs(grid, shown)
        smooth = quads(read, self.size) if self.fxaa else np.zeros((0, 2), np.float32)
        return KeptFrame(key, _chosen(job.draws, still_rows), still_rows, _chosen(job.draws, chosen), chosen,
                         quads(runs(grid, fresh), self.size), smooth, read, int(np.count_nonzero(hit)))

    def _boxes(self, b, world, idx, lay):
        """World boxes (lo, hi) of a batch's instances, with their margins in pixels (a line's half
        width)."""
        lo, hi = boxes(rows(world, idx), b.info.corners())
        margins = np.full(len(idx), float(MARGIN))
        if b.kind != FILL:
            margins += np.ceil(line_pixels(1.0, self.size) * lay.widths[idx] / 2.0 + 1.0)
        return lo, hi, margins

    def _receivers(self, bounds):
        """The box where shadows can fall: the scene's and, with a ground, the ground's square."""
        lo, hi = np.array(bounds[0], dtype=np.float64), np.array(bounds[1], dtype=np.float64)
        if self.look.ground is not None:
            centre, half = ground_plane(lo, hi, self.look.ground.reach)
            lo = np.minimum(lo, centre - np.array([half, 0.0, half]))
            hi = np.maximum(hi, centre + np.array([half, 0.0, half]))
        return lo, hi

    # ---------------------------------------------------------------- drawing
    def _vertex_array(self, what: str, slot: int, corners: np.ndarray, program):
        got = self._quads.get((what, slot))
        n = len(corners)
        if got is None or got[2] < n:
            if got is not None:
                got[1].release()
                got[0].release()
            cap = capacity(n)
            buf = self.ctx.buffer(reserve=cap * 8, dynamic=True)
            got = (buf, self.ctx.vertex_array(program, [(buf, "2f", "in_pos")]), cap, 0)
        if n:
            got[0].write(corners.tobytes())
        self._quads[(what, slot)] = got = (*got[:3], n)
        return got[1], n

    def begin(self, canvas, slot: int, corners: np.ndarray) -> None:
        """Ready `canvas` for the tiles drawn again (`corners`, (V, 2), their quads' corners)."""
        import moderngl

        ctx = self.ctx
        canvas.use()
        ctx.viewport = (0, 0, *self.size)
        vao, n = self._vertex_array("reset", slot, corners, self._reset)
        if n:
            ctx.disable(moderngl.CULL_FACE | moderngl.BLEND)
            ctx.enable(moderngl.DEPTH_TEST)
            ctx.depth_func = "1"            # (whatever depth was there)
            self._background.use(location=5)
            self._reset["u_background"].value = 5
            canvas.depth_mask = True
            vao.render(moderngl.TRIANGLES, vertices=n)
            ctx.depth_func = "<"

    def finish(self, target, slot: int, corners: np.ndarray) -> None:
        """The renderer's FXAA (its uniforms and source picture set) drawn over `corners` into
        `target`."""
        import moderngl

        target.use()
        self.ctx.viewport = (0, 0, *self.size)
        vao, n = self._vertex_array("fxaa", slot, corners, self._fxaa)
        if n:
            vao.render(moderngl.TRIANGLES, vertices=n)

    def release(self) -> None:
        for buf, vao, _, _ in self._quads.values():
            vao.release()
            buf.release()
        self._quads.clear()


def _chosen(draws, chosen: np.ndarray) -> list:
    """The frame's draws cut to the rows chosen (a mask of the frame's instance data)."""
    out = []
    for b, first, k, cull, specular, _ in draws:
        n = int(np.count_nonzero(chosen[first:first + k]))
        out.append((b, first, n, cull, specular, n))
    return out
