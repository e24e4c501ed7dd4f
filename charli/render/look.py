"""The default look, as data: the light rig, shadows, occlusion, ground, line width, framing.

In: nothing but these settings (and, for the framing rule, a kernel and the
frames to render). Out: values the renderers read, so that the gl renderer,
the Mitsuba and POV-Ray renderers and the studio's viewport light, shade and
frame a scene alike. Every choice is overridable: a scene with any light of
its own is lit by its lights alone (`lights.scene_lights`); a `colour`,
`shininess` or `linewidth` attribute replaces the default for what it
applies to; a scene camera replaces the default framing; `Look` fields are
the renderers' options (`--shadows/--no-shadows`, `--ssao`, `--ground`).

The rig (when the scene has no light) is three directional lights placed
relative to the camera, the photographers' three-point lighting:

- **key**: warm white, from above, left and in front of the subject (behind
  the camera's left shoulder), the one that casts shadows;
- **fill**: cool and weak, from the camera's right at eye height, so that
  the key's shadow side is not black;
- **rim**: from behind and above, brightening the tops and backs of
  things so that their silhouettes stand off the background;

plus a hemisphere ambient: sky colour from above, ground colour from below,
so that faces turned away from every light still show their shape.
Intensities are in linear light; colours written in scripts are sRGB and
converted (`charli.colour`) before shading; pictures are written as sRGB.

Framing (`animation_points`, `animation_camera`): with no camera in the
scene, the default camera is fitted once to the union of the scene's extent
over every frame being rendered, so that moving things stay in the picture.
Each frame's extent is read cheaply: a frame the kernel patched in place
adds only the instances it moved or reshaped; a still scene is read once and
framed exactly as a single frame is. `FIT_FRAME` fits each frame alone.
"""

from __future__ import annotations

from dataclasses import dataclass, field, replace

import numpy as np

from ..kernel.extent import check_extent

# ------------------------------------------------------------------ the rig


@dataclass(frozen=True, slots=True)
class RigLight:
    """One light of the default rig: `towards` the light in camera coordinates (x right, y up,
    z back towards the viewer), `colour` (linear, times intensity), whether it casts shadows."""

    name: str
    towards: tuple[float, float, float]
    colour: tuple[float, float, float]
    shadows: bool = False


# calibrated on the default surface colour (0.8 sRGB, 0.60 linear): a face turned up reads about
# 0.85 sRGB (a ground plane stays off the white background), the three faces of a cube seen by the
# default camera read apart, a face in the key's shadow about 0.45
KEY = RigLight("key", (-0.45, 0.8, 0.6), (0.9, 0.86, 0.79), shadows=True)
FILL = RigLight("fill", (0.95, 0.1, 0.35), (0.16, 0.18, 0.23))
RIM = RigLight("rim", (0.0, 0.55, -0.85), (0.35, 0.35, 0.4))
SKY = (0.20, 0.22, 0.26)      # hemisphere ambient from above (linear)
GROUND = (0.07, 0.065, 0.06)  # ... and from below
RIG = (KEY, FILL, RIM)

# ------------------------------------------------------------------ shadows, occlusion, ground


@dataclass(frozen=True, slots=True)
class Shadows:
    """Shadow maps: `size` texels a side, percentage-closer filtered over `taps` samples spread
    `softness` texels around the lookup (soft edges), `bias` in texels along the light."""

    size: int = 1024
    taps: int = 6
    softness: float = 1.5
    bias: float = 1.5
    darkness: float = 1.0     # 1: the shadowed light is fully blocked


@dataclass(frozen=True, slots=True)
class Occlusion:
    """Screen-space ambient occlusion: `samples` a pixel within `radius` (a fraction of the
    scene's size), scaling the ambient light and the lights that cast no shadow (fill, rim) by
    up to `strength`."""

    samples: int = 12
    radius: float = 0.04
    strength: float = 0.9


@dataclass(frozen=True, slots=True)
class Ground:
    """A ground that only catches shadows: a plane under the scene's lowest point (over the
    whole animation), drawn in the background's colour, darkened where shadows fall by
    `darkness`, and fading out `reach` scene sizes from the scene's centre."""

    darkness: float = 0.55
    reach: float = 1.2


@dataclass(frozen=True, slots=True)
class Look:
    """The renderers' look options: shadows and the shadow-catching ground (on by default), SSAO
    (off by default: it costs a second geometry pass), and the line width in pixels at 720 lines
    (scaled with the picture's smaller side)."""

    shadows: Shadows | None = field(default_factory=Shadows)
    occlusion: Occlusion | None = None
    ground: Ground | None = field(default_factory=Ground)
    linewidth: float = 2.0

    def with_options(self, *, shadows: bool | None = None, ssao: bool | None = None,
                     ground: bool | None = None) -> "Look":
        """This look with features switched on (True), off (False) or left as they are (None)."""
        look = self
        if shadows is not None:
            look = replace(look, shadows=Shadows() if shadows else None)
        if ssao is not None:
            look = replace(look, occlusion=Occlusion() if ssao else None)
        if ground is not None:
            look = replace(look, ground=Ground() if ground else None)
        return look


