"""One page connected over the WebSocket: its messages in, in order, and its answers out.

In: the client's messages (`protocol.CLIENT_MESSAGES`) and notices from the
rest of the studio (another page's edit, a change on disk). Out: JSON answers
and binary scene packets, all sent by this connection's own task, in order.

Messages that arrive while the worker thread computes are handled together:
a run of edits is applied in order and parsed once, and of a run of drags or
cursor moves only the last is done (the earlier ones are already out of
date). Every frame asked for is answered: the page keeps count of the frames
in flight (its timeline plays ahead of what it draws).
"""

from __future__ import annotations

import asyncio
import logging
import traceback
from typing import Any

from ..errors import CharliError
from .protocol import ProtocolError, apply_changes, encode_json, parse_client, utf16_length
from .view import SceneView

log = logging.getLogger("charli.studio")
# of these only the last of a run is answered (a frame is always answered: the page counts its replies)
LATEST_ONLY = {"drag", "cursor", "framing"}
EDITS = {"edit", "text"}


class Connection:
    """A page's connection: a `SceneView` of the session's script, and the queue of its messages."""

    def __init__(self, studio, ws) -> None:
        self.studio = studio
        self.session = studio.session
        self.ws = ws
        self.view = SceneView(self.session.path, self.session.include_dirs)
        self.inbox: list[dict] = []
        self.wake = asyncio.Event()
        self.aspect = 16 / 9
        self.bytes_sent = 0
        self.packets_sent = 0

    # ---------------------------------------------------------------- the loop
    async def post(self, msg: dict) -> None:
        """Queue a notice from elsewhere in the studio (sent in order with this connection's answers)."""
        self.inbox.append({"type": "_notice", "msg": msg})
        self.wake.set()

    async def _read(self) -> None:
        try:
            while True:
                m = await self.ws.receive()
                if m["type"] == "websocket.disconnect":
                    break
                text = m.get("text")
                try:
                    if text is None:
                        raise ProtocolError("the studio's messages are JSON text")
                    self.inbox.append(parse_client(text))
                except ProtocolError as err:
                    self.inbox.append({"type": "_error", "message": err.message})
                self.wake.set()
        finally:
            self.inbox.append({"type": "_closed"})
            self.wake.set()

    async def run(self) -> None:
        reader = asyncio.create_task(self._read())
        try:
            while True:
                await self.wake.wait()
                self.wake.clear()
                batch, self.inbox = self.inbox, []
                closed = any(m["type"] == "_closed" for m in batch)
                batch = [m for m in batch if m["type"] != "_closed"]
                if batch:
                    out, others = await asyncio.to_thread(self.handle_batch, batch)
                    if not closed:
                        for item in out:
                            await self._send(item)
                    for msg in others:
                        await self.studio.broadcast(msg, but=self)
                if closed:
                    return
        finally:
            reader.cancel()

    async def _send(self, item: Any) -> None:
        if isinstance(item, bytes):
            self.bytes_sent += len(item)
            self.packets_sent += 1
            await self.ws.send_bytes(item)
        else:
            await self.ws.send_text(item)

    # ---------------------------------------------------------------- the work (in a worker thread)
    def handle_batch(self, batch: list[dict]) -> tuple[list, list[dict]]:
        """Answers for a batch of messages, and notices for the other connections."""
        out: list = []
        others: list[dict] = []
        pending_load = False
        for i, msg in enumerate(batch):
            kind = msg["type"]
            following = batch[i + 1]["type"] if i + 1 < len(batch) else None
            if kind in LATEST_ONLY and following == kind:
                continue
            try:
                pending_load |= self.handle(msg, out, others)
            except CharliError as err:
                out.append(encode_json({"type": "error", "message": err.message}))
            except Exception as exc:  # a bug: say so, keep the connection
                log.error("studio: %s", traceback.format_exc())
                out.append(encode_json({"type": "error", "message": f"internal error: {exc!r}"}))
            if pending_load and following not in EDITS:
                self.load(out)
                pending_load = False
        return out, others

    def handle(self, msg: dict, out: list, others: list[dict]) -> bool:
        """Answer one message; True when the session's text changed and must be parsed."""
        kind = msg["type"]
        session, view = self.session, self.view
        if kind == "_notice":
            notice = msg["msg"]
            out.append(encode_json(notice))
            if notice["type"] in ("reload", "text"):
                view.path = session.path
                return True
            return False
        if kind == "_error":
            out.append(encode_json({"type": "error", "message": msg["message"]}))
        elif kind == "hello":
            self.aspect = float(msg["aspect"])
            out.append(encode_json(self.init_message()))
            return True
        elif kind == "edit":
            with session.lock:
                if msg["version"] != session.version:
                    out.append(encode_json({"type": "resync", "text": session.text, "version": session.version}))
                    return False
                text = apply_changes(session.text, msg["changes"])
                if utf16_length(text) != msg["length"]:
                    out.append(encode_json({"type": "resync", "text": session.text, "version": session.version}))
                    return False
                version = session.edit(text)
            others.append({"type": "text", "text": text, "version": version})
            return True
        elif kind == "text":
            version = session.edit(msg["text"])
            others.append({"type": "text", "text": msg["text"], "version": version})
            out.append(encode_json({"type": "version", "version": version}))
            return True
        elif kind == "frame":
            if view.loaded:
                packet, diags = view.goto(msg["frame"])
                self.scene(out, packet, diags)
        elif kind == "drag":
            self.require_current()
            start, end = view.offsets.from_utf16(msg["from"]), view.offsets.from_utf16(msg["to"])
            packet, diags = view.drag_to(start, end, float(msg["value"]), msg["text"])
            self.scene(out, packet, diags)
        elif kind == "release":
            if view.loaded:
                view.release()
        elif kind == "pick":
            hit = view.pick(msg["origin"], msg["direction"]) if self.current else None
            out.append(encode_json({"type": "picked", "hit": hit}))
        elif kind == "cursor":
            ids = []
            if self.current:
                ids = view.instances_of(view.offsets.from_utf16(msg["from"]), view.offsets.from_utf16(msg["to"]))
            out.append(encode_json({"type": "highlight", "ids": ids}))
        elif kind == "framing":
            self.aspect = float(msg["aspect"])
            if view.loaded:
                out.append(encode_json({"type": "framing", **view.framing(self.aspect)}))
        elif kind == "save":
            outcome = session.save()
            if outcome.status == "conflict":
                out.append(encode_json({"type": "conflict", "text": outcome.text,
                                        "message": f"{session.name} changed on disk since it was read"}))
            else:
                saved = {"type": "saved", "version": session.version, "backup": _name(outcome.backup)}
                out.append(encode_json(saved))
                others.append(saved)
        elif kind == "resolve":
            outcome = session.resolve(msg["action"])
            if outcome.status == "saved":
                saved = {"type": "saved", "version": session.version, "backup": _name(outcome.backup)}
                out.append(encode_json(saved))
                others.append(saved)
            else:
                reason = (f"your version was kept as {_name(outcome.copy)}; reloaded {session.name}"
                          if outcome.copy else f"reloaded {session.name}")
                reload = {"type": "reload", "text": session.text, "version": session.version, "reason": reason}
                out.append(encode_json(reload))
                others.append(reload)
                return True
        elif kind == "include":  # the text of an included file, to show its definitions (read-only)
            out.append(encode_json({"type": "included", **view.included(msg["file"], session)}))
        elif kind == "open":
            session.switch(msg["name"])
            view.path = session.path
            reload = {"type": "reload", "text": session.text, "version": session.version, "name": session.name,
                      "reason": f"opened {session.name}"}
            self.view = SceneView(session.path, session.include_dirs)
            self.view.frame = view.frame
            out.append(encode_json(reload))
            others.append(reload)
            return True
        return False

    # ---------------------------------------------------------------- helpers
    @property
    def current(self) -> bool:
        """Whether the scene shown is the one of the editor's text (it is not while that has errors)."""
        return self.view.loaded and self.view.text == self.session.text

    def require_current(self) -> None:
        if not self.current:
            raise CharliError("the script has errors: fix them to drag its numbers")

    def init_message(self) -> dict:
        s = self.session
        return {"type": "init", "name": s.name, "text": s.text, "version": s.version, "dirty": s.dirty,
                "allowDir": s.allow_dir, "scripts": s.scripts(), "names": registry_names()}

    def load(self, out: list) -> None:
        """Parse the session's text; diagnostics, or the outline and frames and the scene."""
        view = self.view
        with self.session.lock:
            text, version = self.session.text, self.session.version
        first = not view.loaded
        diags = view.load(text) if text != view.text or not view.loaded else []
        if diags:
            out.append(encode_json({"type": "diagnostics", "version": version, "items": diags}))
            return
        out.append(encode_json({"type": "loaded", "version": version, "outline": view.outline(),
                                "frames": view.frames(), "dirty": self.session.dirty, "diagnostics": []}))
        if first:
            out.append(encode_json({"type": "framing", **view.framing(self.aspect)}))
        self.scene(out, view.sync(), [])

    def scene(self, out: list, packet, diags: list[dict]) -> None:
        if packet is not None:
            out.append(packet.encode())
        if diags:
            out.append(encode_json({"type": "diagnostics", "version": self.session.version, "items": diags,
                                    "frame": self.view.frame}))


def registry_names() -> dict[str, list[str]]:
    """The names a script may use, by kind, for the editor's highlighting (plug-ins' too)."""
    from ..kernel.registry import Registry

    reg = Registry.default()
    return {"primitives": sorted(reg.primitives), "transforms": sorted(reg.transforms),
            "attributes": sorted(reg.attributes), "operations": sorted(reg.operations),
            "functions": sorted({*reg.builtins, *reg.interpolations})}


def _name(path: str | None) -> str | None:
    import os

    return os.path.basename(path) if path else None
