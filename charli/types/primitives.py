"""The shipped primitives: evaluated arguments and build settings in, `Geometry` out.

In: a primitive's evaluated arguments (floats, `(x, y, z)` tuples, strings,
with defaults already filled in by the kernel) and the kernel's
`BuildSettings` (`resolution`, `base_dir`). Out: a `Geometry` in local
coordinates, or None for cameras and lights, whose placement is their world
matrix.

Conventions shared by every surface built here:

- vertices are an (N, 3) float64 array, made read-only: a built geometry is
  cached and shared between frames, so an operation that changes it must copy;
- vertices are welded: faces that meet share their vertex indices, so every
  closed solid is watertight as built (and a mesh operation can move a
  corner without tearing the surface);
- faces are tuples of 0-based vertex indices, counter-clockwise seen from
  outside (the right-hand rule gives the outward normal); quads stay quads
  and the caps of cylinders and cones are single polygons, since a renderer
  or a cast triangulates when it needs to (`Geometry.triangles`);
- round things go around the Y axis, counter-clockwise seen from above,
  starting on +X, with `settings.resolution` segments around (at least 3).
"""

from __future__ import annotations

import math
import os

import numpy as np

from ..errors import CharliEvaluationError, CharliFileError
from .base import BuildSettings, Geometry, Param, Primitive

MAX_GRID_CELLS = 1_000_000
"""The largest `grid` (nx × nz) built; beyond it a script would exhaust memory."""


# -- helpers --------------------------------------------------------------------------------
def _geometry(vertices: np.ndarray, faces=(), lines=()) -> Geometry:
    """A Geometry with float64, contiguous, read-only vertices."""
    v = np.ascontiguousarray(vertices, dtype=np.float64).reshape(-1, 3)
    v.flags.writeable = False
    return Geometry(vertices=v, faces=faces, lines=lines)


def _tuples(indices: np.ndarray) -> tuple[tuple[int, ...], ...]:
    """The rows of an integer array as a tuple of int tuples (the `Geometry.faces` form)."""
    return tuple(map(tuple, indices.tolist()))


def _segments(settings: BuildSettings, minimum: int = 3) -> int:
    return max(minimum, int(settings.resolution))


def _circle(n: int) -> tuple[np.ndarray, np.ndarray]:
    """cos θ and −sin θ for n angles around +Y (counter-clockwise seen from above)."""
    theta = np.arange(n) * (2.0 * math.pi / n)
    return np.cos(theta), -np.sin(theta)


def _count(value: float, what: str) -> int:
    """A cell count from a number: rounded to the nearest integer, at least 1."""
    try:
        n = int(round(value))
    except (ValueError, OverflowError):
        raise CharliEvaluationError(f"{what} must be a finite number, not {value!r}") from None
    if n < 1:
        raise CharliEvaluationError(f"{what} must be at least 1, not {value:g}")
    return n


# -- lines ----------------------------------------------------------------------------------
class Line(Primitive):
    """A straight line segment between two points.

    line(<a>, <b>): the two end points, in local coordinates.
    """

    name = "line"
    thesis = "§3.3"
    example = "line(<0, 0, 0>, <1, 2, 0>);"
    role = "line"
    params = (Param("a", "point", unit="scene units"), Param("b", "point", unit="scene units"))

    def build(self, args: tuple, settings: BuildSettings) -> Geometry:
        return _geometry(np.array(args, dtype=np.float64), lines=((0, 1),))


class Polyline(Primitive):
    """A chain of line segments through two or more points, in order.

    polyline(<p1>, <p2>, ...): the points; the chain is open (add the first
    point again at the end to close it).
    """

    name = "polyline"
    example = "polyline(<0, 0, 0>, <1, 1, 0>, <2, 0, 0>, <3, 1, 0>);"
    role = "line"
    params = (Param("points", "point", variadic=True, minimum=2, unit="scene units"),)

    def build(self, args: tuple, settings: BuildSettings) -> Geometry:
        return _geometry(np.array(args, dtype=np.float64), lines=(tuple(range(len(args))),))


# -- surfaces -------------------------------------------------------------------------------
class Polygon(Primitive):
    """One flat face through three or more points.

    polygon(<p1>, <p2>, <p3>, ...): the corners in order; the face is seen
    from the side where they run counter-clockwise (the right-hand rule gives
    its normal). The points should lie in one plane and make a convex or at
    least simple outline.
    """

    name = "polygon"
    thesis = "§3.3"
    example = "polygon(<0, 0, 0>, <1, 0, 0>, <0.5, 0.66, 0.66>) scale(0.4, 2, 1);"
    params = (Param("points", "point", variadic=True, minimum=3, unit="scene units"),)

    def build(self, args: tuple, settings: BuildSettings) -> Geometry:
        return _geometry(np.array(args, dtype=np.float64), faces=(tuple(range(len(args))),))


