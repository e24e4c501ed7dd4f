"""Driving the studio in a browser for the tests: Debian's Chromium, headless, through Playwright.

`Studio` starts `charli studio` on a script (it prints its URL with the token) and opens pages on it;
every page must run without a Content-Security-Policy violation or a script error. `needs_chromium()`
skips a test module (with the reason) only where /usr/bin/chromium or the playwright package is
missing; .ci/run installs both.
"""

from __future__ import annotations

import io
import json
import os
import re
import subprocess
import sys
import time
from contextlib import contextmanager

import pytest

CHROMIUM = "/usr/bin/chromium"
FLAGS = ["--no-sandbox", "--disable-gpu", "--disable-background-networking", "--disable-component-update",
         "--disable-sync", "--no-first-run"]
ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
# the highlight outline's colour (frontend/src/highlight.js), as it shows on the page
OUTLINE = (255, 115, 0)


def needs_chromium():
    if not os.path.exists(CHROMIUM):
        pytest.skip(f"no Chromium at {CHROMIUM} (Debian's package `chromium`; .ci/run installs it)",
                    allow_module_level=True)
    return pytest.importorskip("playwright.sync_api", reason="the playwright package (the dev extras) is needed")


def launch(p):
    return p.chromium.launch(executable_path=CHROMIUM, headless=True, args=FLAGS)


@contextmanager
def studio_on(sync_api, path):
    """A studio on the script at `path` in its own browser, its viewport up; what its pages said
    wrong is asserted empty when it closes (a module's fixture yields it)."""
    with sync_api.sync_playwright() as p:
        browser = launch(p)
        s = Studio(browser, path)
        s.wait("() => window.charliStudio.viewport.version !== undefined")
        yield s
        problems = s.close()
        browser.close()
    assert not problems, problems


class Page:
    """One page of a studio, with what its console said."""

    def __init__(self, browser, url: str, size=(1200, 700), before=None) -> None:
        self.page = browser.new_page(viewport={"width": size[0], "height": size[1]})
        self.problems: list[str] = []
        self.received: list[tuple[str, int]] = []   # (type, length) of each JSON message the page got
        self.page.on("websocket", lambda ws: ws.on("framereceived", self._frame))
        self.page.on("pageerror", lambda e: self.problems.append(f"page error: {e}"))
        self.page.on("console", lambda m: self.problems.append(f"console: {m.text}") if m.type == "error" else None)
        if before is not None:
            before(self.page)
        self.page.goto(url)
        self.wait("() => window.charliStudio && window.charliStudio.viewport.stats.frameRenders > 0")

    def _frame(self, payload) -> None:
        if isinstance(payload, str):
            self.received.append((json.loads(payload).get("type"), len(payload.encode())))

    def largest(self, kind: str) -> int:
        """The size in bytes of the largest message of a kind the page received."""
        return max((n for t, n in self.received if t == kind), default=0)

    def wait(self, predicate, timeout=20000):
        self.page.wait_for_function(predicate, timeout=timeout)

    def js(self, expression):
        return self.page.evaluate(expression)

    @property
    def canvas(self):
        return self.page.locator("#viewport canvas")

    def picture(self):
        """The viewport as an RGB image (CSS pixels)."""
        from PIL import Image

        return Image.open(io.BytesIO(self.canvas.screenshot())).convert("RGB")

    def pixel_of(self, point):
        p = self.js(f"() => window.charliStudio.viewport.toPixel({list(point)})")
        assert p["inFront"]
        return p["x"], p["y"]

    def drawn_frames(self):
        return self.js("() => window.charliStudio.viewport.stats.frameRenders")

    def text(self) -> str:
        return self.js("() => window.charliStudio.editor.text")

    def status(self) -> str:
        return self.page.text_content("#status")

    def selected_text(self):
        return self.js("() => { const e = window.charliStudio.editor, s = e.view.state.selection.main;"
                       " return e.text.slice(s.from, s.to); }")

    def settled(self, timeout=20000):
        """Wait until the page's text is the server's and the scene shown is of it."""
        self.wait("() => { const s = window.charliStudio; return s.editor.inStep && "
                  "s.state.viewVersion === s.editor.version && s.viewport.version === s.editor.version; }", timeout)

    def cursor_at(self, offset: int):
        self.js(f"() => {{ const e = window.charliStudio.editor; e.select({offset}, {offset}); e.view.focus(); }}")

    def click_in_viewport(self, point):
        x, y = self.pixel_of(point)
        box = self.canvas.bounding_box()
        self.page.mouse.click(box["x"] + x, box["y"] + y)

    def orbit(self, dx: float, dy: float, steps: int = 8) -> None:
        """Drag across the viewport from its centre by (dx, dy) pixels, as a user orbits the camera."""
        box = self.canvas.bounding_box()
        cx, cy = box["x"] + box["width"] / 2, box["y"] + box["height"] / 2
        self.page.mouse.move(cx, cy)
        self.page.mouse.down()
        self.page.mouse.move(cx + dx, cy + dy, steps=steps)
        self.page.mouse.up()


