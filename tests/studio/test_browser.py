"""The studio in a browser (Debian's Chromium, headless, driven by Playwright; see studio_browser.py).

Each test starts `charli studio` on its own script and opens its page; what it checks is what a user
sees: the objects drawn where they are, a slider drag moving one, a click selecting a statement, a
typo's diagnostic, a save. The tests named after issue 16's bugs failed before their fixes.
"""

import json

import numpy as np
import pytest

from studio_browser import HeldLine, Studio, launch, near, needs_chromium, outline_pixels

sync_api = needs_chromium()
Image = pytest.importorskip("PIL.Image")

SCRIPT = """// a pair of objects
def pair
    cube(1) colour(0.9, 0.1, 0.1) translatex(-1.5);
    sphere(0.7) colour(0.1, 0.3, 0.9) translatex(1.5);
end;
pair;
"""


@pytest.fixture(scope="module")
def browser():
    with sync_api.sync_playwright() as p:
        b = launch(p)
        yield b
        b.close()


@pytest.fixture
def studio(browser, tmp_path):
    path = tmp_path / "pair.charli"
    path.write_text(SCRIPT)
    s = Studio(browser, path)
    yield s
    problems = s.close()
    assert not problems, problems


@pytest.fixture
def open_studio(browser, tmp_path):
    """A studio on a script of one's own: open_studio(text, name=..., args=...)."""
    made = []

    def start(text, name="scene.charli", **kw):
        path = tmp_path / name
        path.write_text(text)
        made.append(Studio(browser, path, **kw))
        return made[-1]

    yield start
    problems = [p for s in made for p in s.close()]
    assert not problems, problems


# ---------------------------------------------------------------- what worked already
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
    text = studio.text()
    at = text.index("-1.5") + 2
    studio.cursor_at(at)                                                   # the cursor on the number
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
    new = studio.text()
    value = float(new.split("translatex(")[1].split(")")[0])
    assert -3 < value < -1.8
    studio.settled()
    studio.page.wait_for_timeout(300)
    after = studio.picture()
    changed = (np.asarray(before, dtype=int) != np.asarray(after, dtype=int)).any(axis=2).mean()
    assert changed > 0.01
    x, y = studio.pixel_of((value, 0, 0))
    r, g, b = after.getpixel((int(x), int(y)))
    assert r > b + 60                       # the cube (red) went there


def test_a_click_on_an_object_selects_its_statement_and_outlines_it(studio):
    x, y = studio.pixel_of((1.5, 0, 0))
    around = (x - 60, y - 60, x + 60, y + 60)
    assert outline_pixels(studio.picture(), around) == 0
    studio.click_in_viewport((1.5, 0, 0))
    studio.wait("() => window.charliStudio.editor.view.state.selection.main.from > 0")
    assert studio.selected_text() == "sphere(0.7) colour(0.1, 0.3, 0.9) translatex(1.5)"
    # the statement's instance is highlighted in the viewport: outlined, its own colour kept
    studio.wait("() => window.charliStudio.viewport.highlighted.size === 1")
    studio.page.wait_for_timeout(200)
    img = studio.picture()
    sphere = img.getpixel((int(x), int(y)))
    assert sphere[2] > sphere[0] + 60                                     # still blue: no tint
    assert outline_pixels(img, around) > 20                               # and outlined
    # the cursor on the cube's statement outlines the cube instead
    at = SCRIPT.index("cube(1)") + 2
    studio.cursor_at(at)
    studio.wait("() => window.charliStudio.viewport.highlightedStatements.length === 1 && "
                "window.charliStudio.viewport.highlighted.size === 1")
    studio.page.wait_for_timeout(200)
    img = studio.picture()
    cx, cy = studio.pixel_of((-1.5, 0, 0))
    assert outline_pixels(img, around) == 0
    assert outline_pixels(img, (cx - 60, cy - 60, cx + 60, cy + 60)) > 20
    r, g, b = img.getpixel((int(cx), int(cy)))
    assert r > g + 60 and r > b + 60                                      # the cube still red


