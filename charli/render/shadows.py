"""Where shadow maps look from, and where the ground goes: a light and the scene's box in, matrices out.

`shadow_view(light, lo, hi, ground_y)` is the view-projection matrix of the
shadow-casting light's depth map (OpenGL conventions) fitted around the
scene's box (lo, hi) and, when there is a ground, the part of it the box's
shadow falls on: an orthographic box along a directional light's rays, a
perspective frustum from a point light towards the scene (None for a point
light inside the scene, which a single map cannot cover). With the world size
of one texel, which sets the normal offset that keeps surfaces from
shadowing themselves. `ground_plane(lo, hi)` is the ground's centre and half
size under the box. `poisson_taps(n)` are the filter's sample offsets.
"""

from __future__ import annotations

import math
from typing import NamedTuple

import numpy as np

from ..types.transforms import look_at


class ShadowView(NamedTuple):
    matrix: np.ndarray      # (4, 4) world to the map's clip coordinates
    texel: float            # world size of one texel, about the scene's middle
    towards: np.ndarray     # towards the light, from the scene's centre


def _corners(lo, hi) -> np.ndarray:
    return np.array([[hi[0] if i & 1 else lo[0], hi[1] if i & 2 else lo[1], hi[2] if i & 4 else lo[2]]
                     for i in range(8)], dtype=np.float64)


def _ortho(l, r, b, t, n, f) -> np.ndarray:
    m = np.eye(4)
    m[0, 0], m[1, 1], m[2, 2] = 2.0 / (r - l), 2.0 / (t - b), -2.0 / (f - n)
    m[0, 3], m[1, 3], m[2, 3] = -(r + l) / (r - l), -(t + b) / (t - b), -(f + n) / (f - n)
    return m


def _perspective(fov_rad, near, far) -> np.ndarray:
    f = 1.0 / math.tan(fov_rad / 2.0)
    m = np.zeros((4, 4))
    m[0, 0] = m[1, 1] = f
    m[2, 2] = (far + near) / (near - far)
    m[2, 3] = 2.0 * far * near / (near - far)
    m[3, 2] = -1.0
    return m


def _receivers(lo, hi, direction, ground_y) -> np.ndarray:
    """The box's corners and, with a ground, where they throw their shadows on it."""
    pts = _corners(lo, hi)
    if ground_y is not None and direction[1] < -1e-3:
        t = (ground_y - pts[:, 1]) / direction[1]
        pts = np.concatenate([pts, pts + t[:, None] * direction])
    return pts


def shadow_view(light, lo, hi, size: int, ground_y: float | None = None) -> ShadowView | None:
    """The shadow map's view of the box (lo, hi) from `light` (a `lights.Light`), or None."""
    lo, hi = np.asarray(lo, dtype=np.float64), np.asarray(hi, dtype=np.float64)
    centre = (lo + hi) / 2.0
    radius = max(float(np.linalg.norm(hi - lo)) / 2.0, 1e-6)
    if light.kind == "dir":
        d = np.asarray(light.direction, dtype=np.float64)
        d = d / max(float(np.linalg.norm(d)), 1e-12)
        pts = _receivers(lo, hi, d, ground_y)
        eye = centre - d * (radius * 2.0 + 1.0)
        up = (0.0, 1.0, 0.0) if abs(d[1]) < 0.99 else (0.0, 0.0, 1.0)
        view = np.linalg.inv(look_at(eye, centre, up))
        p = pts @ view[:3, :3].T + view[:3, 3]
        (x0, y0), (x1, y1) = p[:, :2].min(axis=0), p[:, :2].max(axis=0)
        pad = 0.02 * max(x1 - x0, y1 - y0, 1e-6)
        x0, y0, x1, y1 = x0 - pad, y0 - pad, x1 + pad, y1 + pad
        near, far = max(float(-p[:, 2].max()) - pad, 1e-6), float(-p[:, 2].min()) + pad
        proj = _ortho(x0, x1, y0, y1, near, far)
        return ShadowView(proj @ view, max(x1 - x0, y1 - y0) / size, -d)
    if light.kind == "point":
        pos = np.asarray(light.position, dtype=np.float64)
        pts = _corners(lo, hi)
        if ground_y is not None and pos[1] > ground_y:
            rays = pts - pos
            down = rays[:, 1] < -1e-9
            t = np.where(down, (ground_y - pos[1]) / np.where(down, rays[:, 1], -1.0), 0.0)
            pts = np.concatenate([pts, pos + rays[down] * t[down, None]])
        c = pts.mean(axis=0)
        r = float(np.linalg.norm(pts - c, axis=1).max())
        dist = float(np.linalg.norm(c - pos))
        if dist <= r * 1.02:
            return None
        up = (0.0, 1.0, 0.0) if abs((c - pos)[1]) < 0.99 * dist else (0.0, 0.0, 1.0)
        view = np.linalg.inv(look_at(pos, c, up))
        fov = 2.0 * math.asin(min(r / dist, 0.999)) * 1.04
        near, far = max(dist - r, dist * 1e-3), dist + r
        return ShadowView(_perspective(fov, near, far) @ view, 2.0 * dist * math.tan(fov / 2) / size,
                          (pos - centre) / max(float(np.linalg.norm(pos - centre)), 1e-12))
    return None


def ground_plane(lo, hi, reach: float) -> tuple[np.ndarray, float]:
    """(centre, half size) of the ground square: under the box's lowest point, a little below so
    that a floor of the scene's own wins, reaching `reach` of the box's size around its centre."""
    lo, hi = np.asarray(lo, dtype=np.float64), np.asarray(hi, dtype=np.float64)
    size = max(float((hi - lo).max()), 1e-6)
    centre = np.array([(lo[0] + hi[0]) / 2.0, lo[1] - 2e-3 * size, (lo[2] + hi[2]) / 2.0])
    return centre, reach * size * 1.5


def poisson_taps(n: int, radius: float) -> np.ndarray:
    """(n, 2) offsets of a filter's taps: a golden-angle spiral (evenly spread, no two alike) within
    `radius`."""
    i = np.arange(n, dtype=np.float64)
    r = radius * np.sqrt((i + 0.5) / n)
    a = i * math.pi * (3.0 - math.sqrt(5.0))
    return np.stack([r * np.cos(a), r * np.sin(a)], axis=1)
