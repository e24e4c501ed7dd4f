"""Cameras for renderers: the scene's camera, or a default one framing the scene.

A camera is a world matrix and a vertical field of view (DESIGN §2: it looks
down its local −Z with its local +Y up). `Camera.of(realisation)` is the
scene's first camera; `frame(points, aspect)` makes the default camera
for a scene without one: it looks at the scene from the front, a little
right and above (azimuth 30°, elevation 25°) — or straight
at a flat scene (from +Y at a scene flat in Y, as the thesis draws the H
fractal) — from just far enough that the corners of every instance's box
fit the picture with a small margin, centred. `View` adds the picture's size and the depth range: the view
and projection matrices (OpenGL conventions) and the projection of points to
pixels, shared by the `gl` and `svg` renderers.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ..types.transforms import look_at

DEFAULT_FOV = 45.0
MARGIN = 1.08            # the default camera leaves this much room around the scene's box
AZIMUTH, ELEVATION = 30.0, 25.0
RANGE_STEPS = 8          # depth ranges are rounded outwards to 2^(1/8) steps (`depth_range`)


@dataclass(frozen=True)
class Camera:
    """A camera: `matrix` (4x4, camera to world) and `fov` (vertical, in degrees); a default camera
    fitted to a scene keeps the box (lo, hi) it was fitted to as `extent` (renderers fit shadows
    and the ground to it, the same over an animation)."""

    matrix: np.ndarray
    fov: float = DEFAULT_FOV
    extent: tuple | None = None

    @classmethod
    def of(cls, realisation) -> "Camera | None":
        """The realisation's first camera, or None when it has none."""
        cams = realisation.cameras
        if not cams:
            return None
        cam = cams[0]
        fov = float(cam.params[0]) if cam.params else DEFAULT_FOV
        return cls(np.array(cam.world_matrix, dtype=np.float64), fov)

    @property
    def eye(self) -> np.ndarray:
        return self.matrix[:3, 3].copy()

    def basis(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """The camera's right, up and back (+Z) axes in world space, orthonormal."""
        m = self.matrix[:3, :3]
        back = _unit(m[:, 2], (0.0, 0.0, 1.0))
        up = m[:, 1] - back * float(np.dot(m[:, 1], back))
        up = _unit(up, _any_perpendicular(back))
        right = np.cross(up, back)
        return right, up, back


def _unit(v, fallback) -> np.ndarray:
    v = np.asarray(v, dtype=np.float64)
    n = float(np.linalg.norm(v))
    if not math.isfinite(n) or n < 1e-12:
        return np.asarray(fallback, dtype=np.float64)
    return v / n


def _any_perpendicular(v) -> np.ndarray:
    a = np.array([0.0, 1.0, 0.0]) if abs(v[1]) < 0.9 else np.array([1.0, 0.0, 0.0])
    return _unit(np.cross(v, a), (1.0, 0.0, 0.0))


def frame(points, aspect: float, fov: float = DEFAULT_FOV, shadow_from=None) -> Camera:
    """The default camera: every point of `points` (M, 3) seen, centred, with a small margin.

    The direction is chosen from the points' box (a 3/4 view, or straight at
    a flat scene); the distance is the least at which every point fits
    the picture with the margin, and the target is moved so that the points'
    picture is centred. shadow_from(right, up, back), given the camera's axes,
    is the direction of a light's rays: the shadows the points throw on a
    ground under their lowest are fitted in too.
    """
    pts = np.asarray(points, dtype=np.float64).reshape(-1, 3)
    if not len(pts):
        pts = np.array([[-1.0, -1.0, -1.0], [1.0, 1.0, 1.0]])
    lo, hi = pts.min(axis=0), pts.max(axis=0)
    extent = hi - lo
    size = float(extent.max())
    if not math.isfinite(size) or size < 1e-9:
        pts = np.concatenate([pts, [lo - 0.5, hi + 0.5]])
        lo, hi = lo - 0.5, hi + 0.5
        extent = hi - lo
        size = 1.0
    centre = (lo + hi) / 2.0
    flat = extent < 1e-6 * size
    if flat[1]:
        direction, up = np.array([0.0, 1.0, 0.0]), np.array([0.0, 0.0, -1.0])
    elif flat[2]:
        direction, up = np.array([0.0, 0.0, 1.0]), np.array([0.0, 1.0, 0.0])
    elif flat[0]:
        direction, up = np.array([1.0, 0.0, 0.0]), np.array([0.0, 1.0, 0.0])
    else:
        az, el = math.radians(AZIMUTH), math.radians(ELEVATION)
        direction = np.array([math.sin(az) * math.cos(el), math.sin(el), math.cos(az) * math.cos(el)])
        up = np.array([0.0, 1.0, 0.0])
    basis = look_at(centre + direction, centre, up)
    right, true_up, back = basis[:3, 0], basis[:3, 1], basis[:3, 2]
    if shadow_from is not None and not flat[1]:
        # where the points' shadows fall on a ground under them, seen too
        d = np.asarray(shadow_from(right, true_up, back), dtype=np.float64)
        if d[1] < -1e-3:
            t = (lo[1] - pts[:, 1]) / d[1]
            pts = np.concatenate([pts, pts + t[:, None] * d])
    pts = pts[_extreme_points(pts, right, true_up, back)]
    ty = math.tan(math.radians(fov) / 2.0)
    tx = ty * aspect

    # the points in the camera's axes, once: a fit at another target only shifts them (a W2 field's
    # 160,000 corners and shadows were projected anew by each of the three fits). Written out by
    # coordinate: a matrix product of so thin a matrix goes to BLAS, whose threads wait on a busy machine
    cx, cy, cz = np.ascontiguousarray(pts.T)
    px, py, pz = (cx * a[0] + cy * a[1] + cz * a[2] for a in (right, true_up, back))

    def fit(target):
        x, y, z = px - float(target @ right), py - float(target @ true_up), pz - float(target @ back)
        d = float(max((z + MARGIN * np.abs(x) / tx).max(), (z + MARGIN * np.abs(y) / ty).max()))
        d = max(d, float(z.max()) + 1e-3 * size)
        depth = np.maximum(d - z, 1e-9 * size)
        u, v = x / depth, y / depth
        return d, (u.max() + u.min()) / 2.0, (v.max() + v.min()) / 2.0

    target = centre
    for _ in range(2):   # centre the picture: move the target by the offset seen, then refit
        distance, du, dv = fit(target)
        target = target + (right * du + true_up * dv) * distance
    distance, _, _ = fit(target)
    return Camera(look_at(target + direction * distance, target, up), fov, (lo, hi))


# below this many points the fit reads them all: numpy does it sooner than scipy (Qhull) is imported
HULL_FROM = 1_000_000


def hull_points(pts: np.ndarray) -> np.ndarray:
    """Indices of the vertices of the points' convex hull: `frame` of them is `frame` of all the points
    (it reads their box and extremes, all reached at hull vertices). Points in a plane (the H
    fractal) are reduced in that plane; in other degenerate cases every point is kept."""
    if len(pts) <= HULL_FROM:
        return np.arange(len(pts))
    from scipy.spatial import ConvexHull, QhullError

    lo, hi = pts.min(axis=0), pts.max(axis=0)
    axes = np.flatnonzero(hi > lo)         # a coordinate the same for every point says nothing
    try:
        if len(axes) >= 2:
            return ConvexHull(pts[:, axes]).vertices
    except (QhullError, ValueError):
        pass
    if len(axes) <= 1:                     # on an axis-aligned line, or one point: its ends
        return np.unique(np.concatenate([pts.argmin(axis=0), pts.argmax(axis=0)]))
    return np.arange(len(pts))


def _extreme_points(pts: np.ndarray, right, up, back) -> np.ndarray:
    """Indices of the points that can decide `frame`'s fit: the vertices of the convex hulls of the
    points' (right, back) and (up, back) coordinates.

    The fit takes the maximum and minimum of linear and linear-fractional
    functions of those pairs, which are reached at hull vertices, and moving
    the target only translates the pairs; a million instances' corners come
    down to a few dozen points.
    """
    if len(pts) <= HULL_FROM:
        return np.arange(len(pts))
    from scipy.spatial import ConvexHull, QhullError

    p = pts @ np.stack([right, up, back], axis=1)
    keep = []
    for plane in (p[:, [0, 2]], p[:, [1, 2]]):
        try:
            keep.append(ConvexHull(plane).vertices)
        except (QhullError, ValueError):  # all on one line (or one point): its ends
            keep.append(np.concatenate([plane.argmin(axis=0), plane.argmax(axis=0)]))
    return np.unique(np.concatenate(keep))


class View:
    """A camera seen through a picture of `size` (w, h): view, projection, and projection to pixels.

    `near` and `far` bound the depth range; pass the scene's depth range
    (`depth_range`) so that nothing is clipped and depth precision is kept.
    """

    def __init__(self, camera: Camera, size: tuple[int, int], near: float = 0.1, far: float = 1000.0) -> None:
        self.camera = camera
        self.width, self.height = size
        self.aspect = self.width / self.height
        right, up, back = camera.basis()
        eye = camera.eye
        self.eye = eye
        self.forward = -back
        self.right, self.up = right, up
        view = np.eye(4)
        view[0, :3], view[1, :3], view[2, :3] = right, up, back
        view[:3, 3] = -view[:3, :3] @ eye
        self.view = view
        self.near, self.far = near, far
        f = 1.0 / math.tan(math.radians(min(max(camera.fov, 1e-3), 179.0)) / 2.0)
        self.focal = f
        proj = np.zeros((4, 4))
        proj[0, 0] = f / self.aspect
        proj[1, 1] = f
        proj[2, 2] = (far + near) / (near - far)
        proj[2, 3] = 2.0 * far * near / (near - far)
        proj[3, 2] = -1.0
        self.projection = proj
        self.view_projection = proj @ view

    def depth(self, points: np.ndarray) -> np.ndarray:
        """Distance in front of the camera (along its view direction) of world points (N, 3)."""
        return (np.asarray(points) - self.eye) @ self.forward

    def to_camera(self, points: np.ndarray) -> np.ndarray:
        """World points (N, 3) in camera coordinates (x right, y up, looking down −z)."""
        p = np.asarray(points, dtype=np.float64)
        return p @ self.view[:3, :3].T + self.view[:3, 3]

    def camera_to_pixels(self, cam: np.ndarray) -> np.ndarray:
        """Camera-space points (N, 3), in front of the camera, as pixel positions (N, 2), y down."""
        d = -cam[:, 2]
        s = self.focal / np.where(np.abs(d) < 1e-12, 1e-12, d)
        x = cam[:, 0] * s / self.aspect
        y = cam[:, 1] * s
        return np.stack([(x + 1.0) * 0.5 * self.width, (1.0 - y) * 0.5 * self.height], axis=1)


def depth_range(extent: tuple[float, float] | None) -> tuple[float, float]:
    """(near, far) clip distances around the (nearest, farthest) distances bounding spheres reach
    (`scene.depth_extent`), keeping 1:10,000 precision at worst, rounded outwards to steps of
    2^(1/8) (about 9%)."""
    if extent is None:
        return 0.1, 100.0
    far = extent[1]
    if not math.isfinite(far) or far <= 0.0:
        return 0.1, 100.0
    far *= 1.01
    near = extent[0] * 0.99
    near = max(near, far * 1e-4)
    if near >= far:
        near = far * 0.5
    # rounded outwards to steps of an eighth of a power of two: a range that does not change in
    # substance (a cube turning in place at the scene's edge) gives the same projection every frame,
    # so that a renderer can tell that the view stayed the same
    near = 2.0 ** (math.floor(math.log2(near) * RANGE_STEPS) / RANGE_STEPS)
    far = 2.0 ** (math.ceil(math.log2(far) * RANGE_STEPS) / RANGE_STEPS)
    return near, far


def view_for(realisation, size, batches, fallback: Camera | None = None, *, chunk: int | None = None) -> View:
    """The view of a realisation: its first camera, else `fallback`, else the default framing.

    batches: the realisation's drawable batches (`charli.render.scene.layout`),
    which give the default camera's box and the depth range (worked out `chunk` instances at a
    time, `scene.CHUNK` by default).
    """
    from .scene import CHUNK, depth_extent, world_points

    world = realisation.world
    camera = Camera.of(realisation) or fallback
    if camera is None:
        camera = frame(world_points(batches, world), size[0] / size[1])
    probe = View(camera, size)
    near, far = depth_range(depth_extent(batches, world, probe, chunk or CHUNK))
    return View(camera, size, near, far)