def test_a_typed_syntax_error_shows_its_diagnostic(studio):
    studio.page.click(".cm-content")
    studio.page.keyboard.press("Control+End")
    studio.page.keyboard.type("cube(;")
    studio.page.wait_for_selector(".cm-lintRange-error", timeout=10000)
    studio.page.wait_for_selector(".cm-lint-marker-error")
    status = studio.status()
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
    edited = studio.text()
    assert studio.path.read_text() == edited == SCRIPT + "torus(1, 0.25) translatey(2);\n"
    assert (studio.path.parent / "pair.charli~").read_text() == SCRIPT
    assert not studio.page.text_content("#name").startswith("●")
    # a change from outside while the editor is clean: the page reloads it
    studio.path.write_text(SCRIPT.replace("0.7", "0.9"))
    studio.wait("() => window.charliStudio.editor.text.includes('sphere(0.9)')", timeout=20000)


def test_what_moves_is_hidden_behind_what_stands_still(open_studio):
    """The still layer is drawn once with its depth; a moving cube behind it stays hidden, one beside it shows."""
    s = open_studio("camera(40) translatez(10);\ncube(2) colour(0.2, 0.8, 0.2);\n"
                    "cube(1) colour(1, 0, 0) translatez({-3 at 0 sec linear -2.5 at 1 sec});\n"
                    "cube(0.5) colour(0, 0, 1) translatex({2 at 0 sec linear 2.5 at 1 sec});\n")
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


def test_play_and_pause(open_studio):
    s = open_studio("cube(1) rotatey({0 at 0 sec linear 360 at 2 sec});\ncube(0.5) translatex(2);\n")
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


# ---------------------------------------------------------------- issue 16's bugs
def test_undo_right_after_opening_or_a_reload_does_not_empty_the_script(studio):
    """Bug: Ctrl-Z right after opening emptied the script (the text loaded was an undoable change), the
    scene went empty, and Ctrl-S wrote a 0-byte file."""
    studio.page.click(".cm-content")
    studio.page.keyboard.press("Control+z")
    studio.page.wait_for_timeout(500)
    assert studio.text() == SCRIPT
    assert studio.js("() => window.charliStudio.viewport.instances.size") == 2
    studio.page.keyboard.press("Control+s")
    studio.wait("() => document.getElementById('status').textContent.startsWith('saved')")
    assert studio.path.read_text() == SCRIPT
    # a reload from disk: Ctrl-Z brings the text before it back, never an empty script
    studio.path.write_text(SCRIPT.replace("0.7", "0.9"))
    studio.wait("() => window.charliStudio.editor.text.includes('sphere(0.9)')")
    studio.page.click(".cm-content")
    studio.page.keyboard.press("Control+z")
    studio.wait("() => window.charliStudio.editor.text.includes('sphere(0.7)')")
    studio.settled()
    assert studio.text() == SCRIPT and studio.js("() => window.charliStudio.viewport.instances.size") == 2


def test_the_page_needs_the_token_even_on_loopback(studio, browser):
    """Bug: without --host there was no token, so any local user (any program) could read the script."""
    bare = studio.url.split("?")[0]
    page = browser.new_page()
    try:
        response = page.goto(bare)
        assert response.status == 403 and "cube(1)" not in page.content()
        assert "token" in page.content()
        # with the token the URL printed: the token moves into a cookie and out of the address bar
        response = page.goto(studio.url)
        assert response.status == 200 and page.url == bare
        cookies = {c["name"]: c for c in page.context.cookies()}
        port = bare.rsplit(":", 1)[1].strip("/")
        cookie = cookies[f"charli_token_{port}"]
        assert cookie["httpOnly"] and cookie["sameSite"] == "Strict"
        page.wait_for_function("() => window.charliStudio && window.charliStudio.editor.text.includes('cube(1)')")
        assert page.evaluate("() => document.cookie") == ""                   # no script can read it
    finally:
        page.close()


def test_a_page_of_another_site_cannot_open_the_websocket(studio, browser, tmp_path):
    """A page from another origin (here a second local server) tries the studio's WebSocket: refused, and
    the script's text never reaches it."""
    import http.server
    import threading

    (tmp_path / "attack.html").write_text("<!doctype html><script>\n"
                                          f"const ws = new WebSocket('{studio.url.split('?')[0].replace('http', 'ws')}ws');\n"
                                          "window.got = []; ws.onmessage = (e) => window.got.push(e.data);\n"
                                          "ws.onopen = () => ws.send(JSON.stringify({type: 'hello', aspect: 1}));\n"
                                          "ws.onclose = () => { window.wsClosed = true; };\n</script>")
    handler = lambda *a, **k: http.server.SimpleHTTPRequestHandler(*a, directory=str(tmp_path), **k)  # noqa: E731
    server = http.server.ThreadingHTTPServer(("127.0.0.1", 0), handler)
    threading.Thread(target=server.serve_forever, daemon=True).start()
    page = browser.new_page()
    try:
        page.goto(f"http://127.0.0.1:{server.server_address[1]}/attack.html")
        page.wait_for_function("() => window.wsClosed === true", timeout=10000)
        assert page.evaluate("() => window.got") == []
    finally:
        page.close()
        server.shutdown()


