"""The command line's own option types: an option's text in, a checked value out (or a usage error).

Numbers: `--fps inf`, `--time nan` or `--time 1e308` are refused by Click before anything loads,
with the option's name and what it takes, as Click refuses a word where a number goes.
Renderers: `--renderer` takes a shipped renderer's name or one a plug-in registered.
"""

from __future__ import annotations

import math

import click

from ..errors import MAX_FPS, MAX_TIME, CharliError


class Number(click.ParamType):
    """A finite number (`integer`: a whole one) from `low` to `high` (`low` itself excluded when
    `above`)."""

    def __init__(self, low: float | None = None, high: float | None = None, *, above: bool = False,
                 integer: bool = False) -> None:
        self.low, self.high, self.above, self.integer = low, high, above, integer
        self.name = "integer" if integer else "number"

    def convert(self, value, param, ctx):
        if isinstance(value, (int, float)) and not isinstance(value, bool):
            v = value
        else:
            text = str(value).strip()
            try:
                v = int(text) if self.integer else float(text)
            except ValueError:
                self.fail(f"{value!r} is not {'a whole number' if self.integer else 'a number'}", param, ctx)
        if not self.integer and not math.isfinite(v):
            self.fail(f"{value!r} is not a finite number", param, ctx)
        if self.low is not None and (v <= self.low if self.above else v < self.low):
            self.fail(f"{value} must be {'greater than' if self.above else 'at least'} {self.low:g}", param, ctx)
        if self.high is not None and v > self.high:
            self.fail(f"{value} must be at most {self.high:g}", param, ctx)
        return v


FPS = Number(0, MAX_FPS, above=True)
"""Frames per second: above 0, at most `MAX_FPS`."""

TIME = Number(-MAX_TIME, MAX_TIME)
"""An instant in seconds, within `MAX_TIME` either way."""

FRAME = Number(-MAX_TIME, MAX_TIME, integer=True)
"""A frame number (the kernel refuses one beyond `MAX_TIME` at its frame rate)."""

NON_NEGATIVE = Number(0)
"""A finite number, 0 or more."""


SHIPPED_RENDERERS = ("gl", "svg", "pov", "mitsuba")
"""The names of `charli.render.base.RENDERERS` (written out: importing the renderers' table would
slow every command's start; a test keeps the two the same)."""


class RendererName(click.Choice):
    """`--renderer`: a shipped renderer's name (the choices the help shows), or one a plug-in
    registered (`charli.plugins`, `Registry.renderers`), looked up only for a name that is not a
    shipped one; any other name is refused as Click refuses a choice, the plug-ins' names listed."""

    def __init__(self) -> None:
        super().__init__(SHIPPED_RENDERERS)

    def convert(self, value, param, ctx):
        if value in self.choices:
            return value
        from ..kernel.registry import Registry

        try:
            plugged = [n for n in Registry.default().renderers if n not in self.choices]
        except CharliError:  # a plug-in that fails to load: the command reports it when it loads the script
            return value
        if value in plugged:
            return value
        return click.Choice([*self.choices, *plugged]).convert(value, param, ctx)


RENDERER = RendererName()
