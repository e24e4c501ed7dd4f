"""One page connected over the WebSocket: its messages in, in order, and its answers out.

In: the client's messages (`protocol.CLIENT_MESSAGES`) and notices from the
rest of the studio (another page's edit, a change on disk). Out: JSON answers
and binary scene packets, all sent by this connection's own task, in order.

Edits travel as CodeMirror change sets through the page's `Feed` (`collab.py`):
a push is answered with the updates the page lacks, its own among them (their
acknowledgement), and every other page is told to catch up. Messages that
refer to positions in the text (drags, picks, cursors, poses, cues) carry the
version of the text they were made on, and are answered only when the scene
shown is of that version (else `stale`: the page asks again once in step).

Messages that arrive while the worker thread computes are handled together:
a run of pushes is applied in order and the text parsed once, and of a run of
drags or cursor moves only the last is done (the earlier ones are already out
of date). Every frame asked for is answered: the page keeps count of the
frames in flight (its timeline plays ahead of what it draws).
"""

from __future__ import annotations

import asyncio
import logging
import traceback
from typing import Any

from ..errors import CharliError
from .collab import Feed
from .protocol import ProtocolError, encode_json, parse_client
from .view import SceneView
from ..kernel.registry import Registry

log = logging.getLogger("charli.studio")
# of these only the last of a run is answered (a frame is always answered: the page counts its replies)
LATEST_ONLY = {"drag", "cursor", "framing", "pose"}
EDITS = {"push", "_changed"}
CHANGED = {"type": "_changed"}


