"""Lights for renderers: the scene's point, directional and ambient lights, or a default rig.

Each light's colour is its `colour` attribute (white when it has none) times
its intensity. A `pointlight` shines from its world position in every
direction, without fall-off (so a scene's brightness does not depend on its
scale); a `dirlight` shines along its local −Z; an `ambient` light lights
every surface evenly. A scene with no light at all gets the default rig: a
key light shining from above, left and behind the camera (so whatever the
camera sees is lit from the front), a weaker fill light from its right, and a
soft ambient light. A scene with any
light of its own is lit by its lights alone.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

KEY_INTENSITY, FILL_INTENSITY, AMBIENT_INTENSITY = 0.8, 0.25, 0.2
KEY_FROM = np.array([-0.5, 0.6, 0.6])     # towards the key light, in camera coordinates
FILL_FROM = np.array([0.9, 0.0, 0.45])    # towards the fill light


@dataclass(frozen=True)
class Light:
    """One light: kind ("point", "dir" or "ambient"), colour (r, g, b, times intensity),
    position (point lights) and direction (the way a dirlight's rays travel), in world space."""

    kind: str
    colour: tuple[float, float, float]
    position: tuple[float, float, float] = (0.0, 0.0, 0.0)
    direction: tuple[float, float, float] = (0.0, 0.0, -1.0)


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
        colour = tuple(float(c) * intensity for c in tint)
        m = np.asarray(placed.world_matrix, dtype=np.float64)
        direction = -m[:3, 2]
        n = float(np.linalg.norm(direction))
        direction = direction / n if n > 1e-12 else np.array([0.0, 0.0, -1.0])
        lights.append(Light(kind, colour, tuple(m[:3, 3].tolist()), tuple(direction.tolist())))
    return lights


def default_rig(right, up, back) -> list[Light]:
    """The default lights for a camera with these world axes: a key light from above left behind
    it, a weaker fill from its right, a soft ambient."""
    def towards(v):
        t = v[0] * right + v[1] * up + v[2] * back
        return tuple((-t / np.linalg.norm(t)).tolist())

    k, f, a = KEY_INTENSITY, FILL_INTENSITY, AMBIENT_INTENSITY
    return [Light("dir", (k, k, k), direction=towards(KEY_FROM)),
            Light("dir", (f, f, f), direction=towards(FILL_FROM)), Light("ambient", (a, a, a))]


def scene_lights(realisation, view) -> list[Light]:
    """The lights of a realisation, or the default rig (placed for `view`) when it has none."""
    return placed_lights(realisation) or default_rig(view.right, view.up, -view.forward)