def test_a_buffer_over_16_mb_is_refused_and_saving_still_works(studio):
    """Bug: a buffer over 16 MB was saved once, then every later save was refused (the limit was checked
    only on reading), and `charli studio` would not start on the file again."""
    studio.js("() => { const e = window.charliStudio.editor, line = '// ' + 'x'.repeat(97) + '\\n';"
              " e.view.dispatch({changes: {from: e.view.state.doc.length, insert: line.repeat(170000)}}); }")
    studio.wait("() => document.getElementById('status').textContent.includes('larger than 16 MB')", timeout=60000)
    studio.wait("() => window.charliStudio.editor.text.length < 1000")       # the page took the server's text
    assert studio.text() == SCRIPT
    studio.page.click(".cm-content")
    studio.page.keyboard.press("Control+End")
    studio.page.keyboard.type("cube(3);\n")
    studio.page.keyboard.press("Control+s")
    studio.wait("() => document.getElementById('status').textContent.startsWith('saved')")
    assert studio.path.read_text() == SCRIPT + "cube(3);\n"
    studio.page.keyboard.type("cube(4);\n")
    studio.page.keyboard.press("Control+s")                                  # and the next save too
    studio.wait("() => document.getElementById('status').textContent.startsWith('saved') && "
                "window.charliStudio.editor.text.includes('cube(4)')")
    studio.wait("() => !document.getElementById('name').textContent.startsWith('●')")
    assert studio.path.read_text() == SCRIPT + "cube(3);\ncube(4);\n"


def test_a_highlight_names_the_statement_not_every_instance(open_studio):
    """Bug: the cursor on a loop's statement sent a 48 KB highlight (every instance id) on every move."""
    s = open_studio("def field\n    for i = 0 to 1999\n        cube(0.8) translate(i % 50, 0, floor(i / 50));\n"
                    "    end;\nend;\nfield;\n")
    at = s.text().index("cube(0.8)") + 2
    s.cursor_at(at)
    s.wait("() => window.charliStudio.viewport.highlighted.size === 2000")
    assert 0 < s.largest("highlight") <= 2048
    s.cursor_at(s.text().index("def field") + 1)                         # a def line: every instance of it
    s.page.wait_for_timeout(300)
    s.wait("() => window.charliStudio.viewport.highlighted.size === 2000")
    assert 0 < s.largest("highlight") <= 2048


def test_orbiting_works_on_a_top_down_scene(open_studio):
    """Bug: on a top-down framing (h_animated) sideways and downward drags did nothing: the framing set
    camera.up while the orbit controls kept the old up."""
    from studio_browser import ROOT

    with open(f"{ROOT}/examples/thesis/h_animated.charli") as f:
        s = open_studio(f.read(), name="h_animated.charli")
    s.page.uncheck("#scene-camera")
    answered = s.js("() => window.charliStudio.viewport.stats.framingAnswers")
    s.page.click("#frame-all")
    s.wait(f"() => window.charliStudio.viewport.stats.framingAnswers > {answered}")
    for dx, dy in ((120, 0), (0, 80)):
        before = s.js("() => window.charliStudio.viewport.camera.position.toArray()")
        s.orbit(dx, dy)
        after = s.js("() => window.charliStudio.viewport.camera.position.toArray()")
        assert np.linalg.norm(np.subtract(after, before)) > 0.05, (dx, dy)


