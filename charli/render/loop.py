"""The render loop: for each frame, update the kernel, render, hand the picture to an output.

    from charli.render.loop import render
    result = render(kernel, "out/h.mp4", frames=range(0, 97), size=(1280, 720))

`animation_frames(kernel)` is the animation's length when none is asked for:
frames 0 to the frame of the last cue of any interpolation in the scene
description, inclusive (`{0 at 0 sec linear 360 at 4 sec}` at 24 frames a
second: frames 0 to 96). Only cues whose time is a constant expression count
(`at 2 sec`, `at frame 48`, `at 100/24 sec`); a cue timed by a variable or a
parameter is left out. A scene without such cues is one frame, frame 0.
`parse_frames("A:B")` reads a range as the command line writes it, both ends
included.

A scene without a camera is seen through one default camera for the whole
run, framing the union of the scene's boxes over every frame rendered
(`look.animation_camera`), so that the picture does not jump and moving
things stay in it; `camera_fit="frame"` frames each frame alone instead.
"""

from __future__ import annotations

import math
import os
import sys
import time
from dataclasses import dataclass, field
from typing import Callable

from ..errors import CharliError
from .base import DEFAULT_BACKGROUND, Renderer, renderer_for
from .camera import Camera
from .look import CAMERA_FITS, FIT_ANIMATION, animation_camera
from .video import output_kind, sink_for

# ------------------------------------------------------------------ the animation's length
def _constant(e) -> float | None:
    """The value of an expression of numbers and arithmetic, or None when it is not constant
    (a left-deep chain such as a 100,000-term sum is walked down its left operands, not recursed)."""
    from ..lang import syntax as S

    t = type(e)
    if t is S.Number:
        return float(e.value)
    if t is S.Unary and e.op == "-":
        v = _constant(e.operand)
        return None if v is None else -v
    if t is not S.Binary or e.op not in _ARITH:
        return None
    spine = []
    while type(e) is S.Binary and e.op in _ARITH:
        spine.append(e)
        e = e.left
    a = _constant(e)
    for b in reversed(spine):
        r = _constant(b.right)
        if a is None or r is None:
            return None
        try:
            a = _ARITH[b.op](a, r)
        except (ZeroDivisionError, OverflowError, ValueError):
            return None
        if type(a) is not float:  # (a negative number to a fractional power)
            return None
    return a


_ARITH = {"+": lambda a, b: a + b, "-": lambda a, b: a - b, "*": lambda a, b: a * b,
          "/": lambda a, b: a / b, "%": math.fmod, "^": lambda a, b: a ** b}


def last_cue_time(description, fps: float) -> float | None:
    """The latest constant cue time (seconds) of any interpolation in a description, or None."""
    from ..kernel.analysis import item_exprs
    from ..lang.resolve import walk_expr
    from ..motion.track import InterpolatorTrack
    from ..scene import description as D

    def items(its):
        for item in its:
            yield item
            t = type(item)
            if t is D.If:
                yield from items(item.then)
                yield from items(item.orelse or ())
            elif t is D.For:
                yield from items(item.body)

    last = None
    for node in description.nodes():
        exprs = [v.init for v in node.variables if v.init is not None]
        exprs += [a for c in node.controls for a in c.args]
        if node.limit is not None:
            exprs.append(node.limit)
        for item in items(node.items):
            exprs.extend(item_exprs(item))
        for e in exprs:
            for x in walk_expr(e):
                if type(x) is not InterpolatorTrack:
                    continue
                for cue in x.cues:
                    v = _constant(cue.time)
                    if v is None or not math.isfinite(v):
                        continue
                    seconds = v / fps if cue.unit == "frame" else v
                    last = seconds if last is None else max(last, seconds)
    return last


CONTROLLED_SECONDS = 4.0
"""How long a script runs when its controllers are all that move (no cue says how long)."""


def animation_frames(kernel) -> range:
    """Frames 0 to the last cue's frame, inclusive; frame 0 alone for a static scene.

    A script whose only motion comes from its controllers runs `CONTROLLED_SECONDS`.
    """
    last = last_cue_time(kernel.description, kernel.fps)
    if (last is None or last <= 0) and kernel.description.root.controls:
        last = CONTROLLED_SECONDS
    if last is None or last <= 0:
        return range(0, 1)
    frames = last * kernel.fps
    if not math.isfinite(frames):
        raise CharliError(f"the animation is too long to count its frames: its last cue is at {last:g} s")
    return range(0, math.ceil(frames - 1e-6) + 1)


def parse_frames(text: str, default: range) -> range:
    """`A:B` (both included), `A` (one frame), `A:` (to the end of `default`), `:B` (from its start)."""
    text = text.strip()
    try:
        if ":" in text:
            a, b = text.split(":", 1)
            first = int(a) if a.strip() else default.start
            last = int(b) if b.strip() else default.stop - 1
        else:
            first = last = int(text)
    except ValueError:
        raise CharliError(f"frames are written A:B (both included), A, A: or :B, not {text!r}") from None
    if last < first:
        raise CharliError(f"the frame range {text!r} is empty: {last} comes before {first}")
    return range(first, last + 1)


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


def _progress(enabled: bool | None, total: int, label: str, unit: str = "frames"):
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
        from .base import DEFAULT_SIZE

        size = size or DEFAULT_SIZE
        camera = options.pop("camera", None) or hold_camera(kernel, frames, size, camera_fit,
                                                            ground_shadows(name, options))
        if name == "mitsuba":   # its bar follows the samples of each frame when there is one frame
            options.setdefault("progress", progress if len(frames) == 1 else False)
        rend = renderer_for(name, kernel.registry, size=size, background=background, camera=camera, **options)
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
            bar = _progress(progress, len(frames), os.path.basename(output))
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
