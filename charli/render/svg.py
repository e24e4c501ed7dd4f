"""The `svg` renderer: vector line drawings, like the thesis's figures of the H fractal and the body.

    r = SVGRenderer(size=(800, 600), hidden=True)
    text = r.svg(kernel.goto_frame(0))         # an SVG document
    r.write(kernel.realisation, "h.svg")       # the same, written atomically
    pixels = r.render(kernel.realisation)      # (H, W, 3) uint8, rasterised with Pillow

What it draws: line and polyline primitives as strokes, and surfaces as the
outlines of their polygons (quads stay quads; the `wireframe` attribute
changes nothing here), in each primitive's `colour` (an ink that shows on
the background when it has none) with its `opacity`. The camera is the gl
renderer's (`charli.render.camera`): the scene's first camera, else the
default framing.

Hidden-line removal (`hidden=True`, the default) is the painter's algorithm:
every face is filled with the background and stroked, far faces first (by
the mean depth of their corners), lines sorted among them; faces turned away
from the camera are left out of closed surfaces (a cube's back), kept on open
ones (a polygon seen from behind). Like every painter's algorithm it can
misorder faces that interpenetrate or overlap cyclically. Transparent faces
(opacity below 1) hide nothing. With `hidden=False` every edge is drawn, as
in the thesis's wireframe figures.

Geometry behind the camera's near plane is clipped: a line is cut at the
plane, a face reaching behind it is left out.

`render()` returns pixels made by rasterising the same drawing with Pillow's
ImageDraw, supersampled 2x (no SVG library is involved); `svg()` is the
vector drawing itself.
"""

from __future__ import annotations

import os

import numpy as np

from ..fileio import write_atomic
from .base import CAMERAS_AND_LIGHTS, DEFAULT_BACKGROUND, DEFAULT_SIZE, LINES, SURFACES, Renderer
from .camera import Camera, view_for
from .scene import FILL, LINE, GeometryCache, contrast, layout

SUPERSAMPLE = 2


class Drawing:
    """A line drawing in pixel coordinates (y down), in drawing order.

    items: ("face", points (n, 2), stroke (r, g, b, a), fill (r, g, b) or None)
    and ("lines", segments (S, 2, 2), stroke (r, g, b, a)).
    """

    def __init__(self, width: int, height: int, background, stroke_width: float) -> None:
        self.width, self.height = width, height
        self.background = background
        self.stroke_width = stroke_width
        self.items: list[tuple] = []

    def __len__(self) -> int:
        return len(self.items)


def _hex(c) -> str:
    return "#%02x%02x%02x" % tuple(int(round(min(1.0, max(0.0, float(x))) * 255)) for x in c[:3])


def _num(x: float) -> str:
    s = f"{x:.2f}".rstrip("0").rstrip(".")
    return "0" if s in ("-0", "") else s


