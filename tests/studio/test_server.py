"""The studio's server: what it serves, to whom, and what it reads and writes."""

import json
import os
import subprocess
import sys
import time
import urllib.error
import urllib.request
import warnings

import pytest

warnings.filterwarnings("ignore", message="Using `httpx` with `starlette.testclient`")

from starlette.testclient import TestClient  # noqa: E402
from starlette.websockets import WebSocketDisconnect  # noqa: E402

from charli.studio.protocol import decode_packet  # noqa: E402
from charli.studio.server import STATIC, create_app  # noqa: E402
from charli.studio.session import Session  # noqa: E402

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
SCRIPT = "// a box\ncube(1) colour(1, 0, 0);\n"


@pytest.fixture
def script(tmp_path):
    path = tmp_path / "scene.charli"
    path.write_text(SCRIPT)
    (tmp_path / "other.charli").write_text("sphere(1);\n")
    (tmp_path / "secret.txt").write_text("not for the page")
    return path


TOKEN = "s3cret-token"
ORIGIN = {"origin": "http://testserver"}


def client_for(path, token=TOKEN, allow_dir=False, hosts=("testserver",)):
    """A test client of the studio's app, its cookie set as a page's first load sets it."""
    app = create_app(Session(path, allow_dir=allow_dir), token=token, hosts=set(hosts) if hosts else None,
                     watch=False)
    client = TestClient(app, follow_redirects=False)
    if token is not None:
        client.cookies.set("charli_token", token)
    return client


def connect(c, path="/ws"):
    return c.websocket_connect(path, headers=ORIGIN)


# ---------------------------------------------------------------- what is served
def test_the_page_and_its_assets_are_served_with_a_strict_policy(script):
    with client_for(script) as c:
        page = c.get("/")
        assert page.status_code == 200 and "/static/app.js" in page.text
        policy = page.headers["content-security-policy"]
        assert "script-src 'self'" in policy and "unsafe-eval" not in policy and "unsafe-inline" not in policy
        assert "default-src 'none'" in policy
        nonce = policy.split("'nonce-")[1].split("'")[0]
        assert f'content="{nonce}"' in page.text            # the editor's styles, by a fresh nonce
        assert nonce not in c.get("/").headers["content-security-policy"]
        js = c.get("/static/app.js")
        assert js.status_code == 200 and js.headers["content-type"].startswith("text/javascript")
        assert js.headers["x-content-type-options"] == "nosniff"
        assert "eval(" not in js.text and "new Function" not in js.text


@pytest.mark.parametrize("path", [
    "/static/../server.py", "/static/..%2fserver.py", "/static/%2e%2e/session.py", "/static/..%5cserver.py",
    "/../../etc/passwd", "/static/%2e%2e%2f%2e%2e%2fscene.charli", "/scene.charli", "/static/", "/static",
    "/charli/studio/server.py", "/static/app.js/../../server.py", "/static/.gitignore", "/ws/../static/app.js",
])
def test_only_the_static_files_are_served(script, path):
    with client_for(script) as c:
        r = c.get(path)
        if r.status_code == 200:   # a client may normalise the path to a real asset: then it is that asset
            names = {n: open(os.path.join(STATIC, n), "rb").read() for n in os.listdir(STATIC)}
            assert r.content in names.values()
        else:
            assert r.status_code in (404, 405)
        assert "cube(1)" not in r.text and "import" not in r.text[:200]


def test_every_asset_served_is_a_file_of_the_package(script):
    with client_for(script) as c:
        for name in os.listdir(STATIC):
            r = c.get(f"/static/{name}")
            assert r.status_code == 200
            assert r.content == open(os.path.join(STATIC, name), "rb").read()


def test_other_methods_are_refused(script):
    with client_for(script) as c:
        assert c.post("/").status_code in (404, 405)
        assert c.put("/static/app.js", content=b"x").status_code in (404, 405)


def test_an_unknown_host_name_is_refused(script):
    with client_for(script) as c:
        assert c.get("/", headers={"host": "attacker.example:8000"}).status_code == 421


