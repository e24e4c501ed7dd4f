"""The render loop: for each frame, update the kernel, render, hand the picture to an output.

    from charli.render.loop import render
    result = render(kernel, "out/h.mp4", frames=range(0, 97), size=(1280, 720))

The frames run are the animation's length when none are asked for
(`charli.kernel.animation.animation_frames`, re-exported here with `parse_frames`).

A scene without a camera is seen through one default camera for the whole
run, framing the union of the scene's boxes over every frame rendered
(`look.animation_camera`), so that the picture does not jump and moving
things stay in it; `camera_fit="frame"` frames each frame alone instead.
"""

from __future__ import annotations

import os
import sys
import time
from dataclasses import dataclass, field
from typing import Callable

from ..errors import CharliError
from ..kernel.animation import CONTROLLED_SECONDS, animation_frames, last_cue_time, parse_frames  # noqa: F401
from .base import DEFAULT_BACKGROUND, Renderer, renderer_for, DEFAULT_SIZE
from .camera import Camera
from .look import CAMERA_FITS, FIT_ANIMATION, animation_camera
from .video import output_kind, sink_for

# ------------------------------------------------------------------ the default camera
def hold_camera(kernel, frames: range, size: tuple[int, int], fit: str = FIT_ANIMATION,
                ground: bool = False) -> Camera | None:
    """One default camera for a run over `frames` (`look.animation_camera`: fitted to the scene over
    every one of them, and the key's shadows on the ground with `ground`), or None when the scene
    has its own camera or `fit` is "frame"."""
    return animation_camera(kernel, frames, size, fit, ground)


def ground_shadows(renderer: str, options: dict) -> bool:
    """Whether the renderer made by this name and these options draws shadows on a ground (the gl
    renderer's default), so that the default camera should fit them in."""
    return renderer == "gl" and options.get("ground", True) is not False and options.get("shadows", True) is not False


# ------------------------------------------------------------------ the loop
@dataclass
class RenderResult:
    """What a run wrote: the output, how many frames, how long it took."""

    output: str
    frames: int
    seconds: float
    files: list[str] = field(default_factory=list)

    @property
    def fps(self) -> float:
        return self.frames / self.seconds if self.seconds > 0 else float("inf")

    def _repr_html_(self) -> str | None:
        """In a notebook: the video or picture written, embedded (files of a pattern are not)."""
        import base64
        import html

        kinds = {".mp4": ("video", "video/mp4"), ".webm": ("video", "video/webm"), ".gif": ("img", "image/gif"),
                 ".png": ("img", "image/png"), ".svg": ("img", "image/svg+xml")}
        kind = kinds.get(os.path.splitext(self.output)[1].lower())
        if kind is None or "%" in self.output or not os.path.isfile(self.output):
            return None
        with open(self.output, "rb") as f:
            data = base64.b64encode(f.read()).decode("ascii")
        src = f"data:{kind[1]};base64,{data}"
        title = html.escape(f"{self.output}: {self.frames} frames")
        if kind[0] == "video":
            return f'<video src="{src}" controls loop autoplay muted playsinline title="{title}"></video>'
        return f'<img src="{src}" alt="{title}">'


def progress_bar(enabled: bool | None, total: int, label: str, unit: str = "frames"):
    """A Rich progress bar on standard error (when enabled, or by default when it is a terminal)."""
    if enabled is None:
        enabled = sys.stderr.isatty()
    if not enabled:
        return None
    from rich.console import Console
    from rich.progress import (BarColumn, MofNCompleteColumn, Progress, TextColumn, TimeElapsedColumn,
                               TimeRemainingColumn)

    progress = Progress(TextColumn("[bold]{task.description}"), BarColumn(), MofNCompleteColumn(),
                        TextColumn(unit), TimeElapsedColumn(), TextColumn("ETA"), TimeRemainingColumn(),
                        console=Console(stderr=True), transient=False)
    progress.start()
    progress.task = progress.add_task(label, total=total)  # type: ignore[attr-defined]
    return progress