DEFAULT = Look()
LINE_REFERENCE = 720          # linewidth(px) is in pixels of a picture 720 pixels high


def line_pixels(width: float, size: tuple[int, int]) -> float:
    """A `linewidth` (pixels at 720p) in pixels of a picture of `size` (w, h)."""
    return float(width) * min(size) / LINE_REFERENCE


def rig_directions(right, up, back) -> list[tuple[RigLight, np.ndarray]]:
    """Each rig light with the world direction its rays travel, for a camera with these axes."""
    out = []
    for light in RIG:
        t = light.towards[0] * np.asarray(right) + light.towards[1] * np.asarray(up) \
            + light.towards[2] * np.asarray(back)
        out.append((light, -t / np.linalg.norm(t)))
    return out


# ------------------------------------------------------------------ framing over the animation
FIT_ANIMATION, FIT_FRAME = "animation", "frame"
CAMERA_FITS = (FIT_ANIMATION, FIT_FRAME)
_REDUCE_AT = 4096   # points gathered before they are cut down to their hull's vertices


def animation_points(kernel, frames) -> np.ndarray | None:
    """The points that decide the default camera over `frames`: the hull vertices of the union of
    every instance's box at every frame; None when the scene has a camera of its own.

    A frame the kernel patched in place adds the boxes of the instances whose transform or
    geometry changed (the others are where they were); a rebuilt frame adds all of its boxes.
    """
    from .camera import hull_points
    from .scene import GeometryCache, layout, world_points

    cache = GeometryCache(keep=1 << 30)
    kept: list[np.ndarray] = []
    pending = reduced = 0
    seen = False
    for f in (frames if len(frames) else [0]):
        r = kernel.goto_frame(f)
        check_extent(r, kernel.description.source)  # (before fitting a camera to it)
        if r.cameras:
            return None
        known = r.known_changes()
        if seen and known is not None and not known.rebuilt:
            moved = [i for i, aspects in known.dirtied.items() if "transform" in aspects or "geometry" in aspects]
            if not moved:
                continue
            pts = _instance_points(r, moved, cache)
        else:
            pts = world_points(layout(r.prims, r.attributes(), cache).batches, r.world)
        seen = True
        if not len(pts):
            continue
        kept.append(pts[hull_points(pts)])
        pending += len(kept[-1])
        # cut down once the points gathered since outnumber those the last cut kept (a hull that
        # keeps every point, as for fewer than `camera.HULL_FROM`, is then not taken again and
        # again over a growing set: the work stays in proportion to the points)
        if pending > max(_REDUCE_AT, reduced) and len(kept) > 1:
            both = np.concatenate(kept)
            kept = [both[hull_points(both)]]
            pending, reduced = 0, len(kept[0])
    if not kept:
        return np.zeros((0, 3))
    pts = np.concatenate(kept)
    return pts[hull_points(pts)] if len(kept) > 1 else pts


def _instance_points(r, indices, cache) -> np.ndarray:
    """The world corners of the boxes of the drawable primitives at `indices` of a realisation
    (worked out a geometry at a time)."""
    from .scene import instance_corners

    world, prims = r.world, r.prims
    by_geometry: dict[int, tuple] = {}
    for i in indices:
        rec = prims[i]
        if rec.role not in ("surface", "line") or rec.data is None:
            continue
        got = by_geometry.get(id(rec.data))
        if got is None:
            got = by_geometry[id(rec.data)] = (rec.data, [])
        got[1].append(i)
    parts = [instance_corners(world[np.asarray(at)], cache.info(g).corners()).reshape(-1, 3)
             for g, at in by_geometry.values()]
    if not parts:
        return np.zeros((0, 3))
    pts = np.concatenate(parts)
    return pts[np.isfinite(pts).all(axis=1)]


def animation_camera(kernel, frames, size: tuple[int, int], fit: str = FIT_ANIMATION, ground: bool = False):
    """The default camera for rendering `frames` at `size`: fitted to the scene over all of them
    (`fit="animation"`), or None — the scene has a camera, or `fit="frame"` asks for each frame
    to be framed alone. With `ground` (a shadow-catching ground, shadows on) and the default rig
    (a scene without lights), the key's shadows on the ground are fitted in too."""
    from .camera import frame

    if fit == FIT_FRAME:
        return None
    pts = animation_points(kernel, frames)
    if pts is None or not len(pts):
        return None
    key = None
    if ground and not kernel.goto_frame(frames[0] if len(frames) else 0).lights:
        key = lambda right, up, back: rig_directions(right, up, back)[0][1]   # noqa: E731
    return frame(pts, size[0] / size[1], shadow_from=key)
