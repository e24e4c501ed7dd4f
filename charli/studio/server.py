"""The studio's web server: the page, its assets and one WebSocket, from Starlette under uvicorn.

    charli studio scene.charli            # prints http://127.0.0.1:PORT/ and serves until Ctrl-C

In: a script path and where to listen. Out: an HTTP server that serves the
package's `static/` files (nothing else) and a WebSocket over which the page
edits the script, plays it and saves it (`protocol.py` has the messages).

Security, as Jupyter's, because every local user can reach a loopback port,
and so can a page in any other tab of the user's browser:

- every request and the WebSocket need the token made afresh for each run
  and printed in the URL, on loopback too; the first page load moves it into
  an HttpOnly, SameSite=Strict cookie (named by the port, so two studios on
  one machine keep theirs) and redirects to the bare URL, so the token does
  not stay in the address bar. `--no-token` opts out, with a warning;
- the Host header must name this server (no DNS rebinding; any name when it
  listens on every address, where the token guards), and a WebSocket must
  carry an Origin, this server's own (no cross-site WebSocket, and none
  from a program that does not say where it comes from);
- only the files in the package's `static/` folder are served, by exact
  name (no paths, so no traversal);
- only the script (and with `--allow-dir` the scripts beside it) is read or
  written (`session.py`);
- every response carries a Content-Security-Policy that allows the page's own
  script and styles and its own WebSocket, no inline script, no eval, nothing
  remote.

Each connection's work (parsing, traversal) runs in a worker thread, so
the connection keeps reading while it computes: edits typed meanwhile are
applied together and parsed once, and frames asked for meanwhile are skipped
to the latest.
"""

from __future__ import annotations

import asyncio
import contextlib
import hmac
import itertools
import os
import secrets
import socket
import sys
from dataclasses import dataclass, field
from typing import Any

from starlette.applications import Starlette
from starlette.datastructures import QueryParams
from starlette.requests import Request
from starlette.responses import FileResponse, HTMLResponse, PlainTextResponse, RedirectResponse, Response
from starlette.routing import Route, WebSocketRoute
from starlette.websockets import WebSocket, WebSocketDisconnect

from ..errors import CharliError, CharliFileError
from .connection import CHANGED, Connection
from .protocol import MAX_MESSAGE
from .session import Session

STATIC = os.path.join(os.path.dirname(os.path.abspath(__file__)), "static")
TYPES = {".js": "text/javascript; charset=utf-8", ".css": "text/css; charset=utf-8",
         ".html": "text/html; charset=utf-8", ".png": "image/png", ".svg": "image/svg+xml",
         ".woff2": "font/woff2", ".map": "application/json"}
COOKIE = "charli_token"


def csp(style_nonce: str | None = None) -> str:
    """The page's Content-Security-Policy: its own script, styles, images and WebSocket only. The
    editor (CodeMirror) writes its styles into a <style> element, allowed by a nonce made afresh for
    each page; no script runs but the page's own file."""
    style = "'self'" + (f" 'nonce-{style_nonce}'" if style_nonce else "")
    return ("default-src 'none'; script-src 'self'; " f"style-src {style}; img-src 'self' data: blob:; "
            "font-src 'self'; connect-src 'self'; base-uri 'none'; form-action 'none'; "
            "frame-ancestors 'none'; object-src 'none'; worker-src 'none'; manifest-src 'none'")


SECURITY_HEADERS = [
    (b"content-security-policy", csp().encode()),
    (b"x-content-type-options", b"nosniff"),
    (b"referrer-policy", b"no-referrer"),
    (b"x-frame-options", b"DENY"),
    (b"cross-origin-opener-policy", b"same-origin"),
    (b"cross-origin-resource-policy", b"same-origin"),
    (b"cache-control", b"no-store"),
]


@dataclass
class Studio:
    """What the app serves: the session, the token (None with --no-token), the names this server goes by."""

    session: Session
    token: str | None = None
    hosts: set[str] | None = None   # accepted Host headers (None: any, where it listens on every address)
    cookie: str = COOKIE
    connections: set = field(default_factory=set)
    static: dict[str, str] = field(default_factory=dict)
    clients: Any = field(default_factory=lambda: itertools.count(1))

    def __post_init__(self) -> None:
        if not self.static:
            self.static = static_files()

    def new_client(self) -> str:
        """A client id for a new page (`collab.Feed`)."""
        return f"c{next(self.clients)}"

    def valid(self, token: str | None) -> bool:
        return (self.token is not None and token is not None
                and hmac.compare_digest(token.encode(), self.token.encode()))

    def authorised(self, query_token: str | None, cookie_token: str | None) -> bool:
        if self.token is None:
            return True
        return self.valid(query_token) or self.valid(cookie_token)

    async def broadcast(self, msg: dict, but: Any = None) -> None:
        for conn in list(self.connections):
            if conn is not but:
                await conn.post(msg)


