"""Editing in the browser (Debian's Chromium, headless; see studio_browser.py): two pages on one
script, posing an object with the gizmo, and moving cues on the timeline. Every edit ends in the
script's text, on every page, and Ctrl-Z takes a gesture back as one step."""

import re

import pytest

from studio_browser import HeldLine, Studio, launch, needs_chromium

sync_api = needs_chromium()


@pytest.fixture(scope="module")
def browser():
    with sync_api.sync_playwright() as p:
        b = launch(p)
        yield b
        b.close()


@pytest.fixture
def open_studio(browser, tmp_path):
    made = []

    def start(text, name="scene.charli", **kw):
        path = tmp_path / name
        path.write_text(text)
        made.append(Studio(browser, path, **kw))
        return made[-1]

    yield start
    problems = [p for s in made for p in s.close()]
    assert not problems, problems


def replace_in(page, old: str, new: str) -> None:
    """Type over the first `old` of a page's text (select it, then type), as a user would."""
    at = page.text().index(old)
    page.js(f"() => {{ const e = window.charliStudio.editor; e.select({at}, {at + len(old)}); e.view.focus(); }}")
    page.page.keyboard.type(new)


# ---------------------------------------------------------------- two pages
def test_two_pages_editing_at_once_lose_no_edit(open_studio):
    """The issue's case: with `cube(1); cube(2);`, page B changes 2 to 4 while page A, which has not yet
    seen it, changes 1 to 3 and then adds a statement. Every edit ends in the text, on both pages and on
    disk (before, B's 4 was silently lost and A showed a text the server did not have)."""
    s = open_studio("cube(1); cube(2);\n")
    line = HeldLine()                                   # page A's connection: what the server sends can be held
    a = s.reopen_through(line)
    b = s.open()
    a.settled()
    b.settled()
    line.holding = True                                  # A hears nothing from now on
    replace_in(b, "2", "4")
    b.settled()
    replace_in(a, "1", "3")                              # A, still at the old text
    a.page.keyboard.press("End")
    a.page.keyboard.type(" sphere(1);")
    a.page.wait_for_timeout(500)
    assert a.text() == "cube(3); cube(2); sphere(1);\n"  # A has not seen B's edit, and its push is refused
    line.holding = False
    line.release()                                       # the network delivers what it held, in order
    expected = "cube(3); cube(4); sphere(1);\n"
    a.wait(f"() => window.charliStudio.editor.text === {expected!r}")
    b.wait(f"() => window.charliStudio.editor.text === {expected!r}")
    a.settled()
    b.settled()
    a.wait("() => window.charliStudio.viewport.instances.size === 3")
    b.wait("() => window.charliStudio.viewport.instances.size === 3")
    a.page.keyboard.press("Control+s")                  # saving from A writes what both show
    a.wait("() => document.getElementById('status').textContent.startsWith('saved')")
    assert s.path.read_text() == expected


# ---------------------------------------------------------------- posing
PAIR = """def pair
    cube(1) colour(0.9, 0.1, 0.1) translatex(-1.5);
    sphere(0.7) colour(0.1, 0.3, 0.9) translatex(1.5);
end;
pair;
"""


def drag_handle(page, axis, dx, dy, during=None):
    """Press on the gizmo's handle for an axis and drag it by (dx, dy) pixels; `during()` runs with the
    button still down, after the drag."""
    box = page.canvas.bounding_box()
    h = page.js(f"() => window.charliStudio.viewport.toPixel(window.charliStudio.posing.handlePoint('{axis}'))")
    x, y = box["x"] + h["x"], box["y"] + h["y"]
    page.page.mouse.move(x, y)
    page.page.wait_for_timeout(100)
    assert page.js("() => window.charliStudio.posing.controls.axis") == axis, "not on the handle"
    page.page.mouse.down()
    page.page.mouse.move(x + dx, y + dy, steps=10)
    if during is not None:
        during()
    page.page.mouse.up()


def pick(page, point):
    page.click_in_viewport(point)
    page.wait("() => window.charliStudio.posing.target !== null")


def world_x(page, statement):
    """The x of the instances a statement's cursor highlights (the first one's matrix)."""
    return page.js("() => { const v = window.charliStudio.viewport, id = [...v.highlighted][0];"
                   " return v.instances.get(id).batch.matrixOf(id)[12]; }")


