"""Lights for renderers: the scene's point, directional and ambient lights, or the default rig.

In: a realisation (its light records, their world matrices and attributes)
and the view. Out: `Light`s in world space, colours in linear light (a
light's `colour` attribute is sRGB as written, converted by `charli.colour`,
then times its intensity). A `pointlight` shines from its world position in
every direction, without fall-off (so a scene's brightness does not depend on
its scale); a `dirlight` shines along its local −Z; an `ambient` light lights
every surface evenly. A scene with no light at all gets the default rig of
`look.py` (key, fill and rim placed relative to the camera, and a hemisphere
ambient); a scene with any light of its own is lit by its lights alone.
One light casts shadows: the rig's key, or the scene's brightest point or
directional light.
"""

from __future__ import annotations

from dataclasses import dataclass, replace

import numpy as np

from ..colour import srgb_to_linear_rgb
from .look import GROUND, SKY, rig_directions


@dataclass(frozen=True)
class Light:
    """One light: kind ("point", "dir", "ambient" or "hemisphere"), colour (linear r, g, b, times
    intensity; a hemisphere's from the sky), position (point lights) and direction (the way a
    dirlight's rays travel), in world space; `ground` is a hemisphere's colour from below;
    `shadows` whether it casts them."""

    kind: str
    colour: tuple[float, float, float]
    position: tuple[float, float, float] = (0.0, 0.0, 0.0)
    direction: tuple[float, float, float] = (0.0, 0.0, -1.0)
    ground: tuple[float, float, float] = (0.0, 0.0, 0.0)
    shadows: bool = False
    name: str = ""


_KINDS = {"pointlight": "point", "dirlight": "dir", "ambient": "ambient"}


def placed_lights(realisation) -> list[Light]:
    """The lights of a realisation in world space (cameras' and shapes' records left out)."""
    lights = []
    for placed in realisation.lights:
        kind = _KINDS.get(placed.name)
        if kind is None:
            continue
        intensity = float(placed.params[0]) if placed.params else 1.0
        tint = placed.attributes.get("colour", (1.0, 1.0, 1.0)) if placed.attributes else (1.0, 1.0, 1.0)
        colour = tuple(c * intensity for c in srgb_to_linear_rgb(tint))
        m = np.asarray(placed.world_matrix, dtype=np.float64)
        direction = -m[:3, 2]
        n = float(np.linalg.norm(direction))
        direction = direction / n if n > 1e-12 else np.array([0.0, 0.0, -1.0])
        lights.append(Light(kind, colour, tuple(m[:3, 3].tolist()), tuple(direction.tolist()), name=placed.name))
    casters = [i for i, light in enumerate(lights) if light.kind in ("point", "dir")]
    if casters:
        i = max(casters, key=lambda j: sum(lights[j].colour))   # the brightest casts the shadows
        lights[i] = replace(lights[i], shadows=True)
    return lights


def default_rig(right, up, back) -> list[Light]:
    """The default lights for a camera with these world axes (`look.RIG`): key (casting the
    shadows), fill and rim, and the hemisphere ambient."""
    rig = [Light("dir", light.colour, direction=tuple(d.tolist()), shadows=light.shadows, name=light.name)
           for light, d in rig_directions(right, up, back)]
    return rig + [Light("hemisphere", SKY, ground=GROUND, name="hemisphere")]


def without_hemisphere(lights: list[Light]) -> list[Light]:
    """The lights with a hemisphere ambient replaced by an even ambient light of its mean colour
    (for formats that know only even ambient light)."""
    return [Light("ambient", tuple((np.asarray(light.colour) + np.asarray(light.ground)) / 2.0), name=light.name)
            if light.kind == "hemisphere" else light for light in lights]


def scene_lights(realisation, view) -> list[Light]:
    """The lights of a realisation, or the default rig (placed for `view`) when it has none."""
    return placed_lights(realisation) or default_rig(view.right, view.up, -view.forward)