def test_a_framing_that_arrives_after_the_user_orbits_leaves_the_camera_alone(open_studio):
    """Bug: Frame all over a long animation answered after the user had started orbiting, and the
    late answer threw the camera back. The page drops an answer it asked for before the user
    moved the camera; one it still waits for is applied."""
    from studio_browser import ROOT

    line = HeldLine(lambda m: isinstance(m, str) and json.loads(m).get("type") == "framing")
    with open(f"{ROOT}/examples/thesis/h_animated.charli") as f:
        s = open_studio(f.read(), name="h_animated.charli")
    page = s.reopen_through(line)
    page.page.uncheck("#scene-camera")
    camera = "() => window.charliStudio.viewport.camera.position.toArray()"

    # asked for and not overtaken: applied
    line.holding = True
    page.page.click("#frame-all")
    line.wait_held(page.page)
    assert len(line.held) == 1
    page.js("() => { const c = window.charliStudio.viewport.camera; c.position.multiplyScalar(3); }")
    applied = page.js("() => window.charliStudio.viewport.stats.framings")
    line.release()
    page.wait(f"() => window.charliStudio.viewport.stats.framings > {applied}")
    framed = page.js(camera)

    # asked for, then the user orbits before the answer comes: dropped
    page.page.click("#frame-all")
    line.wait_held(page.page)
    assert len(line.held) == 1
    page.orbit(120, 0)
    moved = page.js(camera)
    assert np.linalg.norm(np.subtract(moved, framed)) > 0.05
    answered = page.js("() => window.charliStudio.viewport.stats.framingAnswers")
    line.release()
    page.wait(f"() => window.charliStudio.viewport.stats.framingAnswers > {answered}")
    assert page.js(camera) == moved


def test_the_view_frames_again_when_the_scene_grows_out_of_it(studio):
    """Bug: a new `sphere(1) translatey(3)` stayed cut off until Frame all was pressed."""
    studio.page.click(".cm-content")
    studio.page.keyboard.press("Control+End")
    studio.page.keyboard.type("sphere(1) translatey(3);\n")
    studio.wait("() => window.charliStudio.viewport.instances.size === 3")
    studio.wait("() => { const v = window.charliStudio.viewport, p = v.toPixel([0, 4, 0]),"   # the sphere's top
                " r = v.renderer.domElement.getBoundingClientRect();"
                " return p.inFront && p.x >= 0 && p.y >= 0 && p.x <= r.width && p.y <= r.height; }")
    # a user's own view is theirs: after orbiting, the scene growing does not move the camera
    studio.orbit(40, 0, steps=4)
    before = studio.js("() => window.charliStudio.viewport.camera.position.toArray()")
    studio.page.click(".cm-content")
    studio.page.keyboard.press("Control+End")
    studio.page.keyboard.type("cube(1) translatex(30);\n")
    studio.wait("() => window.charliStudio.viewport.instances.size === 4")
    studio.page.wait_for_timeout(300)
    assert studio.js("() => window.charliStudio.viewport.camera.position.toArray()") == before


def test_double_clicking_a_number_selects_all_of_it(studio):
    """Bug: double-clicking `0.5` selected only `0`."""
    at = SCRIPT.index("0.7") + 2                                           # on the 7
    coords = studio.js(f"() => window.charliStudio.editor.view.coordsAtPos({at})")
    studio.page.mouse.dblclick(coords["left"] + 1, (coords["top"] + coords["bottom"]) / 2)
    studio.wait("() => window.charliStudio.editor.view.state.selection.main.from !== "
                "window.charliStudio.editor.view.state.selection.main.to")
    assert studio.selected_text() == "0.7"


def test_keys_go_to_the_script_after_a_slider_release_and_a_dialog_button(studio):
    """Bug: after a dialog button, or after releasing a slider, keystrokes went nowhere or into the slider."""
    at = SCRIPT.index("-1.5") + 4                                          # the cursor after -1.5
    studio.cursor_at(at)
    studio.wait("() => !document.getElementById('slider').hidden")
    box = studio.page.locator("#slider-range").bounding_box()
    y = box["y"] + box["height"] / 2
    studio.page.mouse.move(box["x"] + box["width"] / 2, y)
    studio.page.mouse.down()
    studio.page.mouse.move(box["x"] + box["width"] * 0.45, y, steps=3)
    studio.page.mouse.up()
    studio.wait("() => !window.charliStudio.editor.text.includes('(-1.5)')")
    studio.settled()
    value = studio.text().split("translatex(")[1].split(")")[0]
    studio.page.keyboard.press("End")
    studio.page.keyboard.type(" // moved")
    studio.wait("() => window.charliStudio.editor.text.includes('; // moved')")
    assert f"translatex({value}); // moved" in studio.text()
    # the dialog: an edit, the file changed on disk, "Decide later", and typing goes on in the script
    studio.path.write_text("cone(1, 2);\n")
    studio.wait("() => !document.getElementById('dialog').hidden")
    studio.page.click("#resolve-later")
    studio.page.keyboard.type(" still here")
    studio.wait("() => window.charliStudio.editor.text.includes('moved still here')")


