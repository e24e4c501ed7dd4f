"""The viewport's feed: after every packet the client holds exactly the realisation, and what travels
follows what changed (a geometry once, a moved instance as its matrix)."""

import os

import pytest

from charli.studio.view import SceneView

from client_model import Client, expected_labelled, expected_picture
from helpers import grid_script

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))

# scenes whose animation adds and removes instances, changes geometry, looks and cameras
SCENES = {
    "growing if and for": """
def row
    for i = 1 to {1 at 0 sec linear 5 at 1 sec}
        cube(0.5) translatex(i);
    end;
    if (time > 0.5)
        sphere(0.3) colour(0, 0, 1) translatey(2);
    end;
end;
row;
cube(1) colour({0 at 0 sec linear 1 at 1 sec}, 0.5, 0.5) translatez(-3);
""",
    "changing geometry and looks": """
sphere({0.5 at 0 sec linear 1.5 at 1 sec}) translatex(2);
cube(1) wireframe({0 at 0 sec step 1 at 0.5 sec}) rotatey({0 at 0 sec linear 90 at 1 sec});
line(<0, 0, 0>, <1, {0 at 0 sec linear 2 at 1 sec}, 0>);
camera(40) translatez({8 at 0 sec linear 4 at 1 sec});
""",
    "blended blobs": """
blob(<{-1 at 0 sec linear 0 at 1 sec}, 0, 0>, 1, 1);
blob(<1, 0, 0>, 1, 1);
cube(0.2) translatey(2);
""",
}


def play(view: SceneView, client: Client, frames) -> None:
    for f in frames:
        packet, diags = view.goto(f)
        assert not diags
        client.apply(packet.encode())
        assert client.picture() == expected_picture(view.drawn), f"frame {f}"
        check_labels(view, client, f"frame {f}")


def check_labels(view: SceneView, client: Client, where: str = "") -> None:
    """The labels the client holds once the view brought them up to date (as the server does before a
    highlight or a pick names statements)."""
    packet = view.labels()
    if packet is not None:
        client.apply(packet.encode())
    assert client.labelled(view.mirror) == expected_labelled(view.drawn), where


@pytest.mark.parametrize("name", sorted(SCENES))
def test_client_holds_the_realisation_at_every_frame(name, tmp_path):
    view = SceneView(str(tmp_path / "s.charli"))
    assert view.load(SCENES[name]) == []
    client = Client()
    header = client.apply(view.sync().encode())
    assert header["type"] == "scene"
    assert client.picture() == expected_picture(view.drawn)
    play(view, client, [1, 5, 12, 13, 24, 30, 3, 0, 18])   # forwards, backwards, past the end


def test_framing_over_the_animation_keeps_the_client_true(tmp_path):
    """Framing takes the kernel through the animation and back: the page is still sent the frame
    it shows, and every packet after it keeps it equal to a fresh realisation."""
    view = SceneView(str(tmp_path / "s.charli"))
    assert view.load(SCENES["growing if and for"]) == []
    client = Client()
    client.apply(view.sync().encode())
    play(view, client, [6])
    view.framing(1.5)
    assert view.kernel.frame == 6
    play(view, client, [6, 7, 20, 3])


def test_a_reparsed_script_sends_only_what_differs(tmp_path):
    view = SceneView(str(tmp_path / "s.charli"))
    text = SCENES["growing if and for"]
    view.load(text)
    client = Client()
    client.apply(view.sync().encode())
    play(view, client, [6])
    # an edit that moves one object: the kernel's change report names its statement alone (the
    # statements parsed again beside it are kept), and its instance is moved
    assert view.load(text.replace("translatez(-3)", "translatez(-4)")) == []
    data = view.sync().encode()
    header = client.apply(data)
    assert (header["moved"], header["added"], header["removed"], header["geometries"]) == (1, 0, 0, [])
    assert client.picture() == expected_picture(view.drawn)
    # an edit that adds a statement (and moves the cube back): one instance added, the cube geometry
    # not sent again
    assert view.load(text + "cube(1) translatey(-2);\n") == []
    header = client.apply(view.sync().encode())
    assert (header["added"], header["removed"], header["moved"], header["geometries"]) == (1, 0, 1, [])
    assert client.picture() == expected_picture(view.drawn)
    # an edit that colours the row's cubes (their attributes one dict, shared): each gets its new look
    assert view.load(text.replace("cube(0.5) translatex(i);", "cube(0.5) colour(1, 0, 0) translatex(i);")
                     + "cube(1) translatey(-2);\n") == []
    header = client.apply(view.sync().encode())
    assert (header["looks"], header["added"], header["moved"]) == (2, 0, 0)   # frame 6: two cubes in the row
    assert client.picture() == expected_picture(view.drawn)
    play(view, client, [20, 2])


