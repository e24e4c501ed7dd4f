"""Renderers and video: the realisation in, pictures and moving pictures out.

    from charli.render import renderer_for, render
    with renderer_for("gl", size=(1280, 720)) as gl:
        pixels = gl.render(kernel.goto_frame(0))      # (720, 1280, 3) uint8
    render(kernel, "out/scene.mp4")                    # every frame of the animation

Modules: `base` (the Renderer interface, `renderer_for` and the table of
shipped renderers; a plug-in's `Renderer` subclass registered on a registry,
or listed by a `charli.plugins` entry point, is found by its `name` too),
`gl` (OpenGL via moderngl, the default), `svg` (line drawings), `pov`
(POV-Ray), `mitsuba` (path traced), `camera` and `lights` (shared by the
renderers), `scene` (batches of instances read from a realisation), `video`
(outputs, written atomically), `loop` (the render loop; the animation's
length is the kernel's, `charli.kernel.animation`). Importing this package
loads none of moderngl, PyAV or Pillow.
"""

from .base import Renderer, renderer_for


def render(kernel, output, **options):
    """Render frames of a kernel into a file; see `charli.render.loop.render`."""
    from .loop import render as _render

    return _render(kernel, output, **options)


__all__ = ["Renderer", "renderer_for", "render"]
