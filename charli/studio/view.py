"""One viewport's scene: the script's text, its kernel at the current frame, and the client's mirror.

In: the editor's text, frame requests, number drags, rays, cursor spans.
Out: diagnostics, scene packets (through `Mirror`), the statement a ray picks,
the statements to highlight for a cursor, the outline of the definitions.

The text is the truth: every edit of the editor's text is applied to the
kernel — through `Kernel.update_source`, which parses and recompiles only what
changed, where the kernel has it, else by parsing the text again into a new
kernel at the same frame; when it does not parse, the diagnostics go back and
the last good scene stays. A drag of a number is fast: the number is bound to a valuator of the
kernel (thesis §3.4.2), whose values the incremental update follows, redoing
only what depends on it. A number no valuator reaches (a `for`'s bound) is
dragged by parsing the text with the number replaced. Releasing writes the
valuator's value into the description; the editor then writes the number
into the text, which is parsed as any edit.
"""

from __future__ import annotations

import math
import os
import re
from dataclasses import dataclass
from typing import Any

import numpy as np

from ..errors import CharliError, CharliErrors
from ..kernel.kernel import Kernel, loads
from ..render.base import CAMERAS_AND_LIGHTS, LINES, SURFACES
from ..scene import description as D
from ..scene.description import walk_items
from .mirror import Mirror
from ..kernel.posing import cues_of, statement_frame, track_at
from .protocol import Offsets, Packet, change_set, diagnostic
from ..render.scene import GeometryCache, layout, world_points

DRAWN = SURFACES | LINES | CAMERAS_AND_LIGHTS
# the literal a drag may write: a number, negative ones possibly in parentheses
LITERAL = re.compile(r"\(?-?(\d+\.?\d*|\.\d+)([eE][-+]?\d+)?\)?")
NUMBER = re.compile(r"-?(\d+\.?\d*|\.\d+)([eE][-+]?\d+)?")


@dataclass(frozen=True, slots=True)
class Drag:
    """A number being dragged: the span it stands at, and the kernel's valuator bound to it (None when
    no valuator reaches it, a `for`'s bound: then the text is parsed with the number replaced)."""

    start: int
    end: int
    valuator: Any = None


FRAMING_SAMPLES = 240   # frames sampled, at most, to frame the scene over its animation


