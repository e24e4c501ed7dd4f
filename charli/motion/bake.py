"""Bake: run a script's controllers and write their captures back into the script as keyframes.

The thesis's controller tracks store one value per frame, and "the saved
values constitute a type of interpolator, and may be saved in a Charli
script" (§3.4.2), so an animator can change what a controller did. `bake`
runs the controllers over the frames, replaces every read of a channel by an
interpolation of its capture, and removes the `control` declarations: the
baked script renders the same frames with no controller.

The keyframes are *linear cues at the frames a Douglas–Peucker reduction
keeps*: every captured frame's value is reproduced within `tolerance`
(absolute, in the channel's units; default 1e-4), the cues kept are exact
captured values, and a tolerance of 0 keeps every frame where the motion
bends (the frames between are then exact to rounding). With `exact=True` a cue stands at every frame where the value
changes (and at both ends of each run where it holds), so every frame's value
is the captured one bit for bit: what the frame farm sends its workers. A
channel that never changes is written as its number. An indexed channel read as `sparks.x[i]` becomes
`choose(i, {...}, {...}, ...)` — one interpolation per item, only the one
indexed is evaluated; with a constant index it becomes that item's
interpolation.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass

import numpy as np

from ..errors import CharliEvaluationError
from ..lang.load import read_description
from ..scene.expr import ControllerTrack, Cue, InterpFn, InterpolatorTrack, Number
from ..lang.writer import write, write_expr
from ..scene import description as D
from ..scene import expr as E

TOLERANCE = 1e-4


@dataclass(frozen=True, slots=True)
class BakeReport:
    """What a bake wrote: how many channel reads, interpolations and cues, and the largest error."""

    frames: range
    controllers: tuple[str, ...]
    reads: int
    tracks: int
    cues: int
    max_error: float


def keyframes(values: np.ndarray, tolerance: float) -> list[int]:
    """Indices of the samples to keep so that linear interpolation between them stays within tolerance."""
    n = len(values)
    if n <= 2:
        return list(range(n))
    keep = np.zeros(n, dtype=bool)
    keep[0] = keep[-1] = True
    x = np.arange(n, dtype=float)
    stack = [(0, n - 1)]
    while stack:
        a, b = stack.pop()
        if b - a < 2:
            continue
        xs = x[a + 1:b]
        line = values[a] + (values[b] - values[a]) * (xs - a) / (b - a)
        err = np.abs(values[a + 1:b] - line)
        i = int(np.argmax(err))
        if err[i] > tolerance:
            m = a + 1 + i
            keep[m] = True
            stack += ((a, m), (m, b))
    return np.flatnonzero(keep).tolist()


def exact_keyframes(values: np.ndarray) -> list[int]:
    """Indices where the value changes or a run of equal values starts or ends: linear cues there
    give back every sample exactly (at a cue's own time the value is the cue's)."""
    n = len(values)
    if n <= 2:
        return list(range(n))
    differs = values[1:] != values[:-1]
    keep = np.zeros(n, dtype=bool)
    keep[0] = keep[-1] = True
    keep[1:] |= differs
    keep[:-1] |= differs
    return np.flatnonzero(keep).tolist()


def _track(frames: list[int], values: np.ndarray, tolerance: float | None, linear, stats: dict):
    """The expression for one series of captured values: a number, or linear cues at frames
    (all that change, when tolerance is None)."""
    if np.all(values == values[0]):
        stats["tracks"] += 1
        stats["cues"] += 1
        return Number(float(values[0]))
    keep = exact_keyframes(values) if tolerance is None else keyframes(values, tolerance)
    kept = values[keep]
    approx = np.interp(np.arange(len(values)), keep, kept)
    stats["max_error"] = max(stats["max_error"], float(np.max(np.abs(approx - values))))
    stats["tracks"] += 1
    stats["cues"] += len(keep)
    cues = [Cue(Number(float(values[i])), Number(float(frames[i])), "frame") for i in keep]
    fns = [InterpFn("linear", linear) for _ in keep[1:]]
    return InterpolatorTrack(cues, fns)


def bake(kernel, frames: range, tolerance: float = TOLERANCE, exact: bool = False) -> tuple[str, BakeReport]:
    """(the baked script, what was written) for `kernel`'s script over `frames` (from frame 0);
    `exact` keeps a cue at every frame that changes, so each frame's value is the captured one."""
    if exact:
        tolerance = None
    elif not (tolerance >= 0):
        raise CharliEvaluationError(f"a bake tolerance is 0 or more, not {tolerance!r}")
    description = kernel.description
    controls = description.root.controls
    source = description.source
    copy = read_description(write(description), source.filename if source is not None else "<string>",
                            kernel.registry)
    if not controls:
        return write(copy), BakeReport(frames, (), 0, 0, 0, 0.0)
    last = max(frames.stop - 1, 0)
    kernel.goto_frame(last)  # runs the event list up to the last frame, capturing every frame on the way
    order = list(range(0, last + 1))
    series: dict[tuple[str, str], np.ndarray] = {}
    for c in controls:
        cap = kernel.captured(c.name)
        for ch, indexed in c.kind.channels.items():
            rows = [cap[n].get(ch) for n in order]
            if any(r is None for r in rows):
                continue  # a channel the controller never wrote is never read either
            if indexed:
                width = {len(r) for r in rows}
                if len(width) != 1:
                    raise CharliEvaluationError(f"cannot bake `{c.name}.{ch}`: its number of items changes "
                                                "from frame to frame")
                series[(c.name, ch)] = np.array(rows, dtype=float).reshape(len(rows), -1)
            else:
                series[(c.name, ch)] = np.array(rows, dtype=float)
    linear = kernel.registry.interpolations["linear"]
    stats = {"reads": 0, "tracks": 0, "cues": 0, "max_error": 0.0}
    memo: dict = {}

    def replacement(e: ControllerTrack):
        stats["reads"] += 1
        data = series.get((e.name, e.channel))
        if data is None:
            raise CharliEvaluationError(f"`{e.name}.{e.channel}` was never written, so it cannot be baked",
                                        source, e.start, e.end)
        if e.index is None:
            key = (e.name, e.channel, None)
            if key not in memo:
                memo[key] = _track(order, data, tolerance, linear, stats)
            return memo[key]
        if type(e.index) is Number:
            k = int(e.index.value)
            if not (e.index.value == k and 1 <= k <= data.shape[1]):
                raise CharliEvaluationError(f"index {e.index.value:g} is outside `{e.name}.{e.channel}`, "
                                            f"which holds {data.shape[1]} values", source, e.start, e.end)
            key = (e.name, e.channel, k)
            if key not in memo:
                memo[key] = _track(order, data[:, k - 1], tolerance, linear, stats)
            return memo[key]
        key = (e.name, e.channel, "all")
        if key not in memo:
            memo[key] = [_track(order, data[:, j], tolerance, linear, stats) for j in range(data.shape[1])]
        choose = kernel.registry.builtins["choose"]
        return E.BuiltinCall("choose", choose, [rewrite(e.index), *memo[key]])

    def rewrite(obj):
        if isinstance(obj, ControllerTrack):
            return replacement(obj)
        if isinstance(obj, list):
            return [rewrite(x) for x in obj]
        if isinstance(obj, tuple):
            return tuple(rewrite(x) for x in obj)
        if dataclasses.is_dataclass(obj) and not isinstance(obj, type) and not isinstance(obj, D.Node):
            for f in dataclasses.fields(obj):
                if not f.compare or f.name in ("start", "end", "comments"):
                    continue  # references to bindings, types and nodes: not part of this expression
                v = getattr(obj, f.name)
                nv = rewrite(v)
                if nv is not v:
                    setattr(obj, f.name, nv)
            return obj
        return obj

    for node in copy.nodes():
        for v in node.variables:
            if v.init is not None:
                v.init = rewrite(v.init)
        if node.limit is not None:
            node.limit = rewrite(node.limit)
        node.items = rewrite(node.items)
    # the controllers' comments, and a note of what was baked, go to whatever comes first now
    note = [c.comments.leading for c in copy.root.controls]
    lines = [line for lead in note for line in lead]
    lines += [f"// baked by `charli bake` (frames 0 to {last}) from: control {c.name} = {c.kind_name}("
              + ", ".join(write_expr(a) for a in c.args) + ");" for c in copy.root.controls]
    root = copy.root
    first = (root.variables[0] if root.variables else root.definitions[0] if root.definitions else
             root.items[0] if root.items else None)
    if first is not None:
        first.comments.leading[:0] = lines
    else:
        root.end_comments[:0] = lines
    root.controls = []
    text = write(copy)
    return text, BakeReport(frames, tuple(c.name for c in controls), stats["reads"], stats["tracks"],
                            stats["cues"], stats["max_error"])