# ---------------------------------------------------------------- the token
def _refused(c, path="/ws", headers=ORIGIN):
    with pytest.raises(WebSocketDisconnect):
        with c.websocket_connect(path, headers=headers) as ws:
            ws.receive_text()
    return True


def test_the_token_is_required_on_every_request_and_moves_into_a_cookie(script):
    app = create_app(Session(script), token="s3cret", hosts={"testserver"}, watch=False)
    with TestClient(app, follow_redirects=False) as c:
        for path in ("/", "/static/app.js", "/static/app.css", "/static/favicon.svg", "/nothing"):
            assert c.get(path).status_code == 403, path
        assert c.get("/?token=wrong").status_code == 403
        assert "cube(1)" not in c.get("/").text
        assert _refused(c)                                          # no token, no cookie
        assert _refused(c, "/ws?token=wrong")
        first = c.get("/?token=s3cret")                              # the URL printed
        assert first.status_code == 303 and first.headers["location"] == "/"   # out of the address bar
        cookie = first.headers["set-cookie"].lower()
        assert "httponly" in cookie and "samesite=strict" in cookie and "charli_token=s3cret" in cookie
        assert c.get("/").status_code == 200 and c.get("/static/app.js").status_code == 200   # by the cookie
        with c.websocket_connect("/ws", headers=ORIGIN) as ws:
            ws.send_text(json.dumps({"type": "hello", "aspect": 1.5}))
            assert json.loads(ws.receive_text())["type"] == "init"
    with TestClient(app) as c, c.websocket_connect("/ws?token=s3cret", headers=ORIGIN) as ws:   # or in its URL
        ws.send_text(json.dumps({"type": "hello", "aspect": 1.5}))
        assert json.loads(ws.receive_text())["type"] == "init"


def test_a_websocket_needs_its_own_origin_and_host(script):
    with client_for(script) as c:
        assert _refused(c, headers={"origin": "http://attacker.example"})
        assert _refused(c, headers={"origin": "http://testserver.attacker.example"})
        assert _refused(c, headers={})                               # a program that says nowhere
        assert _refused(c, headers={"origin": "null"})
        assert _refused(c, headers={"origin": "http://attacker.example", "host": "attacker.example"})
        with c.websocket_connect("/ws", headers=ORIGIN) as ws:
            ws.send_text(json.dumps({"type": "hello", "aspect": 1.5}))
            assert json.loads(ws.receive_text())["type"] == "init"


def test_without_a_token_the_host_and_origin_still_guard(script):
    """--no-token: no token asked, but a wrong Host (DNS rebinding) or a foreign Origin is still refused."""
    with client_for(script, token=None) as c:
        assert c.get("/").status_code == 200
        assert c.get("/", headers={"host": "attacker.example"}).status_code == 421
        assert _refused(c, headers={"origin": "http://attacker.example"})
        assert _refused(c, headers={})
        with c.websocket_connect("/ws", headers=ORIGIN) as ws:
            ws.send_text(json.dumps({"type": "hello", "aspect": 1.5}))
            assert json.loads(ws.receive_text())["type"] == "init"


