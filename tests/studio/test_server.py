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


def client_for(path, token=None, allow_dir=False, hosts=("testserver",)):
    app = create_app(Session(path, allow_dir=allow_dir), token=token, hosts=set(hosts) if hosts else None,
                     watch=False)
    return TestClient(app)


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
def test_a_token_is_required_when_one_is_set(script):
    with client_for(script, token="s3cret", hosts=None) as c:
        assert c.get("/").status_code == 403
        assert c.get("/static/app.js").status_code == 403
        assert c.get("/?token=wrong").status_code == 403
        page = c.get("/?token=s3cret")
        assert page.status_code == 200
        assert "httponly" in page.headers["set-cookie"].lower()
        assert c.get("/static/app.js").status_code == 200    # now by the cookie
        with pytest.raises(WebSocketDisconnect):
            with TestClient(c.app).websocket_connect("/ws") as ws:
                ws.receive_text()
        with c.websocket_connect("/ws?token=s3cret") as ws:
            ws.send_text(json.dumps({"type": "hello", "aspect": 1.5}))
            assert json.loads(ws.receive_text())["type"] == "init"


def test_a_websocket_from_another_origin_is_refused(script):
    with client_for(script) as c:
        with pytest.raises(WebSocketDisconnect):
            with c.websocket_connect("/ws", headers={"origin": "http://attacker.example"}) as ws:
                ws.receive_text()
        with c.websocket_connect("/ws", headers={"origin": "http://testserver"}) as ws:
            ws.send_text(json.dumps({"type": "hello", "aspect": 1.5}))
            assert json.loads(ws.receive_text())["type"] == "init"


