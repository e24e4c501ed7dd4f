"""The shipped attributes: evaluated arguments in, the value of one slot out.

In: an attribute's evaluated arguments (floats and strings, with defaults
already filled in by the kernel). Out: the plain Python value the attribute
gives its slot (`key`): a float, a bool, a string, or a tuple of floats for
colours. `hsv` writes the same slot as `colour`, as an (r, g, b) tuple, so a
renderer sees one kind of colour.

The `low` and `high` of each parameter document its meaningful range (the
studio sizes its sliders by them); values outside it are passed on as they
are, not clamped, so an animation may overshoot on purpose.
"""

from __future__ import annotations

import colorsys

from .base import Attribute, Param


class Colour(Attribute):
    """The surface colour, as red, green and blue.

    colour(r, g, b) (or color): each component from 0 (none) to 1 (full), as
    sRGB (as colour pickers give them; renderers shade in linear light, see
    `charli.colour`). The slot "colour" holds (r, g, b).
    """

    name = "colour"
    thesis = "§3.3"
    example = """\
colour(0.2, 0.5, 0.5);
cube(1);
"""
    aliases = ("color",)
    key = "colour"
    params = (Param("r", low=0.0, high=1.0), Param("g", low=0.0, high=1.0),
              Param("b", low=0.0, high=1.0))

    def value(self, args: tuple) -> tuple[float, float, float]:
        r, g, b = args
        return (float(r), float(g), float(b))


class HSV(Attribute):
    """The surface colour, as hue, saturation and value.

    hsv(h, s, v): h is the hue in degrees around the colour wheel (0 red, 120
    green, 240 blue; any angle, taken modulo 360), s the saturation from 0
    (grey) to 1 (pure), v the value (brightness) from 0 (black) to 1. It sets
    the "colour" slot to the equivalent (r, g, b), as `colour` would, so the
    two can be mixed and the later one wins.
    """

    name = "hsv"
    example = "sphere(1) hsv({ 0 at 0 sec linear 360 at 6 sec }, 0.8, 0.9);"
    key = "colour"
    params = (Param("h", low=0.0, high=360.0, unit="degrees"), Param("s", low=0.0, high=1.0),
              Param("v", low=0.0, high=1.0))

    def value(self, args: tuple) -> tuple[float, float, float]:
        h, s, v = args
        return colorsys.hsv_to_rgb((h / 360.0) % 1.0, s, v)


class Opacity(Attribute):
    """How opaque the surface is.

    opacity(a): from 0 (fully transparent) to 1 (fully opaque, the default
    when no opacity is set).
    """

    name = "opacity"
    thesis = "§1.2.1"
    example = """\
sphere(1) opacity(0.4);
cube(0.5);
"""
    key = "opacity"
    params = (Param("a", low=0.0, high=1.0),)

    def value(self, args: tuple) -> float:
        return float(args[0])


class Shininess(Attribute):
    """How sharp the specular highlight is.

    shininess(s): the Phong specular exponent, from 0 (broad, dull) to about
    128 (a small, sharp highlight), as in OpenGL's material shininess.
    """

    name = "shininess"
    thesis = "§1.2.1"
    example = "sphere(1) shininess(90);"
    key = "shininess"
    params = (Param("s", low=0.0, high=128.0, unit="exponent"),)

    def value(self, args: tuple) -> float:
        return float(args[0])


class Texture(Attribute):
    """An image mapped onto the surface.

    texture("name", scale): "name" is the image file, relative to the script's
    folder; scale (default 1) is how many scene units one repeat of the image
    covers. The slot "texture" holds ("name", scale).
    """

    name = "texture"
    thesis = "§3.4.1"
    example = 'cube(1) texture("marble.png", 2);'
    key = "texture"
    params = (Param("name", "string"), Param("scale", default=1.0, low=0.0, unit="scene units"))

    def value(self, args: tuple) -> tuple[str, float]:
        name, scale = args
        return (name, float(scale))


class Wireframe(Attribute):
    """Draw the surface as its edges only.

    wireframe(on): any non-zero number switches wireframe drawing on, 0 off;
    on defaults to 1, so `wireframe;` switches it on. The slot holds a bool.
    """

    name = "wireframe"
    example = "sphere(1) wireframe;"
    key = "wireframe"
    params = (Param("on", default=1.0, low=0.0, high=1.0),)

    def value(self, args: tuple) -> bool:
        return bool(args[0] != 0)


class LineWidth(Attribute):
    """How wide lines are drawn.

    linewidth(px): the width of lines, polylines and wireframe edges in
    pixels of a picture 720 pixels high (2 by default); renderers scale it
    with the picture's smaller side, so a picture looks alike at any size.
    """

    name = "linewidth"
    example = "line(<-1, 0, 0>, <1, 0, 0>) linewidth(6);"
    key = "linewidth"
    params = (Param("px", low=0.0, high=16.0),)

    def value(self, args: tuple) -> float:
        return float(args[0])


SHIPPED: tuple[type[Attribute], ...] = (Colour, HSV, Opacity, Shininess, Texture, Wireframe, LineWidth)