class SVGRenderer(Renderer):
    """Line drawings as SVG, with optional hidden-line removal.

    size: (width, height) of the picture; background: (r, g, b); hidden:
    painter's-algorithm hidden-line removal (default on); stroke_width: in
    pixels; camera: a `Camera` used when the scene has none.
    """

    name = "svg"
    accepts = SURFACES | LINES | CAMERAS_AND_LIGHTS

    def __init__(self, size=DEFAULT_SIZE, background=DEFAULT_BACKGROUND, *, hidden: bool = True,
                 stroke_width: float = 1.0, camera: Camera | None = None) -> None:
        super().__init__(size, background)
        self.hidden = bool(hidden)
        self.stroke_width = float(stroke_width)
        self.camera = camera
        self._cache = GeometryCache()

    # ---------------------------------------------------------------- drawing
    def drawing(self, realisation) -> Drawing:
        """The drawing of a realisation, in painting order."""
        self.check_types(realisation)
        ink = contrast(self.background)
        lay = layout(realisation.prims, realisation.attributes(), self._cache, surface_default=ink,
                     line_default=ink)
        self._cache.prune()
        world = realisation.world
        view = view_for(realisation, self.size, lay.batches, self.camera)
        near = view.near
        # every element: depth, kind (0 face, 1 segment), points, colour
        faces: list[tuple] = []     # (depths (F,), points (F, n, 2), colours (F, 4), filled (F,) bool)
        segs: list[tuple] = []      # (depths (S,), points (S, 2, 2), colours (S, 4))
        for b in lay.batches:
            idx = b.indices
            m = world[idx]
            v = np.asarray(b.info.geometry.vertices, dtype=np.float64)
            if not len(v):
                continue
            pts = np.einsum("kij,nj->kni", m[:, :3, :3], v) + m[:, None, :3, 3]
            cam = view.to_camera(pts.reshape(-1, 3)).reshape(len(idx), len(v), 3)
            colours = lay.colours[idx]
            if b.kind == FILL and self.hidden:
                det = np.sign(np.linalg.det(m[:, :3, :3]))
                for a in b.info.faces:
                    self._faces(view, cam, a, colours, det, b.info.closed, b.transparent, faces)
            else:
                pairs = b.info.segments if b.kind == LINE else b.info.edges
                if len(pairs):
                    self._segments(view, cam[:, pairs], colours, near, segs)
        d = Drawing(self.width, self.height, self.background, self.stroke_width)
        if self.hidden:
            self._paint(d, faces, segs)
        else:
            for depths, p, cols in segs:
                for key in np.unique(cols, axis=0):
                    sel = (cols == key).all(axis=1)
                    d.items.append(("lines", p[sel], tuple(key.tolist())))
        return d

    @staticmethod
    def _segments(view, p, colours, near, out) -> None:
        """Segments (K, S, 2, 3) in camera space: clip at the near plane, project, append."""
        k, s = p.shape[:2]
        p = p.reshape(k * s, 2, 3)
        cols = np.repeat(colours, s, axis=0)
        d0, d1 = -p[:, 0, 2], -p[:, 1, 2]
        front0, front1 = d0 >= near, d1 >= near
        keep = front0 | front1
        p, cols, d0, d1, front0, front1 = p[keep], cols[keep], d0[keep], d1[keep], front0[keep], front1[keep]
        if not len(p):
            return
        cut = front0 != front1
        if cut.any():
            t = (near - d0[cut]) / (d1[cut] - d0[cut])
            q = p[cut, 0] + (p[cut, 1] - p[cut, 0]) * t[:, None]
            pc = p[cut]
            pc[~front0[cut], 0] = q[~front0[cut]]
            pc[~front1[cut], 1] = q[~front1[cut]]
            p[cut] = pc
        depth = -(p[:, 0, 2] + p[:, 1, 2]) / 2.0
        xy = view.camera_to_pixels(p.reshape(-1, 3)).reshape(-1, 2, 2)
        out.append((depth, xy, cols))

    @staticmethod
    def _faces(view, cam, a, colours, det, closed, transparent, out) -> None:
        """Faces `a` (F, n) of every instance (cam is (K, N, 3)): cull, project, append."""
        k, (f, n) = cam.shape[0], a.shape
        p = cam[:, a]                                   # (K, F, n, 3)
        depth_c = -p[..., 2]
        keep = (depth_c >= view.near).all(axis=-1)      # (K, F)
        xy = view.camera_to_pixels(p.reshape(-1, 3)).reshape(k, f, n, 2)
        if closed:
            x, y = xy[..., 0], xy[..., 1]
            area = (x * np.roll(y, -1, axis=-1) - np.roll(x, -1, axis=-1) * y).sum(axis=-1)
            keep &= area * det[:, None] < 0.0        # counter-clockwise seen from outside; y is down
        if not keep.any():
            return
        depth = depth_c.mean(axis=-1)[keep]
        cols = np.broadcast_to(colours[:, None, :], (k, f, 4))[keep]
        filled = np.full(len(depth), not transparent)
        out.append((depth, xy[keep], cols, filled))

    @staticmethod
    def _paint(d: Drawing, faces, segs) -> None:
        """Faces and segments far to near; consecutive segments of one colour merged."""
        items = []
        for depths, p, cols, filled in faces:
            for i in range(len(depths)):
                items.append((depths[i], 0, p[i], cols[i], filled[i]))
        for depths, p, cols in segs:
            for i in range(len(depths)):
                items.append((depths[i], 1, p[i], cols[i], False))
        items.sort(key=lambda e: -e[0])
        bg = d.background
        run: list = []
        run_colour = None
        for _, kind, p, col, filled in items:
            col = tuple(col.tolist())
            if kind == 1:
                if run and col != run_colour:
                    d.items.append(("lines", np.array(run), run_colour))
                    run = []
                run.append(p)
                run_colour = col
                continue
            if run:
                d.items.append(("lines", np.array(run), run_colour))
                run = []
            d.items.append(("face", p, col, bg if filled else None))
        if run:
            d.items.append(("lines", np.array(run), run_colour))

    # ---------------------------------------------------------------- output
    def svg(self, realisation) -> str:
        """The drawing of a realisation as an SVG document."""
        d = self.drawing(realisation)
        w, h = d.width, d.height
        out = [f'<svg xmlns="http://www.w3.org/2000/svg" width="{w}" height="{h}" viewBox="0 0 {w} {h}">\n',
               f'<rect width="{w}" height="{h}" fill="{_hex(d.background)}"/>\n',
               f'<g fill="none" stroke-width="{_num(d.stroke_width)}" stroke-linecap="round" '
               f'stroke-linejoin="round">\n']
        for item in d.items:
            if item[0] == "lines":
                _, segs, col = item
                path = "".join(f"M{_num(a[0])} {_num(a[1])}L{_num(b[0])} {_num(b[1])}" for a, b in segs)
                out.append(f'<path stroke="{_hex(col)}"{_opacity(col)} d="{path}"/>\n')
            else:
                _, pts, col, fill = item
                path = "M" + "L".join(f"{_num(x)} {_num(y)}" for x, y in pts) + "Z"
                fill_attr = f' fill="{_hex(fill)}"' if fill is not None else ""
                out.append(f'<path{fill_attr} stroke="{_hex(col)}"{_opacity(col)} d="{path}"/>\n')
        out.append("</g>\n</svg>\n")
        return "".join(out)

    def write(self, realisation, path: str | os.PathLike) -> None:
        """Write the SVG drawing of a realisation to `path`, atomically."""
        write_atomic(path, self.svg(realisation))

    def render(self, realisation) -> np.ndarray:
        """The drawing rasterised with Pillow (supersampled 2x): an (H, W, 3) uint8 array."""
        from PIL import Image, ImageDraw

        d = self.drawing(realisation)
        s = SUPERSAMPLE
        bg = tuple(int(round(c * 255)) for c in d.background)
        img = Image.new("RGB", (d.width * s, d.height * s), bg)
        draw = ImageDraw.Draw(img)
        width = max(1, int(round(d.stroke_width * s)))

        def ink(col):   # opacity mixed with the background (ImageDraw does not blend)
            a = float(col[3])
            return tuple(int(round((c * a + b / 255.0 * (1.0 - a)) * 255)) for c, b in zip(col[:3], bg))

        for item in d.items:
            if item[0] == "lines":
                _, segs, col = item
                c = ink(col)
                for a, b in (segs * s).tolist():
                    draw.line([tuple(a), tuple(b)], fill=c, width=width)
            else:
                _, pts, col, fill = item
                xy = [tuple(p) for p in (pts * s).tolist()]
                if fill is not None:
                    draw.polygon(xy, fill=bg)
                draw.line(xy + [xy[0]], fill=ink(col), width=width, joint="curve")
        img = img.reduce(s)
        return np.asarray(img, dtype=np.uint8).copy()


def _opacity(col) -> str:
    a = float(col[3])
    return "" if a >= 1.0 else f' stroke-opacity="{_num(a)}"'
