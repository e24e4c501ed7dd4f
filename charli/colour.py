"""Colour spaces: sRGB as people write colours, linear light as renderers shade.

In: colours as a script gives them (`colour(r, g, b)`, `hsv`), which are sRGB
components from 0 to 1. Out: the same colours in linear light, for shading and
for formats whose colours are linear by convention (glTF, USD, RIB), and back.

This is the one place the convention lives (DESIGN.md §8): colours written in a
script are sRGB; shading happens in linear light; pictures are written as sRGB.
The exporters follow it (docs/models.md, "Colour"): glTF (baseColorFactor,
COLOR_0, light colours), USD (displayColor, light colours) and RenderMan RIB
(Color, lightcolor) carry linear values, as those formats say; POV-Ray files
carry linear values under `assumed_gamma 1.0`, to be rendered with
`File_Gamma=sRGB`, so that they shade and write like `charli render`; OBJ's
MTL, which has no convention, keeps the script's values. A vertex colour read
from a mesh file is taken as sRGB, as files store display colours.
The transfer functions are IEC 61966-2-1's piecewise curves, not a 2.2 power.
Values outside [0, 1] are extended symmetrically (the sign kept), so that an
overshooting animation stays continuous rather than clamped.
"""

from __future__ import annotations

import numpy as np

# IEC 61966-2-1: the linear toe below these thresholds, a 2.4 power with an offset above
_ENCODED_TOE = 0.04045
_LINEAR_TOE = _ENCODED_TOE / 12.92  # 0.0031308049...: the toe's end in linear light, exactly where the
# encoded one maps to (the standard's rounded 0.0031308 would send 0.04045 up the other branch and back
# to 0.04044997)


def srgb_to_linear(c):
    """Linear-light components of sRGB components `c` (a float, a tuple or an array of any shape)."""
    a = np.asarray(c, dtype=np.float64)
    m = np.abs(a)
    out = np.where(m <= _ENCODED_TOE, m / 12.92, ((m + 0.055) / 1.055) ** 2.4)
    out = np.copysign(out, a)
    return float(out) if out.ndim == 0 else out


def linear_to_srgb(c):
    """sRGB components of linear-light components `c` (a float, a tuple or an array of any shape)."""
    a = np.asarray(c, dtype=np.float64)
    m = np.abs(a)
    out = np.where(m <= _LINEAR_TOE, m * 12.92, 1.055 * m ** (1.0 / 2.4) - 0.055)
    out = np.copysign(out, a)
    return float(out) if out.ndim == 0 else out


def srgb_to_linear_rgb(rgb) -> tuple[float, float, float]:
    """One (r, g, b) colour from sRGB to linear light, as a tuple of floats."""
    r, g, b = srgb_to_linear(np.asarray(rgb, dtype=np.float64)[:3])
    return (float(r), float(g), float(b))
