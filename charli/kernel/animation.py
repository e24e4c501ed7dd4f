"""The animation's length: a kernel's scene description in, the frames to run out.

`animation_frames(kernel)` is the length when none is asked for: frames 0 to
the frame of the last cue of any interpolation in the scene description,
inclusive (`{0 at 0 sec linear 360 at 4 sec}` at 24 frames a second: frames 0
to 96). Only cues whose time is a constant expression count (`at 2 sec`,
`at frame 48`, `at 100/24 sec`); a cue timed by a variable or a parameter is
left out. A scene without such cues is one frame, frame 0, unless controllers
move it (`CONTROLLED_SECONDS`). `parse_frames("A:B")` reads a range as the
command line writes it, both ends included.
"""

from __future__ import annotations

import math

from ..errors import CharliError
from ..scene import expr as E
from ..scene.expr import InterpolatorTrack, walk_expr


def _constant(e) -> float | None:
    """The value of an expression of numbers and arithmetic, or None when it is not constant
    (a left-deep chain such as a 100,000-term sum is walked down its left operands, not recursed)."""
    t = type(e)
    if t is E.Number:
        return float(e.value)
    if t is E.Unary and e.op == "-":
        v = _constant(e.operand)
        return None if v is None else -v
    if t is not E.Binary or e.op not in _ARITH:
        return None
    spine = []
    while type(e) is E.Binary and e.op in _ARITH:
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
    last = None
    for _, _, e in description.exprs():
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