def test_geometries_no_instance_uses_are_dropped(tmp_path):
    view = SceneView(str(tmp_path / "s.charli"))
    view.load("sphere({0.5 at 0 sec linear 1.5 at 1 sec});\n")
    client = Client()
    client.apply(view.sync().encode())
    for f in range(1, 8):
        packet, _ = view.goto(f)
        header = client.apply(packet.encode())
        assert len(header["geometries"]) == 1 and len(header["drop"]) == 1
    assert len(client.geometries) == 1 and len(view.mirror.geometries.encoded) == 1


def test_a_dragged_number_updates_through_the_kernel(tmp_path):
    view = SceneView(str(tmp_path / "s.charli"))
    text = "def thing\n    cube(1) translatex(0.5);\nend;\nthing;\nthing translatey(2);\n"
    view.load(text)
    client = Client()
    client.apply(view.sync().encode())
    start = text.index("0.5")
    for value in (0.75, 1.0, 3.25):
        packet, diags = view.drag_to(start, start + 3, value, str(value))
        assert not diags
        header = client.apply(packet.encode())
        assert header["moved"] == 2 and header["added"] == 0   # both instances of the definition
        assert client.picture() == expected_picture(view.drawn)
    view.release()
    # a variable's initial value and a cue's value: valuators too
    text = "var d = 1;\ncube(1) translatex(d) rotatey({0 at 0 sec linear 90 at 1 sec});\n"
    view.load(text)
    client.apply(view.sync().encode())
    packet, diags = view.drag_to(8, 9, 2.5, "2.5")
    assert view.drag.valuator is not None
    client.apply(packet.encode())
    assert client.picture() == expected_picture(view.drawn) and view.drawn.world[0][0, 3] == 2.5
    view.release()
    at = text.index("90")
    view.goto(24)
    packet, diags = view.drag_to(at, at + 2, 180, "180")
    assert view.drag.valuator is not None
    client.apply(packet.encode())
    assert client.picture() == expected_picture(view.drawn)
    assert abs(view.drawn.world[0][0, 0] + 1) < 1e-9          # turned by 180 degrees at the last cue
    view.release()
    # a number inside an expression
    text = "cube(1) translatex(0.5 * 2);\n"
    view.load(text)
    client.apply(view.sync().encode())
    at = text.index("2)")
    packet, diags = view.drag_to(at, at + 1, 6, "6")
    assert view.drag.valuator is not None
    client.apply(packet.encode())
    assert client.picture() == expected_picture(view.drawn) and view.drawn.world[0][0, 3] == 3.0
    view.release()
    # a number no valuator reaches (a `for` bound) is dragged by parsing the text with it replaced
    text = "for i = 1 to 3\n    cube(0.5) translatex(i);\nend;\n"
    view.load(text)
    client.apply(view.sync().encode())
    at = text.index("3")
    packet, diags = view.drag_to(at, at + 1, 5, "5")
    assert view.drag.valuator is None
    header = client.apply(packet.encode())
    assert header["added"] == 2 and client.picture() == expected_picture(view.drawn)
    view.release()


def test_dragging_refuses_what_is_not_a_number(tmp_path):
    from charli.errors import CharliError

    view = SceneView(str(tmp_path / "s.charli"))
    view.load("cube(1);\n")
    with pytest.raises(CharliError):
        view.drag_to(0, 4, 1.0, "1")          # `cube`
    with pytest.raises(CharliError):
        view.drag_to(5, 6, 1.0, "1); x(")     # not a literal


def test_payload_per_changed_instance(tmp_path):
    """W2-like: a grid of cubes of which a few turn; each frame's packet is small per moved cube."""
    view = SceneView(str(tmp_path / "w2.charli"))
    assert view.load(grid_script(animated_every=25, n=30)) == []   # 900 cubes, 36 turning
    client = Client()
    client.apply(view.sync().encode())
    for f in range(1, 11):
        packet, _ = view.goto(f)
        data = packet.encode()
        header = client.apply(data)
        assert header["moved"] == 36 and header["added"] == header["removed"] == 0
        assert len(data) / header["moved"] <= 2048
        assert len(data) < 36 * 100   # 68 bytes per moved cube and a small header
    assert client.picture() == expected_picture(view.drawn)