def test_dragging_the_gizmo_moves_the_object_and_writes_it_into_the_script(open_studio):
    s = open_studio(PAIR)
    pick(s, (-1.5, 0, 0))
    assert s.selected_text().startswith("cube(1)")

    def mid_drag():   # shown in the editor as it happens, before the button is released
        s.wait("() => !window.charliStudio.editor.text.includes('translatex(-1.5)')")

    camera = s.js("() => window.charliStudio.viewport.camera.matrixWorld.toArray()")
    drag_handle(s, "X", 90, 0, during=mid_drag)
    # (bug: dragging a picked object orbited the camera)
    assert s.js("() => window.charliStudio.viewport.camera.matrixWorld.toArray()") == camera
    s.settled()
    value = float(re.search(r"cube\(1\) colour\(0.9, 0.1, 0.1\) translatex\((-?[\d.]+)\)", s.text()).group(1))
    assert value > -1.4                                     # merged into its translatex, moved right
    s.wait(f"() => {{ const v = window.charliStudio.viewport, id = [...v.highlighted][0];"
           f" return id !== undefined && Math.abs(v.instances.get(id).batch.matrixOf(id)[12] - {value}) < 1e-4; }}")
    assert "the statement makes 2" not in s.status()        # one instance
    # one drag, one undo step
    s.page.click(".cm-content")
    s.page.keyboard.press("Control+z")
    s.wait(f"() => window.charliStudio.editor.text === {PAIR!r}")
    s.settled()
    s.page.keyboard.press("Control+Shift+z")
    s.wait("() => !window.charliStudio.editor.text.includes('translatex(-1.5)')")


def test_posing_an_animated_transform_keys_a_cue_at_the_current_time(open_studio):
    s = open_studio("cube(1) translatex({0 at 0 sec linear 2 at 2 sec});\ncamera(40) translatez(8);\n")
    s.page.fill("#frame", "24")
    s.page.press("#frame", "Enter")
    s.wait("() => window.charliStudio.viewport.frame === 24")
    s.page.uncheck("#scene-camera")
    pick(s, (1, 0, 0))
    drag_handle(s, "Y", 0, -60)                             # up: merged, translatex becomes a translate
    s.settled()
    assert re.search(r"cube\(1\) translate\(\{ 0 at 0 sec linear 2 at 2 sec \}, 0\.\d+, 0\);", s.text()), s.text()
    drag_handle(s, "X", 70, 0)                              # along x: a cue at 1 sec, in the interpolation
    s.settled()
    m = re.search(r"translate\(\{ 0 at 0 sec linear ([\d.]+) at 1 sec linear 2 at 2 sec \}, 0\.\d+, 0\)", s.text())
    assert m and float(m.group(1)) > 1.05, s.text()
    drag_handle(s, "X", 40, 0)                              # again at that time: the cue there moves
    s.settled()
    m2 = re.search(r"linear ([\d.]+) at 1 sec linear 2 at 2 sec", s.text())
    assert m2 and float(m2.group(1)) > float(m.group(1)) and s.text().count(" at ") == 3


def test_posing_a_statement_of_a_loop_moves_every_instance_and_says_so(open_studio):
    s = open_studio("for i = 1 to 5\n    cube(0.5) translatex(i * 1.5);\nend;\n")
    pick(s, (3, 0, 0))
    assert "5 instances" in s.status()
    before = s.js("() => [...window.charliStudio.viewport.instances.keys()].map(id => "
                  "window.charliStudio.viewport.instances.get(id).batch.matrixOf(id)[13])")
    drag_handle(s, "Y", 0, -50)
    s.settled()
    s.wait("() => /the statement makes 5 instances/.test(document.getElementById('status').textContent)")
    assert re.search(r"cube\(0.5\) translate\(i \* 1.5, 0\.\d+, 0\);", s.text()), s.text()
    after = s.js("() => [...window.charliStudio.viewport.instances.keys()].map(id => "
                 "window.charliStudio.viewport.instances.get(id).batch.matrixOf(id)[13])")
    assert len(after) == 5 and all(y > b + 0.05 for y, b in zip(after, before))   # all five went up


def test_rotating_and_scaling_with_the_gizmo(open_studio):
    s = open_studio(PAIR)
    pick(s, (-1.5, 0, 0))
    s.page.click("#pose-rotate")
    drag_handle(s, "Y", 60, 20)
    s.settled()
    assert re.search(r"cube\(1\) colour\(0.9, 0.1, 0.1\) rotatey\(-?[\d.]+\) translatex\(-1.5\)", s.text()), s.text()
    s.page.click("#pose-scale")
    drag_handle(s, "X", 60, 0)
    s.settled()
    assert re.search(r"cube\(1\) colour\(0.9, 0.1, 0.1\) scale\([\d.]+, 1, 1\) rotatey", s.text()), s.text()


# ---------------------------------------------------------------- cues on the timeline
def marker_x(page, index):
    return page.js(f"() => {{ const r = document.querySelector('#cues .cue[data-index=\"{index}\"]')"
                   ".getBoundingClientRect(); return [r.left + r.width / 2, r.top + r.height / 2]; }")