class Connection:
    """A page's connection: its share of the edit stream, a `SceneView` of the script, its queue of messages."""

    def __init__(self, studio, ws) -> None:
        self.studio = studio
        self.session = studio.session
        self.ws = ws
        self.feed = Feed(self.session, studio.new_client())
        self.view = SceneView(self.session.path, self.session.include_dirs)
        self.inbox: list[dict] = []
        self.wake = asyncio.Event()
        self.aspect = 16 / 9
        self.bytes_sent = 0
        self.packets_sent = 0
        self.started = False
        self.deferred: list[dict] = []      # work for the next batch (queued once this one's answers are out)
        self.frames_of: int | None = None   # the text version whose frames were last sent

    # ---------------------------------------------------------------- the loop
    async def post(self, msg: dict) -> None:
        """Queue a notice from elsewhere in the studio (sent in order with this connection's answers)."""
        self.inbox.append({"type": "_notice", "msg": msg} if msg is not CHANGED else CHANGED)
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
                    if self.deferred:
                        self.inbox.extend(self.deferred)
                        self.deferred = []
                        self.wake.set()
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
                out.append(encode_json({"type": "error", "message": err.message, "of": kind}))
            except Exception as exc:  # a bug: say so, keep the connection
                log.error("studio: %s", traceback.format_exc())
                out.append(encode_json({"type": "error", "message": f"internal error: {exc!r}", "of": kind}))
            if pending_load and following not in EDITS:
                self.load(out)
                pending_load = False
        return out, others

    def handle(self, msg: dict, out: list, others: list[dict]) -> bool:
        """Answer one message; True when the session's text changed and must be parsed."""
        kind = msg["type"]
        session, view = self.session, self.view
        if kind == "_changed":
            if not self.started:
                return False
            out.extend(encode_json(m) for m in self.feed.catch_up())
            return True
        if kind == "_notice":
            out.append(encode_json(msg["msg"]))
            return False
        if kind == "_frames":
            if view.loaded and view.version != self.frames_of:
                self.frames_of = view.version
                out.append(encode_json({"type": "frames", "version": view.version, **view.frames()}))
            return False
        if kind == "_error":
            out.append(encode_json({"type": "error", "message": msg["message"]}))
        elif kind == "hello":
            self.aspect = float(msg["aspect"])
            out.append(encode_json(self.init_message()))
            self.started = True
            return True
        elif kind == "push":
            answers, changed = self.feed.push(msg["version"], msg["updates"])
            out.extend(encode_json(m) for m in answers)
            if changed:
                others.append(CHANGED)
            return changed
        elif kind == "frame":
            if view.loaded:
                packet, diags = view.goto(msg["frame"])
                self.scene(out, packet, diags)
        elif kind == "drag":
            if not self.in_step(msg, out):
                return False
            start, end = view.offsets.from_utf16(msg["from"]), view.offsets.from_utf16(msg["to"])
            packet, diags = view.drag_to(start, end, float(msg["value"]), msg["text"])
            self.scene(out, packet, diags)
        elif kind == "release":
            if view.loaded:
                view.release(msg["text"])
        elif kind == "pick":
            if self.in_step(msg, out):
                self.scene(out, view.labels(), [])
                hit = view.pick(msg["origin"], msg["direction"])
                out.append(encode_json({"type": "picked", "hit": hit, "version": msg["version"]}))
        elif kind == "cursor":
            if self.in_step(msg, out):
                self.scene(out, view.labels(), [])
                ids = view.statements_at(view.offsets.from_utf16(msg["from"]), view.offsets.from_utf16(msg["to"]))
                out.append(encode_json({"type": "highlight", "statements": ids, "version": msg["version"],
                                        "cues": view.cues_at(view.offsets.from_utf16(msg["from"]))}))
        elif kind == "framing":
            self.aspect = float(msg["aspect"])
            if view.loaded:
                # (the page's `ask` comes back: it drops an answer the user has moved the camera since)
                out.append(encode_json({"type": "framing", "ask": msg["ask"], **view.framing(self.aspect)}))
        elif kind == "pose":
            if self.in_step(msg, out):
                out.append(encode_json({"type": "proposal", "of": "pose", "version": msg["version"],
                                        "phase": _phase(msg), **view.pose(msg)}))
        elif kind == "cue":
            if self.in_step(msg, out):
                out.append(encode_json({"type": "proposal", "of": "cue", "version": msg["version"],
                                        "phase": _phase(msg), **view.move_cue(msg)}))
        elif kind == "save":
            outcome = session.save()
            if outcome.status == "conflict":
                out.append(encode_json({"type": "conflict", "text": outcome.text,
                                        "message": f"{session.name} changed on disk since it was read"}))
            else:
                saved = {"type": "saved", "version": outcome.version, "backup": _name(outcome.backup)}
                out.append(encode_json(saved))
                others.append(saved)
        elif kind == "resolve":
            outcome = session.resolve(msg["action"])
            if outcome.status == "saved":
                saved = {"type": "saved", "version": outcome.version, "backup": _name(outcome.backup)}
                out.append(encode_json(saved))
                others.append(saved)
                return False
            out.extend(encode_json(m) for m in self.feed.catch_up())
            others.append(CHANGED)
            return True
        elif kind == "include":  # the text of an included file, to show its definitions (read-only)
            out.append(encode_json({"type": "included", **view.included(msg["file"], session)}))
        elif kind == "open":
            session.switch(msg["name"])
            out.extend(encode_json(m) for m in self.feed.catch_up())
            others.append(CHANGED)
            return True
        return False

    # ---------------------------------------------------------------- helpers
    def in_step(self, msg: dict, out: list) -> bool:
        """Whether a message made on the page's text at `version` can be answered: the scene shown is
        of that text (else the page is told it was stale, and asks again once in step)."""
        if self.view.matches(msg["version"]):
            return True
        out.append(encode_json({"type": "stale", "of": msg["type"], "version": self.view.version}))
        return False

    def init_message(self) -> dict:
        s = self.session
        text, version = self.feed.start()
        return {"type": "init", "name": s.name, "text": text, "version": version, "clientID": self.feed.client,
                "dirty": s.dirty, "allowDir": s.allow_dir, "scripts": s.scripts(), "names": registry_names()}

    def load(self, out: list) -> None:
        """Parse the session's text; diagnostics, or the outline and frames and the scene."""
        with self.session.lock:
            text, version, path = self.session.text, self.session.version, self.session.path
        if self.view.path != path:   # another script was opened
            frame, self.view = self.view.frame, SceneView(path, self.session.include_dirs)
            self.view.frame = frame
        view = self.view
        first = not view.loaded
        if view.loaded and text == view.text:
            view.version = version
            diags = []
        else:
            diags = view.load(text, version)
        if diags:
            out.append(encode_json({"type": "diagnostics", "version": version, "items": diags}))
            return
        loaded = {"type": "loaded", "version": version, "outline": view.outline(), "dirty": self.session.dirty,
                  "diagnostics": []}
        if first:
            loaded["frames"] = view.frames()
        else:   # (a walk of the whole description: after the scene's packet, not before it)
            self.deferred.append({"type": "_frames"})
        out.append(encode_json(loaded))
        if first:
            out.append(encode_json({"type": "framing", **view.framing(self.aspect)}))
        self.scene(out, view.sync(), [])

    def scene(self, out: list, packet, diags: list[dict]) -> None:
        if packet is not None:
            out.append(packet.encode())
        if diags:
            out.append(encode_json({"type": "diagnostics", "version": self.view.version, "items": diags,
                                    "frame": self.view.frame}))


def registry_names() -> dict[str, list[str]]:
    """The names a script may use, by kind, for the editor's highlighting (plug-ins' too)."""
    reg = Registry.default()
    return {"primitives": sorted(reg.primitives), "transforms": sorted(reg.transforms),
            "attributes": sorted(reg.attributes), "operations": sorted(reg.operations),
            "functions": sorted({*reg.builtins, *reg.interpolations})}


def _phase(msg: dict) -> str | None:
    """Where a drag's request stands ("start", "move", "end"), echoed with its answer (for the page's undo)."""
    phase = msg.get("phase")
    return phase if phase in ("start", "move", "end") else None


def _name(path: str | None) -> str | None:
    import os

    return os.path.basename(path) if path else None
