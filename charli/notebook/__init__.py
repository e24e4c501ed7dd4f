"""Charli in Jupyter: a `Kernel` shown inline as an interactive viewer, and the `%%charli` cell magic.

    import charli
    k = charli.load("scene.charli")
    k                         # a kernel displays as the viewer (three.js, orbit, timeline)
    charli.show(k)            # the same, from anywhere in a cell

    %%charli                  # a cell's script, rendered; run it again after an edit and the same
    cube(1) rotatey(30);      # viewer follows (only what changed is sent)

    k.render("clip.mp4")      # the video, shown inline

`viewer.Viewer` is the anywidget widget (`charli[jupyter]`); `hook` registers
the display of kernels and the magic with IPython, importing neither
anywidget nor three.js until a kernel is shown.
"""

from __future__ import annotations


def show(kernel, **options) -> None:
    """Display a kernel inline as an interactive viewer (options: frame, height)."""
    from IPython.display import display

    from .viewer import Viewer

    display(Viewer(kernel, **options))


def load_ipython_extension(ip) -> None:
    """`%load_ext charli.notebook`: the display of kernels and the `%%charli` magic."""
    from .hook import register

    register(ip)