def drag_marker(page, index, seconds):
    x, y = marker_x(page, index)
    box = page.js("() => { const r = document.getElementById('cues').getBoundingClientRect();"
                  " return [r.left, r.width]; }")
    first, last, fps = page.js("() => { const t = window.charliStudio.timeline; return [t.first, t.last, t.fps]; }")
    to = box[0] + (seconds * fps - first) / (last - first) * box[1]
    page.page.mouse.move(x, y)
    page.page.mouse.down()
    page.page.mouse.move(to, y, steps=8)
    page.page.mouse.up()


def test_the_cues_of_the_interpolation_under_the_cursor_move_on_the_timeline(open_studio):
    text = "cube(1) rotatey({0 at 0 sec linear 90 at 1 sec linear 180 at 2 sec});\n"
    s = open_studio(text)
    s.cursor_at(text.index("90") + 1)
    s.wait("() => document.querySelectorAll('#cues .cue').length === 3")
    drag_marker(s, 1, 1.5)
    s.wait("() => window.charliStudio.editor.text.includes('90 at 1.5 sec')")
    s.settled()
    s.page.keyboard.press("Control+z")                      # the drag is one undo step
    s.wait(f"() => window.charliStudio.editor.text === {text!r}")
    s.cursor_at(len(text) - 2)                              # off the interpolation: no markers
    s.wait("() => document.getElementById('cues').hidden")


def test_a_cue_placed_by_an_expression_moves_its_variable(open_studio):
    """Cues relative to other cues (thesis §2.4.1, Symbolics): dragging the cue at `t1 + 1 sec` changes t1,
    which moves the cue at `t1 sec` with it."""
    text = "var t1 = 1;\ncube(1) rotatey({0 at 0 sec linear 90 at t1 sec linear 180 at t1 + 1 sec});\n"
    s = open_studio(text)
    s.cursor_at(text.index("180") + 1)
    s.wait("() => document.querySelectorAll('#cues .cue').length === 3")
    assert s.js("() => document.querySelector('#cues .cue[data-index=\"2\"]').title").endswith("(changes t1)")
    drag_marker(s, 2, 1.5)
    s.wait("() => window.charliStudio.editor.text.startsWith('var t1 = 0.5;')")
    assert s.text().endswith("at t1 sec linear 180 at t1 + 1 sec});\n")      # the cues' times are kept
    s.settled()
    s.wait("() => { const c = window.charliStudio.cues.track; return c && c.cues[1].time === 0.5; }")
    s.page.keyboard.press("Control+z")
    s.wait(f"() => window.charliStudio.editor.text === {text!r}")


# ---------------------------------------------------------------- included files
def test_an_included_definition_is_shown_in_its_file_read_only(open_studio, tmp_path):
    """Clicking an included definition in the outline puts the editor on its `include` and shows the
    included file beside it, on that definition, read-only; an included script beside this one opens for
    editing with --allow-dir."""
    lib = tmp_path / "lib"
    lib.mkdir()
    shapes = "// shapes\ndef post\n    cube(1) scale(0.2, 2, 0.2);\nend;\n"
    (lib / "shapes.charli").write_text(shapes)
    (tmp_path / "near.charli").write_text("def pebble\n    sphere(0.2);\nend;\n")
    s = open_studio('include "lib/shapes.charli";\ninclude "near.charli";\npost; pebble;\n', args=("--allow-dir",))
    s.settled()
    s.page.get_by_role("button", name="post", exact=True).click()
    s.wait("() => !document.getElementById('included').hidden")
    assert s.selected_text().startswith('include "lib/shapes.charli"')
    assert s.page.text_content("#included .included-name") == "shapes.charli (included, read-only)"
    assert s.js("() => window.charliStudio.included.text") == shapes
    assert s.js("() => window.charliStudio.included.selected").startswith("def post")
    assert s.page.locator("#included .included-open").is_hidden()
    s.page.locator("#included .cm-content").click()
    s.page.keyboard.type("x")                                       # read-only: typing changes nothing
    assert s.js("() => window.charliStudio.included.text") == shapes
    s.page.click("#included .included-close")
    assert s.page.locator("#included").is_hidden()

    s.page.get_by_role("button", name="pebble", exact=True).click()
    s.wait("() => !document.getElementById('included').hidden && "
           "window.charliStudio.included.text.includes('pebble')")
    s.page.click("#included .included-open")                        # a script beside this one: edit it
    s.wait("() => window.charliStudio.editor.text.startsWith('def pebble')")
    assert s.page.locator("#included").is_hidden()
