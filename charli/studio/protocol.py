"""The studio's messages: what travels over the WebSocket, and how it is packed.

In: Python values (a scene delta's arrays, diagnostics, spans). Out: WebSocket
frames. Control messages are JSON text frames, `{"type": ..., ...}`, in both
directions. Scene messages (server to client) are binary frames, so that
matrices travel as float32 and not as decimal text::

    u32 header length (little-endian) | header (JSON, UTF-8) | padding to 4 | payload

The header names the payload's sections in order (`"sections": [[name, dtype,
count], ...]`, dtype "f32" or "u32"); the client cuts the payload into typed
arrays by those counts. Matrices are column-major (as WebGL and three.js read
them), 16 floats each.

Positions: the editor (CodeMirror, JavaScript strings) counts UTF-16 code
units; Python counts code points. `Offsets` converts between them, and
`apply_changes` applies a CodeMirror change set in UTF-16 units, so a script
with characters outside the Basic Multilingual Plane (an emoji in a comment)
keeps its positions right.
"""

from __future__ import annotations

import bisect
import json
import math
import struct
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from ..errors import CharliError

# the most a client may send in one message: a script of 16 MB as UTF-16 with JSON escapes
MAX_MESSAGE = 64 * 1024 * 1024
# client message types and the fields each must carry (name -> Python type)
CLIENT_MESSAGES: dict[str, dict[str, type | tuple]] = {
    "hello": {"aspect": (int, float)},
    "push": {"version": int, "updates": list},
    "frame": {"frame": int},
    "drag": {"version": int, "from": int, "to": int, "value": (int, float), "text": str},
    "release": {"text": str},
    "pick": {"version": int, "origin": list, "direction": list},
    "cursor": {"version": int, "from": int, "to": int},
    "save": {},
    "resolve": {"action": str},
    "open": {"name": str},
    "include": {"file": str},
    "framing": {"aspect": (int, float), "ask": int},
    "pose": {"version": int, "frame": int, "index": int, "from": int, "to": int, "mode": str, "matrix": list},
    "cue": {"version": int, "frame": int, "from": int, "to": int, "cue": int, "time": (int, float)},
}
RESOLUTIONS = ("reload", "keep-both", "overwrite")
POSE_MODES = ("translate", "rotate", "scale")


class ProtocolError(CharliError):
    """A client message that is not one of the studio's."""


def parse_client(raw: str) -> dict:
    """A client's JSON message, checked against CLIENT_MESSAGES (raises ProtocolError)."""
    try:
        msg = json.loads(raw)
    except (ValueError, RecursionError):
        raise ProtocolError("a message that is not JSON") from None
    if not isinstance(msg, dict) or not isinstance(msg.get("type"), str):
        raise ProtocolError("a message without a type")
    fields = CLIENT_MESSAGES.get(msg["type"])
    if fields is None:
        raise ProtocolError(f"an unknown message type {msg['type']!r}")
    for name, kind in fields.items():
        value = msg.get(name)
        if not isinstance(value, kind) or isinstance(value, bool):
            raise ProtocolError(f"a {msg['type']} message needs `{name}`")
        if isinstance(value, (int, float)) and not _sensible(value):
            raise ProtocolError(f"a {msg['type']} message's `{name}` is out of range: {_short(value)}")
    for name in ("origin", "direction"):
        if name in fields:
            v = msg[name]
            if len(v) != 3 or not all(isinstance(x, (int, float)) and not isinstance(x, bool) and _sensible(x)
                                      for x in v):
                raise ProtocolError(f"`{name}` is three finite numbers")
    if msg["type"] == "resolve" and msg["action"] not in RESOLUTIONS:
        raise ProtocolError(f"`action` is one of {', '.join(RESOLUTIONS)}")
    if msg["type"] == "push":
        for u in msg["updates"]:
            if not (isinstance(u, dict) and isinstance(u.get("clientID"), str) and isinstance(u.get("changes"), list)):
                raise ProtocolError("a push's updates each have a `clientID` and `changes`")
    if msg["type"] == "pose":
        m = msg["matrix"]
        if msg["mode"] not in POSE_MODES:
            raise ProtocolError(f"`mode` is one of {', '.join(POSE_MODES)}")
        if len(m) != 16 or not all(isinstance(x, (int, float)) and not isinstance(x, bool) and math.isfinite(x)
                                   for x in m):
            raise ProtocolError("`matrix` is sixteen finite numbers (column-major)")
    if msg["type"] == "cue" and not math.isfinite(msg["time"]):
        raise ProtocolError("a cue's `time` is a finite number")
    return msg


MAX_INT = 2 ** 53
"""The largest whole number a client may send (a JavaScript number holds whole numbers exactly to it)."""


def _sensible(v: int | float) -> bool:
    """A number a client can mean: a finite float, or an int JavaScript holds exactly."""
    return -MAX_INT <= v <= MAX_INT if isinstance(v, int) else math.isfinite(v)


def _short(v) -> str:
    text = repr(v)
    return text if len(text) <= 24 else f"a number of {len(text)} digits"


def encode_json(msg: dict) -> str:
    return json.dumps(msg, separators=(",", ":"), allow_nan=False)


# ---------------------------------------------------------------- binary scene messages
_DTYPES = {"f32": np.float32, "u32": np.uint32}