def static_files() -> dict[str, str]:
    """The files the page may load, by name: the regular files directly in `static/`."""
    if not os.path.isdir(STATIC):
        return {}
    return {name: os.path.join(STATIC, name) for name in os.listdir(STATIC)
            if not name.startswith(".") and os.path.isfile(os.path.join(STATIC, name))
            and os.path.splitext(name)[1] in TYPES}


class Guard:
    """ASGI middleware: the Host check, the token, and the security headers on every response."""

    def __init__(self, app, studio: Studio) -> None:
        self.app = app
        self.studio = studio

    async def __call__(self, scope, receive, send) -> None:
        if scope["type"] not in ("http", "websocket"):
            await self.app(scope, receive, send)
            return
        headers = {k.decode("latin-1").lower(): v.decode("latin-1") for k, v in scope.get("headers", [])}
        studio = self.studio
        host = headers.get("host", "")
        refusal = None
        if not host or (studio.hosts is not None and host not in studio.hosts):
            refusal = (421, "this server does not answer to that host name")
        else:
            query = QueryParams(scope.get("query_string", b"").decode("latin-1"))
            cookies = _cookies(headers.get("cookie", ""))
            if not studio.authorised(query.get("token"), cookies.get(studio.cookie)):
                refusal = (403, "a token is needed: open the URL the studio printed")
            elif scope["type"] == "websocket":
                origin = headers.get("origin")
                if origin is None or origin not in (f"http://{host}", f"https://{host}"):
                    refusal = (403, "the WebSocket is for the studio's own page")
        if refusal is not None:
            if scope["type"] == "websocket":
                await send({"type": "websocket.close", "code": 1008, "reason": refusal[1]})
                return
            await PlainTextResponse(refusal[1], status_code=refusal[0], headers=_plain_headers())(scope, receive, send)
            return

        async def send_secured(message) -> None:
            if message["type"] == "http.response.start":
                message = dict(message)
                given = {h[0].lower() for h in message.get("headers", [])}
                message["headers"] = list(message.get("headers", [])) + [h for h in SECURITY_HEADERS
                                                                         if h[0] not in given]
            await send(message)

        await self.app(scope, receive, send_secured)


def _plain_headers() -> dict[str, str]:
    return {k.decode(): v.decode() for k, v in SECURITY_HEADERS}


def _cookies(header: str) -> dict[str, str]:
    out = {}
    for part in header.split(";"):
        name, _, value = part.strip().partition("=")
        if name:
            out[name] = value
    return out


def create_app(session: Session, *, token: str | None, hosts: set[str] | None, watch: bool = True,
               cookie: str = COOKIE) -> Starlette:
    """The studio as an ASGI app (`token`: None only for --no-token; `hosts`: the Host headers
    accepted, None accepting any)."""
    studio = Studio(session, token, set(hosts) if hosts is not None else None, cookie)

    async def index(request: Request) -> Response:
        path = studio.static.get("index.html")
        if path is None:
            return PlainTextResponse("the studio's page is not built: run `make studio-assets`", status_code=500)
        with open(path, encoding="utf-8") as f:
            page = f.read()
        query = request.query_params.get("token")
        if studio.valid(query):   # the token moves into a cookie, out of the address bar
            response = RedirectResponse("/", status_code=303)
            response.set_cookie(studio.cookie, query, httponly=True, samesite="strict", path="/")
            return response
        nonce = secrets.token_urlsafe(18)
        page = page.replace("{{STYLE_NONCE}}", nonce)
        return HTMLResponse(page, headers={"content-security-policy": csp(nonce)})

    async def static(request: Request) -> Response:
        name = request.path_params["name"]
        path = studio.static.get(name)
        if path is None:
            return PlainTextResponse("not found", status_code=404)
        return FileResponse(path, media_type=TYPES[os.path.splitext(name)[1]])

    async def not_found(request: Request) -> Response:
        return PlainTextResponse("not found", status_code=404)

    async def websocket(ws: WebSocket) -> None:
        await ws.accept()
        conn = Connection(studio, ws)
        studio.connections.add(conn)
        try:
            await conn.run()
        except WebSocketDisconnect:
            pass
        finally:
            studio.connections.discard(conn)

    @contextlib.asynccontextmanager
    async def lifespan(app):
        stop = asyncio.Event()
        task = asyncio.create_task(_watch(studio, stop)) if watch else None
        try:
            yield
        finally:
            stop.set()
            if task is not None:
                task.cancel()
                with contextlib.suppress(asyncio.CancelledError, Exception):
                    await task

    routes = [Route("/", index, methods=["GET"]), Route("/static/{name}", static, methods=["GET"]),
              WebSocketRoute("/ws", websocket), Route("/{rest:path}", not_found, methods=["GET", "HEAD", "POST"])]
    app = Starlette(routes=routes, lifespan=lifespan)
    app.state.studio = studio
    app.add_middleware(Guard, studio=studio)
    return app


