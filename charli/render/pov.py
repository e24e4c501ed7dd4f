"""The `pov` renderer: POV-Ray, when it is installed.

POV-Ray is a separate program (Debian package `povray`); without it this
renderer says so and names the package.
"""

from __future__ import annotations

import shutil

from ..errors import CharliError
from .base import CAMERAS_AND_LIGHTS, DEFAULT_BACKGROUND, DEFAULT_SIZE, LINES, SURFACES, Renderer


def povray_path() -> str | None:
    """The `povray` program's path, or None when it is not installed."""
    return shutil.which("povray")


class POVRenderer(Renderer):
    name = "pov"
    accepts = SURFACES | LINES | CAMERAS_AND_LIGHTS

    def __init__(self, size=DEFAULT_SIZE, background=DEFAULT_BACKGROUND, **options) -> None:
        super().__init__(size, background)
        if povray_path() is None:
            raise CharliError("the pov renderer needs POV-Ray, and `povray` is not installed",
                              hint="apt-get install povray, or use --renderer gl")
        self.camera = options.get("camera")

    def render(self, realisation):
        raise CharliError("rendering through POV-Ray is not available yet")
