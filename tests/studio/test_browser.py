"""The studio in a browser: Debian's Chromium, headless, driven by Playwright.

Each test starts `charli studio` on its own script and opens its page; what it
checks is what a user sees: the objects drawn where they are, a slider drag
moving one, a click selecting a statement, a typo's diagnostic, a save. Every
page must run without a Content-Security-Policy violation or a script error.
Skipped (with the reason) only where /usr/bin/chromium or the playwright
package is missing; .ci/run installs both.
"""

import io
import os
import subprocess
import sys
import time

import numpy as np
import pytest

CHROMIUM = "/usr/bin/chromium"
FLAGS = ["--no-sandbox", "--disable-gpu", "--disable-background-networking", "--disable-component-update",
         "--disable-sync", "--no-first-run"]
ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
SCRIPT = """// a pair of objects
def pair
    cube(1) colour(0.9, 0.1, 0.1) translatex(-1.5);
    sphere(0.7) colour(0.1, 0.3, 0.9) translatex(1.5);
end;
pair;
"""

if not os.path.exists(CHROMIUM):
    pytest.skip(f"no Chromium at {CHROMIUM} (Debian's package `chromium`; .ci/run installs it)",
                allow_module_level=True)
sync_api = pytest.importorskip("playwright.sync_api", reason="the playwright package (the dev extras) is needed")
Image = pytest.importorskip("PIL.Image")


@pytest.fixture(scope="module")
def browser():
    with sync_api.sync_playwright() as p:
        b = p.chromium.launch(executable_path=CHROMIUM, headless=True, args=FLAGS)
        yield b
        b.close()