def pictures(kernel, renderer, frames):
    """(frame, pixels) for each frame; with a renderer that can `prepare` a frame on the CPU while
    it still draws the previous one (gl), the two overlap."""
    if not hasattr(renderer, "prepare"):
        for f in frames:
            kernel.goto_frame(f)
            yield f, renderer.render(kernel.realisation_for(renderer.accepts))
        return
    # two frames in flight: frame n is drawn by Mesa's threads while frame n+1 is prepared and set
    # up on this one, then n is fetched before n+2 is submitted. The picture fetched is handed on
    # (encoded) after n+2 is submitted, so that Mesa's threads draw while it is encoded
    pending: list[int] = []
    try:
        for f in frames:
            kernel.goto_frame(f)
            job = renderer.prepare(kernel.realisation_for(renderer.accepts))
            done = None
            if len(pending) == 2:
                done = pending.pop(0), renderer.fetch()
            renderer.submit(job)
            pending.append(f)
            if done is not None:
                yield done
        while pending:
            yield pending.pop(0), renderer.fetch()
    finally:
        try:
            while renderer.in_flight:  # a stopped run leaves nothing in flight
                renderer.fetch()
        except Exception:
            pass


def render(kernel, output, *, frames: range | None = None, renderer: str | Renderer | None = None,
           size: tuple[int, int] | None = None, background=DEFAULT_BACKGROUND, fps: float | None = None,
           progress: bool | None = False, camera_fit: str = FIT_ANIMATION,
           on_frame: Callable[[int, int, int], None] | None = None, **options) -> RenderResult:
    """Render `frames` (default: `animation_frames`) of a kernel into `output`.

    output: a file name (see `charli.render.video`: .mp4, .webm, .gif, .png,
    a PNG pattern, or .svg for the svg renderer's vector drawing of one frame).
    renderer: a name ("gl" by default, "svg" for .svg outputs) or a Renderer
    (which is used as it is and not closed); size and background and
    `options` go to a renderer made here. fps: sets the kernel's frame rate,
    which is also the output's. progress: a progress bar (True, False, or
    None for when standard error is a terminal). camera_fit: "animation" (the
    default camera fitted over all `frames`) or "frame" (fitted to each frame
    alone). on_frame(frame, done, total)
    is called after each frame is written; an exception it raises
    (KeyboardInterrupt too) stops the run and leaves no partial output.
    """
    output = os.fspath(output)
    kind = output_kind(output)
    if fps is not None:
        kernel.fps = fps
    if frames is None:
        frames = animation_frames(kernel)
        if kind in ("png", "svg"):
            frames = frames[:1]
    if not len(frames):
        raise CharliError("no frames to render")
    if kind in ("png", "svg") and len(frames) > 1:
        raise CharliError(f"{output} holds one picture, but {len(frames)} frames were asked for",
                          hint="give one frame (--frames N), or write a pattern such as frames/%04d.png")
    if camera_fit not in CAMERA_FITS:
        raise CharliError(f"a camera fit is one of {', '.join(CAMERA_FITS)}, not {camera_fit!r}")
    own = not isinstance(renderer, Renderer)
    restore = False
    if own:
        name = renderer or ("svg" if kind == "svg" else "gl")
        if kind == "svg" and name != "svg":
            raise CharliError(f"{output} is a vector drawing: render it with the svg renderer",
                              hint="--renderer svg, or write a .png")
        size = size or DEFAULT_SIZE
        camera = options.pop("camera", None) or hold_camera(kernel, frames, size, camera_fit,
                                                            ground_shadows(name, options))
        if name == "mitsuba":   # its bar follows the samples of each frame when there is one frame
            options.setdefault("progress", progress if len(frames) == 1 else False)
        rend = renderer_for(name, registry=kernel.registry, size=size, background=background, camera=camera, **options)
    else:
        rend = renderer
        if kind == "svg" and rend.name != "svg":
            raise CharliError(f"{output} is a vector drawing: render it with the svg renderer")
        if getattr(rend, "camera", False) is None:
            rend.camera = hold_camera(kernel, frames, rend.size, camera_fit)
            restore = True
    start = time.perf_counter()
    bar = None
    try:
        if kind == "svg":
            rend.write(kernel.goto_frame(frames[0]), output)
            files = [output]
            if on_frame is not None:
                on_frame(frames[0], 1, 1)
        else:
            bar = progress_bar(progress, len(frames), os.path.basename(output))
            with sink_for(output, kernel.fps, rend.size) as sink:
                for i, (f, pixels) in enumerate(pictures(kernel, rend, frames)):
                    sink.write(f, pixels)
                    if bar is not None:
                        bar.advance(bar.task)
                    if on_frame is not None:
                        on_frame(f, i + 1, len(frames))
            files = sink.written
    finally:
        if bar is not None:
            bar.stop()
        if own:
            rend.close()
        elif restore:
            rend.camera = None
    return RenderResult(output, len(frames), time.perf_counter() - start, files)