@dataclass
class Packet:
    """A binary message under construction: a JSON header and typed sections."""

    header: dict
    sections: list[tuple[str, str, np.ndarray]] = field(default_factory=list)

    def add(self, name: str, dtype: str, values) -> None:
        a = np.ascontiguousarray(values, dtype=_DTYPES[dtype]).reshape(-1)
        self.sections.append((name, dtype, a))

    def encode(self) -> bytes:
        head = dict(self.header)
        head["sections"] = [[n, d, int(a.size)] for n, d, a in self.sections]
        text = json.dumps(head, separators=(",", ":"), allow_nan=False).encode("utf-8")
        pad = (-(4 + len(text))) % 4
        parts = [struct.pack("<I", len(text)), text, b" " * pad]
        parts.extend(a.astype(a.dtype.newbyteorder("<"), copy=False).tobytes() for _, _, a in self.sections)
        return b"".join(parts)


def decode_packet(data: bytes) -> tuple[dict, dict[str, np.ndarray]]:
    """The header and sections of a binary message (the client's reading, for tests and the bench)."""
    (n,) = struct.unpack_from("<I", data, 0)
    header = json.loads(data[4:4 + n].decode("utf-8"))
    offset = 4 + n + ((-(4 + n)) % 4)
    out: dict[str, np.ndarray] = {}
    for name, dtype, count in header["sections"]:
        a = np.frombuffer(data, dtype=np.dtype(_DTYPES[dtype]).newbyteorder("<"), count=count, offset=offset)
        out[name] = a
        offset += 4 * count
    return header, out


# ---------------------------------------------------------------- positions
class Offsets:
    """Converts a text's offsets between code points (Python) and UTF-16 code units (the editor)."""

    def __init__(self, text: str) -> None:
        # the code-point offsets of characters outside the BMP (each takes two UTF-16 units)
        self.astral = [i for i, ch in enumerate(text) if ord(ch) > 0xFFFF] if not text.isascii() else []
        self.length = len(text)

    def to_utf16(self, offset: int) -> int:
        if not self.astral:
            return offset
        return offset + bisect.bisect_left(self.astral, offset)

    def from_utf16(self, unit: int) -> int:
        if not self.astral:
            return max(0, min(unit, self.length))
        lo, hi = 0, self.length
        while lo < hi:   # the least code-point offset whose UTF-16 offset reaches `unit`
            mid = (lo + hi) // 2
            if self.to_utf16(mid) < unit:
                lo = mid + 1
            else:
                hi = mid
        return lo


def utf16_length(text: str) -> int:
    return len(text) if text.isascii() else len(text.encode("utf-16-le", "surrogatepass")) // 2


def apply_changes(text: str, changes: list) -> str:
    """Apply a CodeMirror `ChangeSet.toJSON()` to text: a list whose entries are a number (keep that
    many units) or `[deleted, line, line, ...]` (delete, insert the lines joined by newlines)."""
    wide = not text.isascii() or any(isinstance(c, list) and any(
        isinstance(s, str) and not s.isascii() for s in c[1:]) for c in changes)
    unit = 2 if wide else 1
    data = text.encode("utf-16-le", "surrogatepass") if wide else text.encode("ascii")
    out: list[bytes] = []
    pos = 0
    for c in changes:
        if isinstance(c, int) and not isinstance(c, bool) and c >= 0:
            out.append(data[pos:pos + c * unit])
            pos += c * unit
        elif (isinstance(c, list) and c and isinstance(c[0], int) and not isinstance(c[0], bool) and c[0] >= 0
              and all(isinstance(s, str) for s in c[1:])):
            pos += c[0] * unit
            inserted = "\n".join(c[1:])
            out.append(inserted.encode("utf-16-le", "surrogatepass") if wide else inserted.encode("ascii"))
        else:
            raise ProtocolError("a change set that is not CodeMirror's")
        if pos > len(data):
            raise ProtocolError("a change set longer than the text")
    if pos != len(data):
        raise ProtocolError("a change set that does not cover the text")
    return b"".join(out).decode("utf-16-le", "surrogatepass") if wide else b"".join(out).decode("ascii")


def change_set(text: str, edits: list[tuple[int, int, str]], offsets: "Offsets") -> list:
    """Edits of `text` ((start, end, insert), code points, in order, not overlapping) as a CodeMirror
    `ChangeSet.toJSON()` (UTF-16 units): the inverse of `apply_changes`."""
    out: list = []
    at = 0
    for start, end, insert in edits:
        a, b = offsets.to_utf16(start), offsets.to_utf16(end)
        if a < at or b < a:
            raise ValueError("edits out of order or overlapping")
        if a > at:
            out.append(a - at)
        out.append([b - a, *insert.split("\n")])
        at = b
    total = utf16_length(text)
    if total > at:
        out.append(total - at)
    return out


def diagnostic(err: CharliError, offsets: Offsets, text_length: int) -> dict[str, Any]:
    """One diagnostic for the editor: its span (UTF-16 units), line, column and message."""
    start = err.start if err.start is not None else 0
    end = err.end if err.end is not None else start
    start = max(0, min(start, text_length))
    end = max(start, min(end, text_length))
    message = err.message if not err.hint else f"{err.message} ({err.hint})"
    if err.frame is not None:
        message += f" (at frame {err.frame})"
    return {"from": offsets.to_utf16(start), "to": offsets.to_utf16(end), "line": err.line, "column": err.column,
            "message": message, "severity": "error"}