def test_cursor_highlights_the_instances_a_statement_makes(tmp_path):
    text = ("def arm\n    cube(1) scale(0.3, 1, 0.3);\n    sphere(0.2) translatey(1);\nend;\n"
            "arm translatex(-1);\narm translatex(1);\ncone(0.5, 1) translatey(-2);\n"
            "for i = 1 to 3\n    cylinder(0.1, 1) translatez(i);\nend;\n")
    view = SceneView(str(tmp_path / "s.charli"))
    view.load(text)
    client = Client()
    client.apply(view.sync().encode())
    at = lambda s: text.index(s) + 1  # noqa: E731
    highlight = lambda s: client.instances_of(view.statements_at(at(s), at(s)))  # noqa: E731
    assert len(highlight("cube")) == 2                                    # the cube in both arms
    assert len(highlight("arm translatex(1)")) == 2                       # the cube and sphere of one arm
    assert len(highlight("cone")) == 1
    assert len(highlight("for i")) == 3 == len(highlight("cylinder"))    # a loop: every iteration's
    assert len(view.statements_at(at("for i"), at("for i"))) == 1         # ... named by one statement
    assert len(client.instances_of(view.statements_at(1, 1))) == 4        # on `def arm`: all arms
    assert view.statements_at(len(text), len(text)) == []


def test_highlights_are_statements_whatever_the_instance_count(tmp_path):
    """The issue's 48 KB highlight of a loop's 9,900 cubes: now the statement ids, the page maps them."""
    import json

    text = "def field\n    for i = 0 to 4999\n        cube(0.8) translate(i % 100, 0, floor(i / 100));\n    end;\nend;\nfield;\n"
    view = SceneView(str(tmp_path / "s.charli"))
    view.load(text)
    client = Client()
    client.apply(view.sync().encode())
    for where in ("cube", "for i", "def field", "field;"):
        ids = view.statements_at(text.index(where) + 1, text.index(where) + 1)
        message = json.dumps({"type": "highlight", "statements": ids, "version": 0, "cues": None})
        assert len(message) <= 2048 and len(client.instances_of(ids)) == 5000, where


def test_statement_ids_survive_a_reparse(tmp_path):
    """A new description (the text parsed again) keeps the ids of the statements that take the old ones'
    places, so the page's labels are not sent again; a new statement gets a new id."""
    text = "def pair\n    cube(1) translatex(-1);\n    sphere(0.5) translatex(1);\nend;\npair;\npair translatey(2);\n"
    view = SceneView(str(tmp_path / "s.charli"))
    view.load(text)
    client = Client()
    client.apply(view.sync().encode())
    before = {i: inst["label"] for i, inst in client.instances.items()}
    view.load(text.replace("translatex(-1)", "translatex(-1.5)"))
    header = client.apply(view.sync().encode())
    assert header["moved"] == 2 and header["relabelled"] == 0 and header["contexts"] == 0
    check_labels(view, client)
    assert {i: inst["label"] for i, inst in client.instances.items()} == before
    view.load(text.replace("pair;\n", "pair;\ncone(1, 1);\n"))
    header = client.apply(view.sync().encode())
    assert header["added"] == 1
    check_labels(view, client)


def test_outline_lists_the_definitions(tmp_path):
    text = "def a\n    def b(x) cube(x); end;\n    b(1);\nend;\ndef c cube(1); end;\na;\nc;\n"
    view = SceneView(str(tmp_path / "s.charli"))
    view.load(text)
    outline = view.outline()
    assert [e["name"] for e in outline] == ["a", "c"]
    assert outline[0]["children"][0]["name"] == "b" and outline[0]["children"][0]["params"] == ["x"]
    assert text[outline[1]["from"]:outline[1]["to"]].startswith("def c")


def test_labels_follow_statements_an_edit_made_anew(tmp_path):
    """The same kernel edited (as Kernel.update_source edits it): statements replaced by new objects. The
    scene's packet goes first; the labels are brought up to date when statements are next named."""
    text = "def pair\n    cube(1) translatex(-1);\n    sphere(0.5) translatex(1);\nend;\npair;\npair translatey(2);\n"
    view = SceneView(str(tmp_path / "s.charli"))
    view.load(text)
    client = Client()
    client.apply(view.sync().encode())
    k = view.kernel
    node = k.node("pair")
    old = node.items[0]
    k.remove_item(old)
    new = k.insert_item(node, 0, "cube(1) translatex(-1.5)")       # a new item where the old one stood
    k.refresh()
    header = client.apply(view.sync().encode())
    assert header["moved"] == 2
    packet = view.labels()                                            # asked for before a highlight
    if packet is not None:
        client.apply(packet.encode())
    assert view.labels() is None                                      # nothing more to bring up to date
    assert client.labelled(view.mirror) == expected_labelled(view.drawn)
    at = text.index("pair translatey")
    assert len(client.instances_of(view.statements_at(at + 1, at + 1))) == 2
    assert len(client.instances_of(view.mirror.statement_ids([new]))) == 2    # the cube of both pairs