def _run(args):
    proc = subprocess.Popen([sys.executable, "-m", "charli.cli", "studio", *args], cwd=ROOT,
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    url = proc.stdout.readline().strip()
    return proc, url


def _get(url):
    """The status of a GET as a browser would see it (following the redirect, keeping the cookie)."""
    import http.cookiejar

    opener = urllib.request.build_opener(urllib.request.HTTPCookieProcessor(http.cookiejar.CookieJar()))
    deadline = time.monotonic() + 10
    while True:
        try:
            with opener.open(url, timeout=5) as r:
                return r.status
        except urllib.error.HTTPError as e:
            return e.code
        except urllib.error.URLError:
            if time.monotonic() > deadline:
                raise
            time.sleep(0.1)


def test_charli_studio_needs_the_printed_token_on_loopback_too(script):
    proc, url = _run([str(script)])
    try:
        assert url.startswith("http://127.0.0.1:") and "?token=" in url
        token = url.split("?token=")[1]
        assert len(token) >= 40
        bare = url.split("?")[0]
        assert _get(bare) == 403
        assert _get(url) == 200                                      # (redirected, with the cookie)
        assert _get(bare.replace("127.0.0.1", "localhost") + f"?token={token}") == 200
    finally:
        proc.terminate()
        proc.wait(timeout=10)
    proc, again = _run([str(script)])
    try:
        assert again.split("?token=")[1] != token                     # a new token each run
    finally:
        proc.terminate()
        proc.wait(timeout=10)


def test_charli_studio_no_token_warns(script):
    proc, url = _run([str(script), "--no-token"])
    try:
        assert "token" not in url
        assert _get(url) == 200
    finally:
        proc.terminate()
        _, err = proc.communicate(timeout=10)
    assert "warning: --no-token" in err and "every user of this machine" in err


def test_charli_studio_reports_a_folder_that_does_not_exist(tmp_path):
    r = subprocess.run([sys.executable, "-m", "charli.cli", "studio", str(tmp_path / "no" / "x.charli")],
                       capture_output=True, text=True, timeout=60, cwd=ROOT)
    assert r.returncode == 1 and "no folder" in r.stderr and "Traceback" not in r.stderr


# ---------------------------------------------------------------- the WebSocket
def _hello(ws):
    ws.send_text(json.dumps({"type": "hello", "aspect": 1.5}))
    init = json.loads(ws.receive_text())
    loaded = json.loads(ws.receive_text())
    framing = json.loads(ws.receive_text())
    header, sections = decode_packet(ws.receive_bytes())
    return init, loaded, framing, header


def test_the_websocket_sends_the_script_and_the_scene(script):
    with client_for(script) as c, connect(c) as ws:
        init, loaded, framing, header = _hello(ws)
        assert init["text"] == SCRIPT and init["name"] == "scene.charli" and "cube" in init["names"]["primitives"]
        assert loaded["type"] == "loaded" and loaded["frames"] == {"first": 0, "last": 0, "fps": 24.0}
        assert framing["type"] == "framing" and len(framing["eye"]) == 3
        assert header["type"] == "scene" and header["added"] == 1


def next_of(ws, kind):
    """The next JSON message of a kind (what comes before it, scene packets included, is passed over)."""
    while True:
        m = ws.receive()
        if m.get("text") is not None:
            msg = json.loads(m["text"])
            if msg["type"] == kind:
                return msg


def _push(ws, version, changes, client="c1"):
    ws.send_text(json.dumps({"type": "push", "version": version, "updates": [{"clientID": client, "changes": changes}]}))


def test_an_edit_is_acknowledged_parsed_and_its_errors_come_back_with_positions(script):
    with client_for(script) as c, connect(c) as ws:
        init, *_ = _hello(ws)
        me, n = init["clientID"], len(SCRIPT)
        # CodeMirror's change set: keep everything, insert at the end
        _push(ws, 0, [n, [0, "cube(;"]], me)
        ack = json.loads(ws.receive_text())   # the page's own update, back with its version: accepted
        assert ack == {"type": "updates", "version": 0, "updates": [{"clientID": me, "changes": [n, [0, "cube(;"]]}]}
        diags = json.loads(ws.receive_text())
        assert diags["type"] == "diagnostics" and diags["version"] == 1
        d = diags["items"][0]
        assert (d["line"], d["column"]) == (3, 6) and "expected" in d["message"] and d["from"] == n + 5
        _push(ws, 1, [n + 5, [0, "2)"], 1], me)
        assert json.loads(ws.receive_text())["type"] == "updates"
        loaded = json.loads(ws.receive_text())
        assert loaded["type"] == "loaded" and loaded["version"] == 2 and loaded["dirty"]
        header, _ = decode_packet(ws.receive_bytes())
        assert header["added"] == 1 and header["removed"] == 0 and header["version"] == 2   # the new cube
        # an edit based on an old version is refused as behind: nothing guessed, nothing applied
        assert next_of(ws, "frames") == {"type": "frames", "version": 2, "first": 0, "last": 0, "fps": 24.0}
        _push(ws, 1, [n + 8, [0, "x"]], me)
        assert json.loads(ws.receive_text()) == {"type": "refused", "reason": "behind", "version": 2}
        ws.send_text(json.dumps({"type": "save"}))
        assert json.loads(ws.receive_text())["type"] == "saved"
    assert script.read_text() == SCRIPT + "cube(2);"


def test_two_pages_see_each_others_edits_and_a_stale_push_is_refused(script):
    """The edit the issue lost: page B's edit is applied, A's push based on the text before it is refused
    (A rebases it over B's and pushes again: frontend/src/collab.js), and both pages get the updates."""
    text = "cube(1); cube(2);\n"
    script.write_text(text)
    with client_for(script) as c, connect(c) as a, connect(c) as b:
        ia, *_ = _hello(a)
        ib, *_ = _hello(b)
        assert ia["clientID"] != ib["clientID"]
        _push(b, 0, [14, [1, "4"], 3], ib["clientID"])              # B: 2 -> 4
        assert next_of(b, "updates")["updates"][0]["clientID"] == ib["clientID"]
        got = next_of(a, "updates")                                  # A hears of it
        assert got == {"type": "updates", "version": 0, "updates": [{"clientID": ib["clientID"], "changes": [14, [1, "4"], 3]}]}
        _push(a, 0, [5, [1, "3"], 12], ia["clientID"])               # A: 1 -> 3, made before it heard
        refusal = next_of(a, "refused")
        assert refusal["reason"] == "behind" and refusal["version"] == 1
        _push(a, 1, [5, [1, "3"], 12], ia["clientID"])               # rebased (here: the same positions)
        ack = next_of(a, "updates")
        assert ack["version"] == 1 and ack["updates"][0]["clientID"] == ia["clientID"]
        assert next_of(b, "updates")["updates"][0]["changes"] == [5, [1, "3"], 12]
        assert c.app.state.studio.session.text == "cube(3); cube(4);\n"


def test_a_push_signed_by_another_page_or_not_fitting_the_text_is_refused_with_the_text(script):
    with client_for(script) as c, connect(c) as ws:
        init, *_ = _hello(ws)
        n = len(SCRIPT)
        for version, changes, client in ((0, [n, [0, "x"]], "c999"), (0, [999], init["clientID"]),
                                         (7, [n], init["clientID"]), (0, [n + 5], init["clientID"])):
            _push(ws, version, changes, client)
            refused = json.loads(ws.receive_text())
            assert refused["type"] == "refused" and refused["reason"] != "behind"
            reset = json.loads(ws.receive_text())
            assert reset["type"] == "reset" and reset["text"] == SCRIPT and reset["version"] == 0 and reset["refused"]
        assert c.app.state.studio.session.text == SCRIPT


def test_an_edit_making_the_script_larger_than_the_studio_reads_is_refused(script, monkeypatch):
    """A buffer over 16 MB was saved once, and then nothing could read it again: now the edit is refused."""
    from charli.studio import session as S

    monkeypatch.setattr(S, "MAX_SCRIPT", 4096)
    with client_for(script) as c, connect(c) as ws:
        init, *_ = _hello(ws)
        n = len(SCRIPT)
        _push(ws, 0, [n, [0, "// " + "x" * 5000]], init["clientID"])
        refused = json.loads(ws.receive_text())
        assert refused["type"] == "refused" and "larger than" in refused["reason"]
        assert json.loads(ws.receive_text())["text"] == SCRIPT
        ws.send_text(json.dumps({"type": "save"}))
        assert json.loads(ws.receive_text())["type"] == "saved"
    assert Session(script).text == SCRIPT                               # still readable


def test_a_bad_message_is_answered_not_fatal(script):
    with client_for(script) as c, connect(c) as ws:
        _hello(ws)
        for bad in ("not json", json.dumps({"type": "nope"}), json.dumps({"type": "frame", "frame": "x"}),
                    json.dumps({"type": "push", "version": 0, "updates": [{"changes": [1]}]}),
                    json.dumps({"type": "pose", "version": 0, "frame": 0, "index": 0, "from": 0, "to": 1,
                                "mode": "fly", "matrix": [0] * 16})):
            ws.send_text(bad)
            msg = json.loads(ws.receive_text())
            assert msg["type"] == "error", msg
        ws.send_text(json.dumps({"type": "frame", "frame": 0}))
        decode_packet(ws.receive_bytes())


def test_opening_files_is_refused_without_allow_dir_and_outside_the_folder(script):
    with client_for(script) as c, connect(c) as ws:
        _hello(ws)
        ws.send_text(json.dumps({"type": "open", "name": "other.charli"}))
        assert "--allow-dir" in json.loads(ws.receive_text())["message"]
    with client_for(script, allow_dir=True) as c, connect(c) as ws:
        init, *_ = _hello(ws)
        assert init["scripts"] == ["other.charli", "scene.charli"]
        for name in ("../scene.charli", "/etc/passwd", "secret.txt", "sub/x.charli", "..", ".hidden.charli",
                     "..%2fscene.charli", "scene.charli\0.txt"):
            ws.send_text(json.dumps({"type": "open", "name": name}))
            msg = json.loads(ws.receive_text())
            assert msg["type"] == "error", name
        ws.send_text(json.dumps({"type": "open", "name": "other.charli"}))
        reload = json.loads(ws.receive_text())
        assert reload["type"] == "reset" and reload["text"] == "sphere(1);\n" and reload["name"] == "other.charli"


def test_an_included_files_definitions_are_in_the_outline_and_its_text_is_sent_on_request(tmp_path):
    """The outline names the file an included definition comes from; an "include" message gets that
    file's text, editable only when it is a script beside this one and --allow-dir is on; a file the
    script does not include is refused."""
    lib = tmp_path / "lib"
    lib.mkdir()
    (lib / "shapes.charli").write_text("// shapes\ndef post\n    cube(1) scale(0.2, 2, 0.2);\nend;\n")
    (tmp_path / "near.charli").write_text("def pebble\n    sphere(0.2);\nend;\n")
    script = tmp_path / "scene.charli"
    text = 'include "lib/shapes.charli";\ninclude "near.charli";\npost; pebble;\n'
    script.write_text(text)
    for allow_dir in (False, True):
        with client_for(script, allow_dir=allow_dir) as c, connect(c) as ws:
            init, loaded, *_ = _hello(ws)
            outline = {e["name"]: e for e in loaded["outline"]}
            post = outline["post"]
            assert post["file"] == str(lib / "shapes.charli")
            assert text[post["from"]:post["to"]].startswith('include "lib/shapes.charli"')
            shapes = (lib / "shapes.charli").read_text()
            assert shapes[post["fileFrom"]:post["fileTo"]].startswith("def post")
            ws.send_text(json.dumps({"type": "include", "file": post["file"]}))
            got = next_of(ws, "included")
            assert got == {"type": "included", "file": post["file"], "name": "shapes.charli", "text": shapes,
                           "editable": False}
            ws.send_text(json.dumps({"type": "include", "file": outline["pebble"]["file"]}))
            assert next_of(ws, "included")["editable"] is allow_dir
            ws.send_text(json.dumps({"type": "include", "file": str(tmp_path / "scene.charli")}))
            assert "not a file this script includes" in next_of(ws, "error")["message"]


def test_a_link_out_of_the_folder_is_refused(tmp_path):
    inside = tmp_path / "in"
    inside.mkdir()
    (tmp_path / "outside.charli").write_text("cube(1);\n")
    (inside / "scene.charli").write_text("cube(1);\n")
    os.symlink(tmp_path / "outside.charli", inside / "link.charli")
    session = Session(inside / "scene.charli", allow_dir=True)
    from charli.errors import CharliFileError

    with pytest.raises(CharliFileError):
        session.sibling("link.charli")
    assert session.scripts() == ["scene.charli"]


# ---------------------------------------------------------------- saving
def test_save_writes_atomically_and_keeps_a_backup(script):
    with client_for(script) as c, connect(c) as ws:
        _hello(ws)
        n = len(SCRIPT)
        _push(ws, 0, [n, [0, "sphere(2);"]])
        next_of(ws, "frames")
        ws.send_text(json.dumps({"type": "save"}))
        saved = next_of(ws, "saved")
        assert saved["backup"] == "scene.charli~"
    assert script.read_text() == SCRIPT + "sphere(2);"
    assert (script.parent / "scene.charli~").read_text() == SCRIPT
    assert not [p for p in os.listdir(script.parent) if p.startswith(".scene.charli.")]   # no temp file left


def test_a_file_changed_on_disk_is_a_conflict_and_nothing_is_lost(script):
    with client_for(script) as c, connect(c) as ws:
        _hello(ws)
        n = len(SCRIPT)
        _push(ws, 0, [n, [0, "sphere(2);"]])
        next_of(ws, "frames")
        script.write_text("// theirs\ncone(1, 2);\n")
        ws.send_text(json.dumps({"type": "save"}))
        conflict = next_of(ws, "conflict")
        assert conflict["text"] == "// theirs\ncone(1, 2);\n"
        assert script.read_text() == "// theirs\ncone(1, 2);\n"      # not overwritten
        ws.send_text(json.dumps({"type": "resolve", "action": "keep-both"}))
        reload = json.loads(ws.receive_text())
        assert reload["type"] == "reset" and reload["text"] == "// theirs\ncone(1, 2);\n" and not reload["refused"]
        assert "scene.mine.charli" in reload["reason"] and reload["version"] == 2
    assert (script.parent / "scene.mine.charli").read_text() == SCRIPT + "sphere(2);"
    assert script.read_text() == "// theirs\ncone(1, 2);\n"


def test_overwrite_after_a_conflict_keeps_theirs_as_the_backup(script):
    session = Session(script)
    session.edit(SCRIPT + "torus(1, 0.2);\n")
    script.write_text("theirs;\n")
    assert session.save().status == "conflict"
    outcome = session.resolve("overwrite")
    assert outcome.status == "saved"
    assert script.read_text() == SCRIPT + "torus(1, 0.2);\n"
    assert (script.parent / "scene.charli~").read_text() == "theirs;\n"
    assert session.resolve("reload").text == SCRIPT + "torus(1, 0.2);\n"


def test_line_ends_and_a_new_file(tmp_path):
    crlf = tmp_path / "dos.charli"
    crlf.write_bytes(b"cube(1);\r\nsphere(1);\r\n")
    session = Session(crlf)
    assert session.text == "cube(1);\nsphere(1);\n"
    session.edit("cube(2);\nsphere(1);\n")
    session.save()
    assert crlf.read_bytes() == b"cube(2);\r\nsphere(1);\r\n"
    new = Session(tmp_path / "new.charli")
    assert new.text == "" and not new.dirty
    new.edit("cube(1);\n")
    assert new.save().backup is None and (tmp_path / "new.charli").read_text() == "cube(1);\n"


def test_a_change_on_disk_reloads_a_clean_editor_and_warns_a_dirty_one(script):
    import asyncio

    from charli.studio.server import Studio, on_disk_change

    class Sink:
        def __init__(self):
            self.got = []

        async def post(self, msg):
            self.got.append(msg)

    session = Session(script)
    studio = Studio(session)
    sink = Sink()
    studio.connections.add(sink)
    script.write_text("cone(1, 1);\n")
    asyncio.run(on_disk_change(studio))
    assert sink.got[-1]["type"] == "_changed" and session.text == "cone(1, 1);\n"
    entries, version = session.since(0)
    assert version == 1 and entries[0].text == "cone(1, 1);\n"        # a reset in the edit log
    asyncio.run(on_disk_change(studio))          # nothing new on disk: nothing said
    assert len(sink.got) == 1
    session.edit("cone(2, 1);\n")
    script.write_text("cylinder(1, 1);\n")
    asyncio.run(on_disk_change(studio))
    assert sink.got[-1]["type"] == "disk-changed" and session.text == "cone(2, 1);\n"


def test_the_watcher_follows_the_file(script):
    """watchfiles: a write from outside reaches the page as a reload."""
    app = create_app(Session(script), token=None, hosts={"testserver"}, watch=True)
    with TestClient(app) as c, connect(c) as ws:
        _hello(ws)
        time.sleep(0.3)
        script.write_text("// from outside\nsphere(0.5);\n")
        msg = json.loads(ws.receive_text())
        assert msg["type"] == "reset" and msg["text"] == "// from outside\nsphere(0.5);\n" and not msg["refused"]


# ---------------------------------------------------------------- another user of the machine
# a client of the studio in the standard library alone (it runs under the system's Python, as `nobody`):
# the page, then the WebSocket's handshake with the page's own Origin and, once in, the `hello`
INTRUDER = r'''
import base64, http.client, json, os, socket, struct, sys, urllib.parse
url, token = sys.argv[1], sys.argv[2]
u = urllib.parse.urlsplit(url)
out = {}
c = http.client.HTTPConnection(u.hostname, u.port, timeout=10)
c.request("GET", "/")
out["page"] = c.getresponse().status
s = socket.create_connection((u.hostname, u.port), timeout=10)
key = base64.b64encode(os.urandom(16)).decode()
path = "/ws" + (f"?token={token}" if token else "")
s.sendall((f"GET {path} HTTP/1.1\r\nHost: {u.netloc}\r\nUpgrade: websocket\r\nConnection: Upgrade\r\n"
           f"Sec-WebSocket-Key: {key}\r\nSec-WebSocket-Version: 13\r\nOrigin: http://{u.netloc}\r\n\r\n").encode())
head = b""
while b"\r\n\r\n" not in head:
    head += s.recv(1)
status = int(head.split(b" ")[1])
if status != 101:
    out["ws"] = status
else:
    body = json.dumps({"type": "hello", "aspect": 1}).encode()
    mask = os.urandom(4)
    s.sendall(bytes([0x81, 0x80 | len(body)]) + mask + bytes(b ^ mask[i % 4] for i, b in enumerate(body)))
    b0, b1 = s.recv(1)[0], s.recv(1)[0]
    n = b1 & 0x7F
    if n == 126:
        n = struct.unpack(">H", s.recv(2))[0]
    elif n == 127:
        n = struct.unpack(">Q", s.recv(8))[0]
    data = b""
    while len(data) < n:
        data += s.recv(n - len(data))
    out["init"] = json.loads(data)["type"]
print(json.dumps(out))
'''
SYSTEM_PYTHON = "/usr/bin/python3"


def _as_nobody(args):
    import pwd

    nobody = pwd.getpwnam("nobody")

    def become():
        os.setgid(nobody.pw_gid)
        os.setuid(nobody.pw_uid)

    return subprocess.run([SYSTEM_PYTHON, "-c", INTRUDER, *args], capture_output=True, text=True, timeout=60,
                          preexec_fn=become, cwd="/", env={"PATH": "/usr/bin:/bin"})


def test_another_user_of_the_machine_can_neither_read_nor_change_the_script(tmp_path):
    """Bug: run as another uid (`nobody`), a client replaced a root-owned 0644 script through the studio,
    and its `init` message handed the text to anyone who connected."""
    if not hasattr(os, "setuid") or os.geteuid() != 0:
        pytest.skip("needs to run as root to start a client as another user (os.setuid)")
    if not os.access(SYSTEM_PYTHON, os.X_OK):
        pytest.skip(f"no system Python at {SYSTEM_PYTHON} for the other user's client")
    try:
        import pwd

        pwd.getpwnam("nobody")
    except KeyError:
        pytest.skip("this machine has no user `nobody`")
    os.chmod(tmp_path, 0o755)
    script = tmp_path / "scene.charli"
    script.write_text(SCRIPT)
    os.chmod(script, 0o644)
    proc, url = _run([str(script)])
    try:
        assert _get(url) == 200                                      # the studio is up
        probe = _as_nobody([url, ""])
        if probe.returncode != 0 and ("Operation not permitted" in probe.stderr or "Permission denied" in probe.stderr):
            pytest.skip(f"this machine does not let `nobody` run the client: {probe.stderr.strip()[-200:]}")
        assert probe.returncode == 0, probe.stderr
        assert json.loads(probe.stdout) == {"page": 403, "ws": 403}  # no token: nothing
        guessed = _as_nobody([url, "a-guess"])
        assert json.loads(guessed.stdout) == {"page": 403, "ws": 403}
        # the same client given the token gets in: what stops the others is the token alone
        token = url.split("?token=")[1]
        let_in = _as_nobody([url, token])
        assert json.loads(let_in.stdout) == {"page": 403, "init": "init"}
    finally:
        proc.terminate()
        proc.wait(timeout=10)
    assert script.read_text() == SCRIPT