class SceneView:
    """The scene one client sees: a kernel for the last text that parsed, and what was sent of it."""

    def __init__(self, path: str, include_dirs=()) -> None:
        self.path = path
        self.include_dirs = tuple(include_dirs)
        self.kernel: Kernel | None = None
        self.text: str | None = None          # the text the kernel was made from
        self.version: int | None = None       # the session's version of that text
        self.offsets = Offsets("")
        self.frame = 0
        self.mirror = Mirror()
        self.drawn = None                     # the realisation the mirror holds (cast for drawing)
        self.drag: Drag | None = None
        self.preview: Kernel | None = None    # a kernel parsed with a dragged number replaced
        self._framed: tuple | None = None     # (text, kernel, points): the framing's points for them

    # ---------------------------------------------------------------- text
    def load(self, text: str, version: int | None = None) -> list[dict]:
        """Parse and realise `text` at the current frame; the diagnostics (none when it worked)."""
        offsets = Offsets(text)
        self.release(cancel=True)   # a drag under way is dropped: the text is what the kernel must hold
        k = self.kernel
        try:
            if k is not None and self.text and hasattr(k, "update_source"):
                self._update_source(k, text)
            else:
                k = loads(text, self.path, include_dirs=self.include_dirs)
                k.goto_frame(self.frame)
                k.realisation_for(DRAWN)
        except CharliErrors as errs:
            return [diagnostic(e, offsets, len(text)) for e in errs.errors]
        except CharliError as err:
            return [diagnostic(err, offsets, len(text))]
        self.kernel, self.text, self.version, self.offsets = k, text, version, offsets
        return []

    def _update_source(self, k: Kernel, text: str) -> None:
        """Bring the kernel to `text` through its incremental path; an error leaves it at the old text."""
        old = self.text
        done = k.update_source(text)   # raises positioned CharliErrors, leaving the kernel as it was
        if done.whole:
            # a text read whole has every record new: the kernel reports all removed and all added,
            # while compared by value the page is sent only what differs
            self.mirror.distrust()
        try:
            k.goto_frame(self.frame)
            k.realisation_for(DRAWN)
        except CharliError:     # parsed, but not realisable: back to the text that was
            self.mirror.distrust()
            k.update_source(old)
            k.goto_frame(self.frame)
            raise

    @property
    def loaded(self) -> bool:
        return self.kernel is not None

    def matches(self, version: int) -> bool:
        """Whether the scene shown is that of the page's text at `version`."""
        return self.kernel is not None and self.version == version

    # ---------------------------------------------------------------- frames
    def sync(self) -> Packet:
        """The packet that brings the client to the kernel's current realisation."""
        k = self.preview or self.kernel
        self.drawn = k.realisation_for(DRAWN)
        return self.mirror.sync(k, self.drawn, k.frame, k.time, self.version)

    def labels(self) -> Packet | None:
        """The packet that brings the client's statement labels up to date, if an edit may have left
        them behind (asked for before statements are named to it: a highlight, a pick)."""
        if self.kernel is None or self.drawn is None:
            return None
        k = self.preview or self.kernel
        return self.mirror.relabelled(k, self.drawn, k.frame, k.time, self.version)

    def goto(self, frame: int) -> tuple[Packet | None, list[dict]]:
        """Realise another frame: the packet, or None and the diagnostics of an evaluation error."""
        k = self.preview or self.kernel
        try:
            k.goto_frame(frame)
        except CharliError as err:
            self.mirror.distrust()
            return None, [diagnostic(err, self.offsets, len(self.text or ""))]
        self.frame = k.frame
        return self.sync(), []

    def frames(self) -> dict:
        """The animation's frames (0 to its last cue) and the frame rate."""
        from ..kernel.animation import animation_frames

        r = animation_frames(self.kernel)
        return {"first": r.start, "last": r.stop - 1, "fps": self.kernel.fps}

    # ---------------------------------------------------------------- drags
    def start_drag(self, start: int, end: int) -> Drag:
        """Bind the number at [start, end) (code points of `self.text`) to a valuator of the kernel:
        the editing API addresses every number of the description (`k.numbers()`) but a `for`'s
        bounds, which are dragged through the text instead."""
        text = self.text or ""
        if not (0 <= start < end <= len(text)) or not NUMBER.fullmatch(text[start:end]):
            raise CharliError("only a number can be dragged")
        k = self.kernel
        for place in k.numbers():
            if (place.start, place.end) == (start, end):
                return Drag(start, end, k.valuator(**place.address))
        return Drag(start, end)

    def drag_to(self, start: int, end: int, value: float, literal: str) -> tuple[Packet | None, list[dict]]:
        """Give the dragged number a new value (`literal` is how the editor will write it)."""
        if not (math.isfinite(value) and LITERAL.fullmatch(literal)):
            raise CharliError(f"{literal!r} is not a number to write")
        if self.drag is None or (self.drag.start, self.drag.end) != (start, end):
            self.release()
            self.drag = self.start_drag(start, end)
        try:
            if self.drag.valuator is not None:
                self.drag.valuator.value = float(value)
            else:
                self.preview = loads(self.text[:start] + literal + self.text[end:], self.path,
                                     include_dirs=self.include_dirs)
            return self.goto(self.frame)
        except CharliError as err:
            return None, [diagnostic(err, self.offsets, len(self.text or ""))]

    def release(self, literal: str | None = None, cancel: bool = False) -> None:
        """End a drag: the valuator writes its value — that of `literal`, the number the editor writes
        into the text — into the description; `cancel` puts the number it had back instead."""
        d, self.drag = self.drag, None
        if d is not None and d.valuator is not None:
            if cancel:
                d.valuator.value = d.valuator.original
            elif literal is not None and LITERAL.fullmatch(literal):
                d.valuator.value = float(literal.strip("()"))
            d.valuator.release()
        if self.preview is not None:
            self.preview = None
            self.mirror.distrust()

    # ---------------------------------------------------------------- picking and highlighting
    def pick(self, origin, direction) -> dict | None:
        """The statement that made the nearest instance on a ray: its span, the ids to highlight, the
        instance picked (index, path, world matrix) and how many instances the statement makes."""
        k = self.kernel
        hits = k.pick(tuple(map(float, origin)), tuple(map(float, direction)))
        for hit in hits:
            item = getattr(hit, "item", None)
            if item is None or getattr(item, "start", -1) < 0:
                continue
            world = k.realisation.world[hit.index]
            try:   # the frame the statement stands in: the axes of its translations and rotations
                frame = statement_frame(k.realisation, hit.index, item)[0]
                frame_matrix = [float(x) for x in frame.T.reshape(16)]
            except CharliError:
                frame_matrix = None
            return {"frameMatrix": frame_matrix,"from": self.offsets.to_utf16(item.start), "to": self.offsets.to_utf16(item.end),
                    "path": getattr(hit, "path", ""), "statements": self.mirror.statement_ids(_nested(item)),
                    "index": int(hit.index), "frame": k.frame, "count": len(k.instances_of(item)),
                    "matrix": [float(x) for x in np.asarray(world, dtype=float).T.reshape(16)]}
        return None

    def statements_at(self, start: int, end: int) -> list[int]:
        """The ids of the statements whose instances to highlight for a cursor span: the innermost
        statement around it (an `if` or `for`: those of its bodies), or on a `def` line every reference
        to that definition."""
        if self.kernel is None:
            return []
        target = _innermost(self.kernel.description, start, end)
        if target is None:
            return []
        if isinstance(target, D.Node):
            refs = [it for it, _ in self.mirror.statements.known()
                    if type(it) is D.Instance and it.model is target]
            return self.mirror.statement_ids(refs)
        return self.mirror.statement_ids(_nested(target))

    # ---------------------------------------------------------------- posing and cues
    def pose(self, msg: dict) -> dict:
        """The text change that poses the instance picked (`index`, of the statement at [from, to)) to the
        world matrix `matrix` (column-major) by a move, rotation or scale: {changes, message, instances}."""
        k = self.kernel
        item = self._statement(msg["from"], msg["to"])
        if k.frame != msg["frame"]:
            raise CharliError("the frame changed since the object was picked: pick it again")
        r = k.realisation
        index = msg["index"]
        if not (0 <= index < len(r.prims)) or r.prims[index].item is not item:
            raise CharliError("that object is not the statement's any more: pick it again")
        target = np.asarray(msg["matrix"], dtype=float).reshape(4, 4).T
        plan = k.plan_pose(index, target, msg["mode"])
        return self._proposal(plan)

    def move_cue(self, msg: dict) -> dict:
        """The text change that puts cue `cue` of the interpolation at the cursor ([from, to)) at `time`."""
        k = self.kernel
        start = self.offsets.from_utf16(msg["from"])
        found = track_at(k.description, _innermost_item(k.description, start, start), start)
        if found is None:
            raise CharliError("the cursor is not on an interpolation any more")
        plan = k.plan_cue_time(found[1], msg["cue"], msg["time"])
        return self._proposal(plan)

    def cues_at(self, start: int) -> dict | None:
        """The cues of the interpolation around a position (code points), for the timeline: its span and
        each cue's time and handle, or None when the position is on no interpolation."""
        if self.kernel is None:
            return None
        found = track_at(self.kernel.description, _innermost_item(self.kernel.description, start, start), start)
        if found is None:
            return None
        track = found[0]
        return {"from": self.offsets.to_utf16(track.start), "to": self.offsets.to_utf16(track.end),
                "cues": cues_of(self.kernel.description, track, self.kernel.fps)}

    def _statement(self, start16: int, end16: int):
        start, end = self.offsets.from_utf16(start16), self.offsets.from_utf16(end16)
        item = _innermost_item(self.kernel.description, start, end)
        if item is None or (item.start, item.end) != (start, end):
            raise CharliError("the statement picked changed: pick the object again")
        return item

    def _proposal(self, plan) -> dict:
        text = self.text or ""
        edits = [e for e in plan.text_edits() if text[e[0]:e[1]] != e[2]]   # (a number already so: no edit)
        return {"changes": change_set(text, edits, self.offsets), "message": plan.message,
                "instances": plan.instances}

    # ---------------------------------------------------------------- outline and framing
    def outline(self) -> list[dict]:
        """The definitions, nested: name, parameters and the span of the `def` line; for a
        definition read from an included file the span is the `include` that brought it in, and
        `file` (its name, for the "include" message), `fileFrom` and `fileTo` (its span there)."""
        description = self.kernel.description

        def entry(node: D.Node) -> dict:
            out = {"name": node.name, "params": [p.name for p in node.params],
                   "children": [entry(d) for d in node.definitions]}
            if description.from_include(node):
                src = description.source.at(node.start)
                offsets = Offsets(src.text)
                # in the editor's text: the include that brought the file in (a click goes there)
                by, start, end = src.included_from
                while by.included_from is not None and by.base != 0:
                    by, start, end = by.included_from
                out.update({"file": src.filename, "fileFrom": offsets.to_utf16(node.start - src.base),
                            "fileTo": offsets.to_utf16(node.end - src.base),
                            "from": self.offsets.to_utf16(max(start, 0)), "to": self.offsets.to_utf16(max(end, 0))})
            else:
                out.update({"from": self.offsets.to_utf16(max(node.start, 0)),
                            "to": self.offsets.to_utf16(max(node.end, 0))})
            return out

        return [entry(d) for d in description.root.definitions]

    def included(self, file: str, session) -> dict:
        """An included file's text, and whether it may be edited: only a `.charli` script beside
        the one edited, with --allow-dir (it is then opened with the "open" message); any other
        included file is shown read-only."""
        table = getattr(self.kernel.description.source, "table", None) if self.kernel else None
        for src in (table or ())[1:]:
            if src.filename == file and src.included_from is not None:
                try:
                    editable = os.path.realpath(session.sibling(os.path.basename(file))) == os.path.realpath(file)
                except CharliError:
                    editable = False
                return {"file": file, "name": os.path.basename(file), "text": src.text, "editable": editable}
        raise CharliError(f"{file} is not a file this script includes")

    def framing(self, aspect: float) -> dict:
        """The default camera (charli.render.camera.frame) for a picture of this aspect: eye,
        target, up and field of view, and `box`, the world box it was fitted to ([min, max], or
        None for an empty scene). It is fitted as `charli render` fits it: to the union of the
        scene's extent over the animation (render.look.animation_points), so what moves stays in
        the picture; a still scene is fitted to the frame shown."""
        from ..render.camera import frame

        aspect = aspect if math.isfinite(aspect) and 0.05 < aspect < 20 else 16 / 9
        pts = self._framing_points()
        cam = frame(pts, aspect)
        eye = cam.eye
        forward = -cam.matrix[:3, 2]
        lo, hi = (pts.min(axis=0), pts.max(axis=0)) if len(pts) else (np.zeros(3), np.zeros(3))
        target = eye + forward * max(float(np.dot((lo + hi) / 2 - eye, forward)), 1e-3)
        return {"eye": eye.tolist(), "target": target.tolist(), "up": cam.matrix[:3, 1].tolist(), "fov": cam.fov,
                "box": [lo.tolist(), hi.tolist()] if len(pts) else None}

    def _framing_points(self) -> np.ndarray:
        """The points the framing is fitted to. Over the animation they depend on the text alone,
        so they are found once per text (a second *Frame all* costs no sweep); a drag's preview is
        framed as shown and not kept."""
        if self.preview is not None:
            return self._shown_points()
        if self._framed is not None and self._framed[0] is self.text and self._framed[1] is self.kernel:
            return self._framed[2]
        pts = self._animation_points()
        if pts is None:
            pts = self._shown_points()
        self._framed = (self.text, self.kernel, pts)
        return pts

    def _shown_points(self) -> np.ndarray:
        """The world corners of what the viewport draws now."""
        r = (self.preview or self.kernel).realisation_for(DRAWN)
        return world_points(layout(r.prims, r.attributes(), GeometryCache()).batches, r.world)

    def _animation_points(self) -> np.ndarray | None:
        """The points deciding the framing over the animation's frames, or None for a still scene
        (or one whose motion fails to run). The live kernel is taken through the frames and back to
        the frame shown (no second kernel: a big script's memory is not doubled), and the mirror
        then compares by value, since the kernel's next change report is against another frame. An
        animation longer than `FRAMING_SAMPLES` frames is sampled at that many evenly spaced
        frames, the last included."""
        from ..kernel.animation import animation_frames
        from ..render.look import animation_points

        k = self.kernel
        try:
            frames = animation_frames(k)
        except CharliError:
            return None
        if len(frames) <= 1:
            return None
        if len(frames) > FRAMING_SAMPLES:
            step = (len(frames) - 1) / (FRAMING_SAMPLES - 1)
            frames = sorted({frames[round(i * step)] for i in range(FRAMING_SAMPLES)})
        self.mirror.distrust()
        try:
            pts = animation_points(k, list(frames))
        except CharliError:
            pts = None
        finally:
            k.goto_frame(self.frame)
            k.realisation_for(DRAWN)
        return pts if pts is not None and len(pts) else None