class Cube(Primitive):
    """A cube centred on the origin, its edges along the axes.

    cube(size): the length of an edge (default 1), so it spans −size/2 to
    size/2 on each axis. Built as 8 shared corners and 6 square faces.
    """

    name = "cube"
    thesis = "§3.3"
    example = "cube(1) scale(0.3, 1, 0.3) translatey(-0.5);"
    params = (Param("size", default=1.0, low=0.0, unit="scene units"),)

    # corner i has x, y, z = bits 0, 1, 2 of i (0 is −, 1 is +)
    _CORNERS = ((np.arange(8)[:, None] >> np.arange(3)) & 1) * 2.0 - 1.0
    _CORNERS.flags.writeable = False
    _FACES = ((5, 1, 3, 7), (0, 4, 6, 2),   # +X, −X
              (6, 7, 3, 2), (0, 1, 5, 4),   # +Y, −Y
              (4, 5, 7, 6), (1, 0, 2, 3))   # +Z, −Z

    def build(self, args: tuple, settings: BuildSettings) -> Geometry:
        return _geometry(self._CORNERS * (args[0] / 2.0), faces=self._FACES)


class Sphere(Primitive):
    """A sphere centred on the origin.

    sphere(r): the radius (default 1). A latitude–longitude mesh with the
    poles on the Y axis: `resolution` segments around and resolution // 2
    rings from pole to pole (at least 3 and 2), quads between the rings and
    triangles at the poles, one shared vertex at each pole.
    """

    name = "sphere"
    example = "sphere(0.5) translatey(0.5);"
    params = (Param("r", default=1.0, low=0.0, unit="scene units"),)

    def build(self, args: tuple, settings: BuildSettings) -> Geometry:
        r = args[0]
        n = _segments(settings)
        rings = max(2, n // 2)
        phi = np.arange(1, rings) * (math.pi / rings)  # polar angle from +Y, poles excluded
        c, s = _circle(n)
        ring_r = r * np.sin(phi)[:, None]
        heights = np.broadcast_to(r * np.cos(phi)[:, None], (rings - 1, n))
        body = np.stack([ring_r * c, heights, ring_r * s], axis=-1).reshape(-1, 3)
        vertices = np.concatenate([[(0.0, r, 0.0)], body, [(0.0, -r, 0.0)]])
        bottom = len(vertices) - 1
        j = np.arange(n)
        jn = (j + 1) % n
        top_fan = np.stack([np.zeros(n, dtype=np.int64), 1 + j, 1 + jn], axis=1)
        upper = 1 + np.arange(rings - 2)[:, None] * n  # first index of each ring but the last
        lower = upper + n
        bands = np.stack([lower + j, lower + jn, upper + jn, upper + j], axis=-1).reshape(-1, 4)
        last = 1 + (rings - 2) * n
        bottom_fan = np.stack([np.full(n, bottom), last + jn, last + j], axis=1)
        return _geometry(vertices, faces=_tuples(top_fan) + _tuples(bands) + _tuples(bottom_fan))


class Cylinder(Primitive):
    """A closed cylinder standing on the Y axis, centred on the origin.

    cylinder(r, h): the radius (default 1) and the height (default 1); it
    spans y = −h/2 to h/2, so `cylinder(r, h) translatey(h/2)` stands on
    y = 0. Built as `resolution` side quads and two flat caps, each cap one
    polygon through its ring of vertices.
    """

    name = "cylinder"
    example = "cylinder(0.25, 2) translatey(1);"
    params = (Param("r", default=1.0, low=0.0, unit="scene units"), Param("h", default=1.0, low=0.0, unit="scene units"))

    def build(self, args: tuple, settings: BuildSettings) -> Geometry:
        r, h = args
        n = _segments(settings)
        c, s = _circle(n)
        ring = np.stack([r * c, np.zeros(n), r * s], axis=1)
        vertices = np.concatenate([ring, ring]) + np.repeat([[0.0, -h / 2.0, 0.0], [0.0, h / 2.0, 0.0]], n, axis=0)
        j = np.arange(n)
        jn = (j + 1) % n
        sides = np.stack([j, jn, n + jn, n + j], axis=1)
        top = tuple(range(n, 2 * n))
        bottom = (0, *range(n - 1, 0, -1))
        return _geometry(vertices, faces=_tuples(sides) + (top, bottom))


class Cone(Primitive):
    """A closed cone on the Y axis, centred on the origin, pointing up.

    cone(r, h): the radius of the base (default 1) and the height (default
    1); the base is at y = −h/2 and the apex at y = h/2, so it fits the same
    box as `cylinder(r, h)`. Built as `resolution` triangles meeting at one
    apex vertex and a flat base, one polygon.
    """

    name = "cone"
    example = "cone(0.5, 1) colour(0.9, 0.5, 0.1);"
    params = (Param("r", default=1.0, low=0.0, unit="scene units"), Param("h", default=1.0, low=0.0, unit="scene units"))

    def build(self, args: tuple, settings: BuildSettings) -> Geometry:
        r, h = args
        n = _segments(settings)
        c, s = _circle(n)
        base = np.stack([r * c, np.full(n, -h / 2.0), r * s], axis=1)
        vertices = np.concatenate([base, [(0.0, h / 2.0, 0.0)]])
        j = np.arange(n)
        sides = np.stack([j, (j + 1) % n, np.full(n, n)], axis=1)
        return _geometry(vertices, faces=_tuples(sides) + ((0, *range(n - 1, 0, -1)),))


class Torus(Primitive):
    """A ring-shaped torus lying in the XZ plane, around the Y axis.

    torus(R, r): R is the distance from the centre to the middle of the tube
    (default 1), r the radius of the tube (default 0.25). Built as quads:
    `resolution` segments around the ring and resolution // 2 (at least 3)
    around the tube.
    """

    name = "torus"
    example = "torus(1, 0.2) rotatex(90);"
    params = (Param("R", default=1.0, low=0.0, unit="scene units"), Param("r", default=0.25, low=0.0, unit="scene units"))

    def build(self, args: tuple, settings: BuildSettings) -> Geometry:
        big, small = args
        n = _segments(settings)
        m = max(3, n // 2)
        c, s = _circle(n)  # around the ring, about +Y
        psi = np.arange(m) * (2.0 * math.pi / m)  # around the tube, from the outer equator upwards
        radial = big + small * np.cos(psi)  # (m,)
        vertices = np.stack([c[:, None] * radial, np.broadcast_to(small * np.sin(psi), (n, m)),
                             s[:, None] * radial], axis=-1).reshape(-1, 3)
        i = np.arange(n)[:, None]
        inext = (i + 1) % n
        j = np.arange(m)[None, :]
        jn = (j + 1) % m
        quads = np.stack([i * m + j, inext * m + j, inext * m + jn, i * m + jn], axis=-1).reshape(-1, 4)
        return _geometry(vertices, faces=_tuples(quads))


class Grid(Primitive):
    """A flat rectangular grid of square cells in the XZ plane (y = 0), centred.

    grid(nx, nz, size): nx cells along X and nz along Z (default 10 each,
    rounded to whole numbers, at least 1, at most 1,000,000 cells in all),
    each size × size scene units (default 1); the grid spans −nx·size/2 to
    nx·size/2 on X, likewise on Z. Built as (nx+1)·(nz+1) shared vertices and
    nx·nz quads facing +Y; vertex k·(nx+1)+i is at column i, row k, from −X
    and −Z. Cast it to a mesh to pull hills out of it.
    """

    name = "grid"
    thesis = "§3.3"
    example = "grid(20, 20, 0.5) cast to mesh select(<0, 0, 0>) range(3) pull(1);"
    params = (Param("nx", default=10.0, low=1.0, unit="cells"), Param("nz", default=10.0, low=1.0, unit="cells"),
              Param("size", default=1.0, low=0.0, unit="scene units"))

    def build(self, args: tuple, settings: BuildSettings) -> Geometry:
        nx, nz = _count(args[0], "grid's nx"), _count(args[1], "grid's nz")
        if nx * nz > MAX_GRID_CELLS:
            raise CharliEvaluationError(f"grid of {nx} x {nz} cells is larger than the limit of "
                                        f"{MAX_GRID_CELLS:,} cells")
        size = args[2]
        xs, zs = np.meshgrid((np.arange(nx + 1) - nx / 2.0) * size, (np.arange(nz + 1) - nz / 2.0) * size)
        vertices = np.stack([xs, np.zeros_like(xs), zs], axis=-1).reshape(-1, 3)
        a = (np.arange(nz)[:, None] * (nx + 1) + np.arange(nx)[None, :]).reshape(-1)
        quads = np.stack([a, a + nx + 1, a + nx + 2, a + 1], axis=1)
        return _geometry(vertices, faces=_tuples(quads))


class Mesh(Primitive):
    """A polygon mesh read from a file.

    mesh("file.obj", "node"): the file, relative to the script's folder (or
    absolute), judged by its extension: Wavefront OBJ, PLY, OFF, STL, glTF or
    GLB. Faces stay the polygons the file has (OBJ, PLY and OFF faces of any
    size; STL and glTF are triangles), vertex colours are kept, vertices at
    the same position are welded, in the file's order otherwise; materials and
    texture coordinates are ignored. Of a glTF file, the whole scene comes in
    as one mesh, each node's mesh placed; name a node (the optional second
    argument) for that node's mesh alone, in its own coordinates (`include
    "file.glb";` makes a model of the whole node hierarchy). A file is parsed
    once per kernel for the same contents (it is read again, and parsed again
    only if it changed, when the mesh is rebuilt).
    """

    name = "mesh"
    thesis = "§3.3"
    example = 'mesh("tetrahedron.obj") scalexyz(2);'
    params = (Param("file", "string"), Param("node", "string", default=""))

    def build(self, args: tuple, settings: BuildSettings) -> Geometry:
        from .assets import Assets
        from .meshfiles import read_mesh

        file, node = args[0], (args[1] if len(args) > 1 else "")
        path = os.path.join(settings.base_dir, file)  # an absolute name stays itself
        assets = settings.assets if settings.assets is not None else Assets()
        if not assets.exists(path):
            raise CharliFileError(f"cannot read mesh {file!r}: no such file ({os.path.abspath(path)})")
        try:
            data = assets.parsed(path, lambda contents, p: read_mesh(contents, p, node), node)
        except OSError as exc:
            raise CharliFileError(f"cannot read mesh {file!r}: {exc.strerror or exc}") from None
        except CharliFileError as err:
            raise CharliFileError(err.message) from None   # (placed at the statement by the kernel)
        g = Geometry.from_polygons(data.vertices, data.offsets, data.indices)
        g.colours = data.colours
        return g


# -- cameras and lights ---------------------------------------------------------------------
class Camera(Primitive):
    """A camera, placed by its transforms (e.g. `lookat`).

    camera(fov): the vertical field of view in degrees (default 45, between 0
    and 180). It looks down its local −Z with its local +Y up, from its local
    origin. It has no geometry; the realisation lists it with its world matrix.
    """

    name = "camera"
    thesis = "§3.4.3"
    example = """\
camera(40) lookat(<0, 2, 8>, <0, 0, 0>);
cube(1);
"""
    role = "camera"
    params = (Param("fov", default=45.0, low=0.0, high=180.0, unit="degrees"),)

    def build(self, args: tuple, settings: BuildSettings) -> None:
        return None


class PointLight(Primitive):
    """A light at a point, shining equally in all directions.

    pointlight(intensity): the brightness (default 1; 0 is off, above 1 is
    brighter than full). It sits at its local origin, placed by its transforms.
    """

    name = "pointlight"
    thesis = "§3.4.3"
    example = """\
pointlight(1.5) translate(2, 4, 3);
sphere(1);
"""
    role = "light"
    params = (Param("intensity", default=1.0, low=0.0),)

    def build(self, args: tuple, settings: BuildSettings) -> None:
        return None


class DirLight(Primitive):
    """A distant light whose rays are parallel, like the sun.

    dirlight(intensity): the brightness (default 1). The rays travel along
    its local −Z (turn it with rotations or `lookat`); its position does not
    matter.
    """

    name = "dirlight"
    thesis = "§3.4.3"
    example = """\
dirlight(0.8) lookat(<1, 3, 2>, <0, 0, 0>);
cube(1);
"""
    role = "light"
    params = (Param("intensity", default=1.0, low=0.0),)

    def build(self, args: tuple, settings: BuildSettings) -> None:
        return None


class Ambient(Primitive):
    """Light that reaches every surface equally from everywhere.

    ambient(intensity): the brightness (default 0.2), so shadowed sides are
    not black. Its position and direction do not matter.
    """

    name = "ambient"
    thesis = "§3.4.3"
    example = """\
ambient(0.3);
cube(1);
"""
    role = "light"
    params = (Param("intensity", default=0.2, low=0.0),)

    def build(self, args: tuple, settings: BuildSettings) -> None:
        return None


SHIPPED: tuple[type[Primitive], ...] = (
    Line, Polyline, Polygon, Cube, Sphere, Cylinder, Cone, Torus, Grid, Mesh,
    Camera, PointLight, DirLight, Ambient,
)
