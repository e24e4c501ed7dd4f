"""The renderer interface (thesis §3.5.3): a realisation in, an image out.

A renderer reads a `Realisation` (the records, their world matrices and
attributes, the cameras and lights) and returns the picture as an (H, W, 3)
uint8 array, top row first. It declares the primitive types it `accepts`,
and is given a realisation in which the kernel has cast every other type into
one of those (`kernel.realisation_for(renderer.accepts)`); a type it still
cannot read is a `CharliError` naming it.

    from charli.render import renderer_for
    with renderer_for("gl", size=(640, 360)) as r:
        kernel.goto_frame(12)
        pixels = r.render(kernel.realisation_for(r.accepts))

Renderers hold resources (a GL context, GPU buffers): `close()` frees them;
a renderer is also a context manager.
"""

from __future__ import annotations

from abc import ABC, abstractmethod
from typing import Any, Iterable

import numpy as np

from ..errors import CharliError

DEFAULT_SIZE = (1280, 720)
DEFAULT_BACKGROUND = (1.0, 1.0, 1.0)

# the shipped primitive types a renderer can read without a cast (soft objects, morphs and lathes
# build polygon meshes too)
SURFACES = frozenset({"polygon", "cube", "sphere", "cylinder", "cone", "torus", "grid", "mesh",
                      "morph", "lathe"})  # blobs are cast by the kernel: together, so they blend
LINES = frozenset({"line", "polyline"})
CAMERAS_AND_LIGHTS = frozenset({"camera", "pointlight", "dirlight", "ambient"})

MAX_SIZE = 16384


class Renderer(ABC):
    """Base of renderers: `accepts`, `render(realisation)`, `close()`.

    size: (width, height) in pixels; background: an (r, g, b) colour, each
    from 0 to 1. Subclasses set `name` and `accepts` (the primitive type names
    they draw or read: cameras and lights count too).
    """

    name: str = ""
    accepts: frozenset[str] = frozenset()
    category = "renderer"   # what a registry files it under (`Registry.renderers`, by `name`)

    def __init__(self, size: tuple[int, int] = DEFAULT_SIZE,
                 background: Iterable[float] = DEFAULT_BACKGROUND) -> None:
        self.size = check_size(size)
        self.background = check_colour(background, "background")
        self._checked: list | None = None

    @abstractmethod
    def render(self, realisation) -> np.ndarray:
        """The picture of a realisation: an (H, W, 3) uint8 array, top row first."""

    def close(self) -> None:
        """Free what the renderer holds; it cannot render afterwards."""

    def __enter__(self) -> "Renderer":
        return self

    def __exit__(self, *exc: Any) -> None:
        self.close()

    @property
    def width(self) -> int:
        return self.size[0]

    @property
    def height(self) -> int:
        return self.size[1]

    def check_types(self, realisation) -> None:
        """Raise a CharliError naming the first primitive type this renderer does not accept.

        The check is skipped when the realisation holds the same primitive
        records as last time (records are values: same records, same types).
        """
        prims = realisation.prims
        if self._checked is not None and self._checked == prims:
            return
        refuse(self, prims)
        self._checked = list(prims)


def refuse(renderer: Renderer, prims: Iterable) -> None:
    """The CharliError for the first primitive whose type `renderer` does not accept, if any."""
    accepts = renderer.accepts
    for record in prims:
        if record.name not in accepts:
            raise CharliError(
                f"the {renderer.name} renderer cannot draw `{record.name}` primitives",
                hint=f"it draws {', '.join(sorted(accepts - CAMERAS_AND_LIGHTS))}; "
                     f"cast the primitive to one of them")


def check_size(size) -> tuple[int, int]:
    """(width, height) as positive ints, or a CharliError."""
    try:
        w, h = (int(v) for v in size)
    except (TypeError, ValueError):
        raise CharliError(f"an image size is (width, height), not {size!r}") from None
    if not (0 < w <= MAX_SIZE and 0 < h <= MAX_SIZE):
        raise CharliError(f"an image size must be between 1 and {MAX_SIZE} pixels each way, not {w}x{h}")
    return w, h


def parse_size(text: str) -> tuple[int, int]:
    """`WxH` (e.g. "1280x720") as (width, height)."""
    parts = text.lower().replace("×", "x").split("x")
    if len(parts) != 2 or not all(p.strip().isdigit() for p in parts):
        raise CharliError(f"a size is written WxH, e.g. 1280x720, not {text!r}")
    return check_size((int(parts[0]), int(parts[1])))


def check_colour(colour, what: str = "colour") -> tuple[float, float, float]:
    """An (r, g, b) tuple of floats from 0 to 1 (a `#rrggbb` string is read too)."""
    if isinstance(colour, str):
        text = colour.strip().lstrip("#")
        if len(text) == 6:
            try:
                return tuple(int(text[i:i + 2], 16) / 255.0 for i in (0, 2, 4))  # type: ignore[return-value]
            except ValueError:
                pass
        parts = colour.split(",")
        if len(parts) == 3:
            try:
                colour = [float(p) for p in parts]
            except ValueError:
                raise CharliError(f"a {what} is r,g,b (0 to 1) or #rrggbb, not {colour!r}") from None
        else:
            raise CharliError(f"a {what} is r,g,b (0 to 1) or #rrggbb, not {colour!r}")
    try:
        r, g, b = (float(c) for c in colour)
    except (TypeError, ValueError):
        raise CharliError(f"a {what} is three numbers from 0 to 1, not {colour!r}") from None
    if not all(0.0 <= c <= 1.0 for c in (r, g, b)):
        raise CharliError(f"a {what}'s components go from 0 to 1, not {(r, g, b)}")
    return (r, g, b)


# name -> (module of charli.render, class): the shipped renderers, each imported when first asked
# for (gl needs moderngl, mitsuba the pbr extra)
RENDERERS: dict[str, tuple[str, str]] = {
    "gl": ("gl", "GLRenderer"),
    "svg": ("svg", "SVGRenderer"),
    "pov": ("pov", "POVRenderer"),
    "mitsuba": ("mitsuba", "MitsubaRenderer"),
}


def renderer_for(name: str = "gl", registry=None, **options: Any) -> Renderer:
    """A renderer by name: "gl" (the default, OpenGL), "svg" (line drawings), "pov" (POV-Ray),
    "mitsuba" (Mitsuba 3, path traced; the `charli[pbr]` extra), or one a plug-in registered
    (`registry.renderers`, filled from the `charli.plugins` entry points; the default registry's
    when `registry` is None).

    options go to the renderer's constructor: size=(w, h), background=(r, g, b),
    and the renderer's own (see `GLRenderer`, `SVGRenderer`).
    """
    shipped = RENDERERS.get(name)
    if shipped is not None:
        from importlib import import_module

        module, cls = shipped
        return getattr(import_module(f".{module}", __package__), cls)(**options)
    if registry is None:
        from ..kernel.registry import Registry

        registry = Registry.default()
    plugged = registry.renderers.get(name)
    if plugged is not None:
        return plugged(**options)
    known = [*RENDERERS, *(n for n in registry.renderers if n not in RENDERERS)]
    raise CharliError(f"unknown renderer {name!r}", hint=f"choose one of {', '.join(known)}")