def _run(args):
    proc = subprocess.Popen([sys.executable, "-m", "charli.cli", "studio", *args], cwd=ROOT,
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    url = proc.stdout.readline().strip()
    return proc, url


def _get(url):
    deadline = time.monotonic() + 10
    while True:
        try:
            with urllib.request.urlopen(url, timeout=5) as r:
                return r.status
        except urllib.error.HTTPError as e:
            return e.code
        except urllib.error.URLError:
            if time.monotonic() > deadline:
                raise
            time.sleep(0.1)


def test_charli_studio_listens_on_loopback_without_a_token(script):
    proc, url = _run([str(script)])
    try:
        assert url.startswith("http://127.0.0.1:") and "token" not in url
        assert _get(url) == 200
    finally:
        proc.terminate()
        proc.wait(timeout=10)


def test_charli_studio_with_a_host_needs_the_printed_token(script):
    proc, url = _run([str(script), "--host", "127.0.0.1"])
    try:
        assert "?token=" in url
        bare = url.split("?")[0]
        assert _get(bare) == 403
        assert _get(url) == 200
    finally:
        proc.terminate()
        proc.wait(timeout=10)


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
    with client_for(script) as c, c.websocket_connect("/ws") as ws:
        init, loaded, framing, header = _hello(ws)
        assert init["text"] == SCRIPT and init["name"] == "scene.charli" and "cube" in init["names"]["primitives"]
        assert loaded["type"] == "loaded" and loaded["frames"] == {"first": 0, "last": 0, "fps": 24.0}
        assert framing["type"] == "framing" and len(framing["eye"]) == 3
        assert header["type"] == "scene" and header["added"] == 1


def test_an_edit_is_parsed_and_its_errors_come_back_with_positions(script):
    with client_for(script) as c, c.websocket_connect("/ws") as ws:
        init, *_ = _hello(ws)
        n = len(SCRIPT)
        # CodeMirror's change set: keep everything, insert at the end
        ws.send_text(json.dumps({"type": "edit", "version": 0, "changes": [n, [0, "cube(;"]], "length": n + 6}))
        diags = json.loads(ws.receive_text())
        assert diags["type"] == "diagnostics" and diags["version"] == 1
        d = diags["items"][0]
        assert (d["line"], d["column"]) == (3, 6) and "expected" in d["message"] and d["from"] == n + 5
        ws.send_text(json.dumps({"type": "edit", "version": 1, "changes": [n + 5, [0, "2)"], 1], "length": n + 8}))
        loaded = json.loads(ws.receive_text())
        assert loaded["type"] == "loaded" and loaded["version"] == 2 and loaded["dirty"]
        header, _ = decode_packet(ws.receive_bytes())
        assert header["added"] == 1 and header["removed"] == 0   # the new cube; the red one stays
        # an edit based on an old version: the server's text comes back
        ws.send_text(json.dumps({"type": "edit", "version": 0, "changes": [n + 8], "length": n + 8}))
        resync = json.loads(ws.receive_text())
        assert resync["type"] == "resync" and resync["text"] == SCRIPT + "cube(2);"


def test_a_bad_message_is_answered_not_fatal(script):
    with client_for(script) as c, c.websocket_connect("/ws") as ws:
        _hello(ws)
        for bad in ("not json", json.dumps({"type": "nope"}), json.dumps({"type": "frame", "frame": "x"}),
                    json.dumps({"type": "edit", "version": 0, "changes": [999], "length": 3})):
            ws.send_text(bad)
            msg = json.loads(ws.receive_text())
            assert msg["type"] in ("error", "resync"), msg
        ws.send_text(json.dumps({"type": "frame", "frame": 0}))
        decode_packet(ws.receive_bytes())


def test_opening_files_is_refused_without_allow_dir_and_outside_the_folder(script):
    with client_for(script) as c, c.websocket_connect("/ws") as ws:
        _hello(ws)
        ws.send_text(json.dumps({"type": "open", "name": "other.charli"}))
        assert "--allow-dir" in json.loads(ws.receive_text())["message"]
    with client_for(script, allow_dir=True) as c, c.websocket_connect("/ws") as ws:
        init, *_ = _hello(ws)
        assert init["scripts"] == ["other.charli", "scene.charli"]
        for name in ("../scene.charli", "/etc/passwd", "secret.txt", "sub/x.charli", "..", ".hidden.charli",
                     "..%2fscene.charli", "scene.charli\0.txt"):
            ws.send_text(json.dumps({"type": "open", "name": name}))
            msg = json.loads(ws.receive_text())
            assert msg["type"] == "error", name
        ws.send_text(json.dumps({"type": "open", "name": "other.charli"}))
        reload = json.loads(ws.receive_text())
        assert reload["type"] == "reload" and reload["text"] == "sphere(1);\n"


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
    with client_for(script) as c, c.websocket_connect("/ws") as ws:
        _hello(ws)
        n = len(SCRIPT)
        ws.send_text(json.dumps({"type": "edit", "version": 0, "changes": [n, [0, "sphere(2);"]], "length": n + 10}))
        json.loads(ws.receive_text()), ws.receive_bytes()
        ws.send_text(json.dumps({"type": "save", "version": 1}))
        saved = json.loads(ws.receive_text())
        assert saved["type"] == "saved" and saved["backup"] == "scene.charli~"
    assert script.read_text() == SCRIPT + "sphere(2);"
    assert (script.parent / "scene.charli~").read_text() == SCRIPT
    assert not [p for p in os.listdir(script.parent) if p.startswith(".scene.charli.")]   # no temp file left


def test_a_file_changed_on_disk_is_a_conflict_and_nothing_is_lost(script):
    with client_for(script) as c, c.websocket_connect("/ws") as ws:
        _hello(ws)
        n = len(SCRIPT)
        ws.send_text(json.dumps({"type": "edit", "version": 0, "changes": [n, [0, "sphere(2);"]], "length": n + 10}))
        ws.receive_text(), ws.receive_bytes()
        script.write_text("// theirs\ncone(1, 2);\n")
        ws.send_text(json.dumps({"type": "save", "version": 1}))
        conflict = json.loads(ws.receive_text())
        assert conflict["type"] == "conflict" and conflict["text"] == "// theirs\ncone(1, 2);\n"
        assert script.read_text() == "// theirs\ncone(1, 2);\n"      # not overwritten
        ws.send_text(json.dumps({"type": "resolve", "action": "keep-both"}))
        reload = json.loads(ws.receive_text())
        assert reload["type"] == "reload" and reload["text"] == "// theirs\ncone(1, 2);\n"
        assert "scene.mine.charli" in reload["reason"]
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
    assert sink.got[-1]["type"] == "reload" and session.text == "cone(1, 1);\n"
    asyncio.run(on_disk_change(studio))          # nothing new on disk: nothing said
    assert len(sink.got) == 1
    session.edit("cone(2, 1);\n")
    script.write_text("cylinder(1, 1);\n")
    asyncio.run(on_disk_change(studio))
    assert sink.got[-1]["type"] == "disk-changed" and session.text == "cone(2, 1);\n"


def test_the_watcher_follows_the_file(script):
    """watchfiles: a write from outside reaches the page as a reload."""
    app = create_app(Session(script), hosts={"testserver"}, watch=True)
    with TestClient(app) as c, c.websocket_connect("/ws") as ws:
        _hello(ws)
        time.sleep(0.3)
        script.write_text("// from outside\nsphere(0.5);\n")
        msg = json.loads(ws.receive_text())
        assert msg["type"] == "reload" and msg["text"] == "// from outside\nsphere(0.5);\n"


def test_the_built_page_is_in_step_with_its_sources():
    """charli/studio/static is built from frontend/ (make studio-assets); the copied files must match."""
    front = os.path.join(ROOT, "frontend")
    for built, source in (("index.html", "index.html"), ("app.css", "style.css"), ("favicon.svg", "favicon.svg")):
        with open(os.path.join(STATIC, built), "rb") as a, open(os.path.join(front, source), "rb") as b:
            assert a.read() == b.read(), f"{built} differs from frontend/{source}: run make studio-assets"
    assert os.path.getsize(os.path.join(STATIC, "app.js")) > 100_000
