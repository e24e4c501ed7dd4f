"""The studio against hostile input: numbers out of range, a buffer UTF-8 cannot hold, a byte-order mark."""

import json
import os
import warnings

import pytest

warnings.filterwarnings("ignore", message="Using `httpx` with `starlette.testclient`")

from starlette.testclient import TestClient  # noqa: E402

from charli.studio.protocol import ProtocolError, decode_packet, parse_client  # noqa: E402
from charli.studio.server import create_app  # noqa: E402
from charli.studio.session import Session  # noqa: E402


TOKEN = "hostile-token"
ORIGIN = {"origin": "http://testserver"}


def hello(ws) -> dict:
    """The page's greeting; the server's `init` (its clientID, the text)."""
    ws.send_text(json.dumps({"type": "hello", "aspect": 1.5}))
    init = json.loads(ws.receive_text())
    for _ in range(2):
        json.loads(ws.receive_text())
    decode_packet(ws.receive_bytes())
    return init


def client(path):
    c = TestClient(create_app(Session(path), token=TOKEN, hosts={"testserver"}, watch=False))
    c.cookies.set("charli_token", TOKEN)
    return c


def connect(c):
    return c.websocket_connect("/ws", headers=ORIGIN)


def next_of(ws, kind):
    while True:
        m = ws.receive()
        if m.get("text") is not None:
            msg = json.loads(m["text"])
            if msg["type"] == kind:
                return msg


@pytest.mark.parametrize("raw", [
    '{"type": "frame", "frame": ' + "9" * 4000 + "}",
    '{"type": "frame", "frame": 9007199254740993}',
    '{"type": "hello", "aspect": 1e400}',
    '{"type": "framing", "aspect": NaN}',
    '{"type": "drag", "from": 0, "to": 1, "value": -Infinity, "text": "1"}',
    '{"type": "pick", "origin": [0, 0, 1e999], "direction": [0, 0, -1]}',
])
def test_numbers_a_client_cannot_mean_are_refused_by_the_protocol(raw):
    with pytest.raises(ProtocolError):
        parse_client(raw)


def test_a_frame_of_4000_digits_is_answered_with_an_error_and_the_studio_goes_on(tmp_path):
    f = tmp_path / "s.charli"
    f.write_text("cube(1) translatex({ 0 at 0 sec linear 1 at 1 sec });\n")
    with client(f) as c, connect(c) as ws:
        hello(ws)
        ws.send_text('{"type": "frame", "frame": ' + "9" * 4000 + "}")
        msg = json.loads(ws.receive_text())
        assert msg["type"] == "error" and "internal error" not in msg["message"]
        ws.send_text(json.dumps({"type": "frame", "frame": 10 ** 15}))   # in the protocol's range, too far
        diags = json.loads(ws.receive_text())
        assert "too far" in json.dumps(diags)
        ws.send_text(json.dumps({"type": "frame", "frame": 12}))
        decode_packet(ws.receive_bytes())


def test_a_buffer_with_a_lone_surrogate_is_not_saved_and_the_message_says_where(tmp_path):
    f = tmp_path / "s.charli"
    f.write_text("cube(1);\n")
    with client(f) as c, connect(c) as ws:
        init = hello(ws)
        # the page's edit (CodeMirror's change set): keep "cube(1);\n", insert a line with the lone surrogate
        ws.send_text(json.dumps({"type": "push", "version": 0,
                                 "updates": [{"clientID": init["clientID"], "changes": [9, [0, "cube(\udc80);\n"]]}]}))
        next_of(ws, "updates")
        ws.send_text(json.dumps({"type": "save"}))
        msg = next_of(ws, "error")
    assert msg == {"type": "error", "of": "save", "message": "cannot write: the character U+DC80 at line 2, column 6 "
                                               "(a lone surrogate) cannot be written as UTF-8"}
    assert f.read_text() == "cube(1);\n"
    assert sorted(os.listdir(tmp_path)) == ["s.charli"]   # no backup, no temp file


def test_a_byte_order_mark_is_kept_when_the_studio_saves(tmp_path):
    f = tmp_path / "s.charli"
    f.write_bytes(b"\xef\xbb\xbfcube(1);\r\n")
    session = Session(f)
    assert session.text == "cube(1);\n"
    session.edit("cube(2);\n")
    assert session.save().status == "saved"
    assert f.read_bytes() == b"\xef\xbb\xbfcube(2);\r\n"