# -------------------------------------------------------------------- finding things by position
def _nested(item) -> list:
    """An item and the items inside it (an `if`'s or a `for`'s bodies, a prototype's primitive)."""
    return list(walk_items([item]))


def _extent(node: D.Node) -> tuple[int, int]:
    """The span of a definition from `def` to its last statement or nested definition."""
    end = node.end
    for item in node.items:
        end = max(end, item.end)
    for d in node.definitions:
        end = max(end, _extent(d)[1])
    return node.start, end


def _innermost(description: D.Description, start: int, end: int):
    """The innermost item around [start, end), else the innermost definition (None for the script)."""
    best_node = None
    node = description.root
    while True:
        for d in node.definitions:
            a, b = _extent(d)
            if a <= start and end <= b + 1:
                best_node = node = d
                break
        else:
            break
    item = _item_in(node.items, start, end)
    return item if item is not None else best_node


def _innermost_item(description: D.Description, start: int, end: int):
    """The innermost item around [start, end), or None."""
    found = _innermost(description, start, end)
    return None if found is None or isinstance(found, D.Node) else found


def _item_in(items, start: int, end: int):
    for it in items:
        if it.start <= start and end <= it.end + 1 and it.start >= 0:
            t = type(it)
            if t is D.If:
                inner = _item_in(it.then, start, end) or (_item_in(it.orelse, start, end) if it.orelse else None)
                return inner or it
            if t is D.For:
                return _item_in(it.body, start, end) or it
            return it
    return None


def script_name(path: str) -> str:
    return os.path.basename(path)