async def _watch(studio: Studio, stop: asyncio.Event) -> None:
    """Follow the script on disk (watchfiles): reload it when the buffer is clean, else say it changed."""
    from watchfiles import awatch

    session = studio.session

    def ours(change, path: str) -> bool:
        return os.path.realpath(path) == session.path

    async for _ in awatch(session.directory, watch_filter=ours, stop_event=stop, recursive=False,
                          debounce=400, step=50):
        await on_disk_change(studio)


async def on_disk_change(studio: Studio) -> None:
    """The script may have changed on disk: follow it, or tell the editors."""
    session = studio.session
    try:
        state = await asyncio.to_thread(session.disk_change)
    except CharliError as err:
        await studio.broadcast({"type": "notice", "message": err.message})
        return
    if state is None:
        return
    if not session.dirty:
        session.take_disk(state)
        await studio.broadcast(CHANGED)
    else:
        await studio.broadcast({"type": "disk-changed", "text": state.text,
                                "message": f"{session.name} changed on disk, and this editor has unsaved edits"})


# -------------------------------------------------------------------- serving
def bind(host: str, port: int) -> socket.socket:
    """A listening socket on (host, port); port 0 takes a free one."""
    family = socket.AF_INET6 if ":" in host.strip("[]") else socket.AF_INET
    sock = socket.socket(family, socket.SOCK_STREAM)
    sock.setsockopt(socket.SOL_SOCKET, socket.SO_REUSEADDR, 1)
    try:
        sock.bind((host.strip("[]"), port))
    except OSError as exc:
        sock.close()
        raise CharliError(f"cannot listen on {host}:{port}: {exc.strerror or exc}") from None
    sock.listen(128)
    sock.set_inheritable(True)
    return sock


def url_for(host: str, port: int, token: str | None) -> str:
    shown = socket.gethostname() if host in ("0.0.0.0", "::", "") else host
    if ":" in shown and not shown.startswith("["):
        shown = f"[{shown}]"
    return f"http://{shown}:{port}/" + (f"?token={token}" if token else "")


def accepted_hosts(host: str, port: int) -> set[str] | None:
    """The Host headers this server answers to: its loopback names, or the host it listens on; None
    (any) where it listens on every address, whose names it cannot know (the token guards)."""
    if host in ("0.0.0.0", "::", "[::]", ""):
        return None
    names = {host, "127.0.0.1", "localhost", "[::1]"} if host in ("127.0.0.1", "localhost", "::1", "[::1]") else {host}
    return {f"{n if ':' not in n or n.startswith('[') else f'[{n}]'}:{port}" for n in names}


NO_TOKEN_WARNING = ("warning: --no-token: every user of this machine can read and change {name} through "
                    "the studio (pages of other sites still cannot)")


def serve(path: str, host: str | None = None, port: int = 0, allow_dir: bool = False, token: bool = True,
          include_dirs=()) -> None:
    """Serve the studio for `path` until interrupted, printing its URL on one line first."""
    import uvicorn

    session = Session(path, allow_dir=allow_dir, include_dirs=include_dirs)
    listen = host or "127.0.0.1"
    secret = secrets.token_urlsafe(32) if token else None
    sock = bind(listen, port)
    port = sock.getsockname()[1]
    app = create_app(session, token=secret, hosts=accepted_hosts(listen, port), cookie=f"{COOKIE}_{port}")
    config = uvicorn.Config(app, log_level="warning", ws_max_size=MAX_MESSAGE, lifespan="on")
    server = uvicorn.Server(config)
    print(url_for(listen, port, secret), flush=True)
    if secret is None:
        print(NO_TOKEN_WARNING.format(name=session.name), file=sys.stderr, flush=True)
    if not os.path.exists(session.path):
        print(f"{session.name} does not exist yet: saving creates it", file=sys.stderr, flush=True)
    try:
        server.run(sockets=[sock])
    finally:
        sock.close()


__all__ = ["create_app", "serve", "Studio", "csp", "CharliFileError"]