class Studio:
    """A running `charli studio` on a script, and a page open on it."""

    def __init__(self, browser, path):
        self.path = path
        self.proc = subprocess.Popen([sys.executable, "-m", "charli.cli", "studio", str(path)], cwd=ROOT,
                                     stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
        self.url = self.proc.stdout.readline().strip()
        assert self.url.startswith("http://127.0.0.1:"), self.proc.stderr.read()
        self.page = browser.new_page(viewport={"width": 1200, "height": 700})
        self.problems = []
        self.page.on("pageerror", lambda e: self.problems.append(f"page error: {e}"))
        self.page.on("console", lambda m: self.problems.append(f"console: {m.text}")
                     if m.type == "error" else None)
        self.page.goto(self.url)
        self.wait("() => window.charliStudio && window.charliStudio.viewport.stats.frameRenders > 0")

    def wait(self, predicate, timeout=15000):
        self.page.wait_for_function(predicate, timeout=timeout)

    def js(self, expression):
        return self.page.evaluate(expression)

    @property
    def canvas(self):
        return self.page.locator("#viewport canvas")

    def picture(self):
        """The viewport as an RGB image (CSS pixels)."""
        return Image.open(io.BytesIO(self.canvas.screenshot())).convert("RGB")

    def pixel_of(self, point):
        p = self.js(f"() => window.charliStudio.viewport.toPixel({list(point)})")
        assert p["inFront"]
        return p["x"], p["y"]

    def drawn_frames(self):
        return self.js("() => window.charliStudio.viewport.stats.frameRenders")

    def selected_text(self):
        return self.js("() => { const e = window.charliStudio.editor, s = e.view.state.selection.main;"
                       " return e.text.slice(s.from, s.to); }")

    def close(self):
        self.page.close()
        self.proc.terminate()
        self.proc.wait(timeout=10)


@pytest.fixture
def studio(browser, tmp_path):
    path = tmp_path / "pair.charli"
    path.write_text(SCRIPT)
    s = Studio(browser, path)
    yield s
    problems = s.problems
    s.close()
    assert not problems, problems


def near(colour, target, tolerance=60):
    return all(abs(a - b) <= tolerance for a, b in zip(colour, target))


def test_the_viewport_shows_the_scene(studio):
    img = studio.picture()
    background = img.getpixel((3, 3))
    cube = img.getpixel(tuple(map(int, studio.pixel_of((-1.5, 0, 0)))))
    sphere = img.getpixel(tuple(map(int, studio.pixel_of((1.5, 0, 0)))))
    assert cube != background and sphere != background
    assert cube[0] > cube[2] + 60 and sphere[2] > sphere[0] + 60      # red where the cube is, blue at the sphere
    between = img.getpixel(tuple(map(int, studio.pixel_of((0, 0, 0)))))
    assert near(between, background, 8)                                 # nothing between them
    # the outline lists the definition
    assert studio.page.text_content("#outline-list").strip() == "pair"


def test_a_slider_drag_changes_the_picture_and_the_script(studio):
    before = studio.picture()
    text = studio.js("() => window.charliStudio.editor.text")
    at = text.index("-1.5") + 2
    studio.js(f"() => window.charliStudio.editor.select({at}, {at})")      # the cursor on the number
    studio.wait("() => !document.getElementById('slider').hidden")
    assert studio.page.text_content("#slider-value") == "-1.5"
    box = studio.page.locator("#slider-range").bounding_box()
    drawn = studio.drawn_frames()
    y = box["y"] + box["height"] / 2
    studio.page.mouse.move(box["x"] + box["width"] / 2, y)
    studio.page.mouse.down()
    studio.page.mouse.move(box["x"] + box["width"] * 0.4, y, steps=4)    # to the left: the cube moves left
    studio.wait(f"() => window.charliStudio.viewport.stats.frameRenders > {drawn}")
    studio.page.mouse.up()
    studio.wait("() => !window.charliStudio.editor.text.includes('translatex(-1.5)')")
    new = studio.js("() => window.charliStudio.editor.text")
    value = float(new.split("translatex(")[1].split(")")[0])
    assert -3 < value < -1.8
    studio.wait("() => document.getElementById('status').textContent === 'ok'")
    after = studio.picture()
    changed = (np.asarray(before, dtype=int) != np.asarray(after, dtype=int)).any(axis=2).mean()
    assert changed > 0.01
    x, y = studio.pixel_of((value, 0, 0))
    r, g, b = after.getpixel((int(x), int(y)))
    assert r > b + 60                       # the cube (red, or orange while its statement is selected) went there


def test_a_click_on_an_object_selects_its_statement(studio):
    x, y = studio.pixel_of((1.5, 0, 0))
    box = studio.canvas.bounding_box()
    studio.page.mouse.click(box["x"] + x, box["y"] + y)
    studio.wait("() => window.charliStudio.editor.view.state.selection.main.from > 0")
    assert studio.selected_text() == "sphere(0.7) colour(0.1, 0.3, 0.9) translatex(1.5)"
    # and the statement's instance is highlighted in the viewport
    studio.wait("() => window.charliStudio.viewport.highlighted.size === 1")
    studio.page.wait_for_timeout(200)
    sphere = studio.picture().getpixel((int(x), int(y)))
    assert sphere[0] > sphere[2]                                          # orange now, not blue
    # the cursor on the cube's statement highlights the cube instead
    sphere_id = studio.js("() => [...window.charliStudio.viewport.highlighted][0]")
    at = SCRIPT.index("cube(1)") + 2
    studio.js(f"() => window.charliStudio.editor.select({at}, {at})")
    studio.wait(f"() => window.charliStudio.viewport.highlighted.size === 1 && "
                f"!window.charliStudio.viewport.highlighted.has({sphere_id})")
    studio.page.wait_for_timeout(200)
    cx, cy = studio.pixel_of((-1.5, 0, 0))
    img = studio.picture()
    assert img.getpixel((int(x), int(y)))[2] > img.getpixel((int(x), int(y)))[0]     # the sphere blue again
    r, g, b = img.getpixel((int(cx), int(cy)))
    assert g > 60 and r > b + 60                                                     # the cube orange


def test_a_typed_syntax_error_shows_its_diagnostic(studio):
    studio.page.click(".cm-content")
    studio.page.keyboard.press("Control+End")
    studio.page.keyboard.type("cube(;")
    studio.page.wait_for_selector(".cm-lintRange-error", timeout=10000)
    studio.page.wait_for_selector(".cm-lint-marker-error")
    status = studio.page.text_content("#status")
    assert "7:6" in status and "expected an expression" in status
    studio.page.hover(".cm-lintRange-error")
    tooltip = studio.page.wait_for_selector(".cm-tooltip-lint", timeout=5000)
    assert "expected an expression" in tooltip.text_content()
    # fixing it clears the diagnostic and shows the new cube
    studio.page.keyboard.press("Backspace")
    studio.page.keyboard.type("2);")
    studio.wait("() => document.querySelectorAll('.cm-lintRange-error').length === 0")
    studio.wait("() => window.charliStudio.viewport.instances.size === 3")


def test_save_writes_the_file_and_keeps_the_previous_version(studio):
    studio.page.click(".cm-content")
    studio.page.keyboard.press("Control+End")
    studio.page.keyboard.type("torus(1, 0.25) translatey(2);\n")
    studio.wait("() => window.charliStudio.viewport.instances.size === 3")
    assert studio.page.text_content("#name").startswith("●")
    studio.page.keyboard.press("Control+s")
    studio.wait("() => document.getElementById('status').textContent.startsWith('saved')")
    edited = studio.js("() => window.charliStudio.editor.text")
    assert studio.path.read_text() == edited == SCRIPT + "torus(1, 0.25) translatey(2);\n"
    assert (studio.path.parent / "pair.charli~").read_text() == SCRIPT
    assert not studio.page.text_content("#name").startswith("●")
    # a change from outside while the editor is clean: the page reloads it
    studio.path.write_text(SCRIPT.replace("0.7", "0.9"))
    studio.wait("() => window.charliStudio.editor.text.includes('sphere(0.9)')", timeout=20000)


def test_what_moves_is_hidden_behind_what_stands_still(browser, tmp_path):
    """The still layer is drawn once with its depth; a moving cube behind it stays hidden, one beside it shows."""
    path = tmp_path / "behind.charli"
    path.write_text("camera(40) translatez(10);\ncube(2) colour(0.2, 0.8, 0.2);\n"
                    "cube(1) colour(1, 0, 0) translatez({-3 at 0 sec linear -2.5 at 1 sec});\n"
                    "cube(0.5) colour(0, 0, 1) translatex({2 at 0 sec linear 2.5 at 1 sec});\n")
    s = Studio(browser, path)
    try:
        for frame in (12, 20):
            drawn = s.drawn_frames()
            s.page.fill("#frame", str(frame))
            s.page.press("#frame", "Enter")
            s.wait(f"() => window.charliStudio.viewport.stats.frameRenders > {drawn} && "
                   f"window.charliStudio.viewport.frame === {frame}")
        assert s.js("() => window.charliStudio.viewport.layers.moving.children.some(o => o.isMesh)")
        img = s.picture()
        x, y = s.pixel_of((0, 0, 1))
        r, g, b = img.getpixel((int(x), int(y)))
        assert g > r + 60 and g > b + 60          # the green cube in front, not the red one behind it
        x, y = s.pixel_of((20 / 24 * 0.5 + 2, 0, 0))
        r, g, b = img.getpixel((int(x), int(y)))
        assert b > r + 60 and b > g + 60          # the blue cube where it moved to
    finally:
        problems = s.problems
        s.close()
    assert not problems, problems


def test_play_and_pause(browser, tmp_path):
    path = tmp_path / "spin.charli"
    path.write_text("cube(1) rotatey({0 at 0 sec linear 360 at 2 sec});\ncube(0.5) translatex(2);\n")
    s = Studio(browser, path)
    try:
        assert s.page.text_content("#frames").startswith("0–48")
        s.page.check("#every-frame")
        s.page.click("#play")
        s.wait("() => window.charliStudio.timeline.frame >= 30", timeout=20000)   # each frame in turn
        s.page.click("#play")
        s.page.uncheck("#every-frame")
        s.page.click("#play")                                                      # real time, looping
        s.wait("() => window.charliStudio.timeline.frame < 30", timeout=20000)
        s.page.click("#play")                                                      # pause
        s.wait("() => window.charliStudio.timeline.inFlight === 0")                 # every request answered
        stopped = s.js("() => window.charliStudio.timeline.frame")
        s.page.wait_for_timeout(400)
        assert s.js("() => window.charliStudio.timeline.frame") == stopped
    finally:
        problems = s.problems
        s.close()
    assert not problems, problems