def test_status_messages_do_not_go_stale(studio):
    """Bug: "picked ..." stayed after a slider release, and "reloaded" showed under the conflict dialog."""
    studio.click_in_viewport((1.5, 0, 0))
    studio.wait("() => document.getElementById('status').textContent.startsWith('picked')")
    at = SCRIPT.index("1.5);") + 1
    studio.cursor_at(at)
    studio.wait("() => !document.getElementById('slider').hidden")
    box = studio.page.locator("#slider-range").bounding_box()
    y = box["y"] + box["height"] / 2
    studio.page.mouse.move(box["x"] + box["width"] / 2, y)
    studio.page.mouse.down()
    studio.page.mouse.move(box["x"] + box["width"] * 0.55, y, steps=3)
    studio.page.mouse.up()
    studio.wait("() => !document.getElementById('status').textContent.startsWith('picked')")
    assert "→" in studio.status()
    studio.settled()
    studio.page.keyboard.press("Control+s")
    studio.wait("() => document.getElementById('status').textContent.startsWith('saved')")
    studio.path.write_text(SCRIPT)                                          # clean: reloaded
    studio.wait("() => document.getElementById('status').textContent.includes('reloaded')")
    studio.page.click(".cm-content")
    studio.page.keyboard.press("Control+End")
    studio.page.keyboard.type("cube(5);")
    studio.settled()
    studio.path.write_text("cone(1, 1);\n")                                 # dirty: the dialog
    studio.wait("() => !document.getElementById('dialog').hidden")
    assert "reloaded" not in studio.status() and "changed on disk" in studio.status()


def test_an_error_shows_only_after_a_pause_in_typing(studio):
    """Bug: every keystroke of a new line flashed a red error."""
    studio.js("() => { window.errorsSeen = 0; new MutationObserver(() => {"
              " if (document.querySelector('.cm-lintRange-error, .cm-lintPoint-error')) window.errorsSeen += 1; })"
              ".observe(document.querySelector('.cm-content'), {subtree: true, childList: true, attributes: true}); }")
    studio.page.click(".cm-content")
    studio.page.keyboard.press("Control+End")
    studio.page.keyboard.type("cylinder(1, 2) translatez(2);", delay=120)   # incomplete all along the way
    studio.settled()
    assert studio.js("() => window.errorsSeen") == 0
    studio.page.keyboard.type(" cube(", delay=120)                          # left unfinished: after the pause
    studio.page.wait_for_selector(".cm-lintRange-error, .cm-lintPoint-error", state="attached", timeout=10000)


def test_long_lines_can_wrap(studio):
    """Bug: long lines were clipped, with no wrapping option."""
    studio.page.click(".cm-content")
    studio.page.keyboard.press("Control+End")
    studio.page.keyboard.type("// " + "a long comment " * 30 + "END")
    scroller = "document.querySelector('#editor .cm-scroller')"
    wider = f"() => {scroller}.scrollWidth > {scroller}.clientWidth + 1"
    assert studio.js(wider)                                                    # clipped: it scrolls sideways
    studio.page.check("#wrap")
    studio.wait(f"() => !({wider[6:]})")                                      # wrapped: nothing off the side
    line = studio.js("() => { const v = window.charliStudio.editor.view;"
                     " return v.lineBlockAt(v.state.doc.length).height / v.defaultLineHeight; }")
    assert line > 3                                                            # over several rows
    studio.page.keyboard.type("!")                                             # and the keys still go there
    studio.wait("() => window.charliStudio.editor.text.endsWith('END!')")


@pytest.mark.parametrize("width", [1200, 1000])
def test_the_timeline_keeps_to_one_row(browser, tmp_path, width):
    """Bug: the timeline wrapped onto two rows."""
    path = tmp_path / "spin.charli"
    path.write_text("cube(1) rotatey({0 at 0 sec linear 360 at 2 sec});\n")
    s = Studio(browser, path, size=(width, 700))
    try:
        tops = s.js("() => [...document.getElementById('timeline').children].filter(e => e.offsetHeight > 0)"
                    ".map(e => { const r = e.getBoundingClientRect(); return [r.top, r.bottom]; })")
        height = s.js("() => document.getElementById('timeline').getBoundingClientRect().height")
        assert max(t for t, _ in tops) < min(b for _, b in tops)               # every item on one row
        assert height < 48
    finally:
        problems = s.close()
    assert not problems, problems