class HeldLine:
    """A page's WebSocket whose messages from the server can be held back: while `holding`, those
    that `which(message)` accepts are kept in `held`, in order, until `release()` delivers them."""

    def __init__(self, which=lambda message: True) -> None:
        self.which = which
        self.holding = False
        self.held: list = []
        self.route = None

    def connect(self, route) -> None:
        """`page.route_web_socket`'s handler: the page's connection, passed through this line."""
        server = route.connect_to_server()
        self.route = route
        server.on_message(lambda m: self.held.append(m) if self.holding and self.which(m) else route.send(m))
        route.on_message(server.send)

    def wait_held(self, page, n: int = 1, timeout: float = 20.0) -> None:
        """Wait (letting the page's events run) until `n` messages are held; the server may take a
        while to answer under load, so no fixed pause is long enough."""
        deadline = time.monotonic() + timeout
        while len(self.held) < n:
            assert time.monotonic() < deadline, f"{len(self.held)} of {n} messages held after {timeout} s"
            page.wait_for_timeout(50)

    def release(self) -> None:
        """Deliver what was held, in order (holding goes on if `holding` is still set)."""
        held, self.held = self.held, []
        for m in held:
            self.route.send(m)


class Studio:
    """A running `charli studio` on a script, and a page open on it (more with `open`)."""

    def __init__(self, browser, path, args=(), size=(1200, 700)) -> None:
        self.path = path
        self.browser = browser
        self.proc = subprocess.Popen([sys.executable, "-m", "charli.cli", "studio", str(path), *args], cwd=ROOT,
                                     stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
        self.url = self.proc.stdout.readline().strip()
        assert self.url.startswith("http://127.0.0.1:") and "?token=" in self.url, self.proc.stderr.read()
        self.size = size
        self.pages = [Page(browser, self.url, size)]

    def open(self, **kw) -> Page:
        page = Page(self.browser, self.url, **kw)
        self.pages.append(page)
        return page

    def reopen_through(self, line: HeldLine) -> Page:
        """The first page, opened again with its WebSocket through `line`."""
        self.pages[0].page.close()
        self.pages[0] = Page(self.browser, self.url, self.size,
                             before=lambda page: page.route_web_socket(re.compile(r".*/ws$"), line.connect))
        return self.pages[0]

    # the first page's helpers, for tests that open one
    def __getattr__(self, name):
        return getattr(self.pages[0], name)

    def close(self) -> list[str]:
        problems = [p for page in self.pages for p in page.problems]
        for page in self.pages:
            page.page.close()
        self.proc.terminate()
        self.proc.wait(timeout=10)
        return problems


def near(colour, target, tolerance=60):
    return all(abs(a - b) <= tolerance for a, b in zip(colour, target))


def outline_pixels(img, box=None) -> int:
    """How many pixels of a picture (or of a box of it) show the highlight outline's colour."""
    import numpy as np

    a = np.asarray(img, dtype=int)
    if box is not None:
        x0, y0, x1, y1 = (int(v) for v in box)
        a = a[max(0, y0):y1, max(0, x0):x1]
    return int((np.abs(a - np.array(OUTLINE)).max(axis=2) <= 40).sum())
