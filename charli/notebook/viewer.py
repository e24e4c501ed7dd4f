"""The viewer widget: a kernel in, the studio's viewport feed over an anywidget comm out.

The widget holds a studio `SceneView` (`charli.studio.view`): its kernel at
the current frame and the `Mirror` of what the front end holds. A view of
the widget (one per output where it is displayed) says `ready`, and gets the
whole scene; a frame request (the timeline's play and scrub) gets the
packet that brings the views from what they hold to that frame — only what
changed. `update_script` replaces the script of a viewer made from text
(`%%charli` run again): the new realisation is compared with what the views
hold, so an edited number sends the instances it moved, not the scene.
"""

from __future__ import annotations

import pathlib

import anywidget
import traitlets

from ..errors import CharliError
from ..studio.mirror import Mirror
from ..studio.view import SceneView
from ..kernel.kernel import loads

STATIC = pathlib.Path(__file__).parent / "static"


class Viewer(anywidget.AnyWidget):
    """A kernel shown in a notebook: three.js, orbit, a timeline with play and scrub."""

    _esm = STATIC / "widget.js"
    _css = STATIC / "widget.css"

    frame = traitlets.Int(0).tag(sync=True)
    first = traitlets.Int(0).tag(sync=True)
    last = traitlets.Int(0).tag(sync=True)
    fps = traitlets.Float(24.0).tag(sync=True)
    height = traitlets.Int(420).tag(sync=True)
    error = traitlets.Unicode("").tag(sync=True)
    instances = traitlets.Int(0).tag(sync=True)      # primitives drawn at the current frame
    packets = traitlets.Int(0).tag(sync=True)        # packets sent (a whole scene or a delta each)
    last_packet = traitlets.Unicode("").tag(sync=True)  # "scene" or "delta"
    last_bytes = traitlets.Int(0).tag(sync=True)
    updates = traitlets.Int(0).tag(sync=True)        # scripts applied by update_script (%%charli run again)

    def __init__(self, kernel, *, frame: int | None = None, height: int = 420, script: str | None = None,
                 filename: str = "<notebook>", **kwargs) -> None:
        super().__init__(height=height, **kwargs)
        self.view = SceneView(filename)
        self.view.kernel = kernel          # the view's scene is this kernel (its text only when given)
        self.view.text = script if script is not None else ""
        self.view.frame = kernel.frame if frame is None else int(frame)
        if frame is not None:
            kernel.goto_frame(int(frame))
        self._refresh_range()
        self.frame = kernel.frame
        self.on_msg(self._message)

    @classmethod
    def from_script(cls, text: str, filename: str = "<cell>", **options) -> "Viewer":
        """A viewer of a script's text (what `%%charli` makes)."""
        try:
            kernel = loads(text, filename)
        except CharliError as err:
            kernel = loads("", filename)
            viewer = cls(kernel, script="", filename=filename, **options)
            viewer.error = err.format()
            return viewer
        return cls(kernel, script=text, filename=filename, **options)

    @property
    def kernel(self):
        return self.view.kernel

    # -------------------------------------------------------------------- updates
    def _refresh_range(self) -> None:
        r = self.view.frames()
        self.first, self.last, self.fps = r["first"], r["last"], float(r["fps"])
        self.instances = sum(1 for _ in self.view.kernel.realisation.primitives())

    def _send_packet(self, packet, answer: bool = False) -> None:
        data = packet.encode()
        kind = packet.header.get("type", "delta")
        self.send({"type": "packet", "frame": self.view.frame, "answer": answer}, buffers=[data])
        self.packets += 1
        self.last_packet = kind
        self.last_bytes = len(data)

    def _message(self, _widget, content: dict, buffers) -> None:
        kind = content.get("type") if isinstance(content, dict) else None
        if kind == "ready":  # a new view: every view gets the whole scene again
            self.view.mirror = Mirror()
            self._send_packet(self.view.sync())
            aspect = content.get("aspect", 16 / 9)
            try:
                framing = self.view.framing(float(aspect))
            except (CharliError, TypeError, ValueError):
                framing = None
            if framing is not None:
                self.send({"type": "framing", "framing": framing})
        elif kind == "frame":
            self.goto(int(content.get("frame", 0)), answer=True)

    def goto(self, frame: int, answer: bool = False) -> None:
        """Show another frame (as the timeline does)."""
        packet, diagnostics = self.view.goto(frame)
        if packet is None:
            self.error = "\n".join(d.get("message", "") for d in diagnostics)
            return
        self.error = ""
        self.frame = self.view.frame
        self.instances = sum(1 for _ in self.view.kernel.realisation.primitives())
        self._send_packet(packet, answer)

    def update_script(self, text: str) -> None:
        """Replace the script (kept at the current frame); the views get what changed."""
        update = getattr(self.view.kernel, "update_source", None)
        if update is not None and self.view.text:
            try:
                update(text)
                self.view.text = text
                self.view.kernel.goto_frame(self.view.frame)
                diagnostics = []
            except CharliError as err:
                diagnostics = [{"message": err.format()}]
        else:
            diagnostics = self.view.load(text)
        if diagnostics:
            self.error = "\n".join(d.get("message", "") for d in diagnostics)
            return
        self.error = ""
        self.updates += 1
        self._refresh_range()
        self._send_packet(self.view.sync())
