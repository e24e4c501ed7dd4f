"""Property: after `update_source(text)` a kernel equals `charli.loads(text)`.

For random scripts (tests/strategies.py) and random edits of their text — a
number changed, a statement inserted or deleted, a character typed or
removed anywhere, several edits in a row — the edited kernel and a fresh one
have the same description, the same spans (every statement, modifier and
expression node), the same numbers, the same script written back and the
same realisations; a text that does not load raises the very errors loading
raises, and leaves the kernel as it was.
"""

from __future__ import annotations

import re

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

import charli
from charli.errors import CharliError
from charli.lang import syntax as S
from charli.scene import description as D
from charli.scene import expr as E
from charli.scene.expr import InterpFn

from helpers import World, followed
from strategies import loop_scripts, scripts

NUMBER = re.compile(r"(?<![\w.])\d+(\.\d+)?")
FRAMES = (0, 7, 30)
_LINKS = {"node", "parent", "binding", "type", "function", "builtin", "model", "target", "control", "kind",
          "var"}


def spans(x, out=None) -> list:
    """(kind, start, end) of every statement, modifier, declaration and expression node, in order."""
    out = [] if out is None else out
    if isinstance(x, (list, tuple)):
        for y in x:
            spans(y, out)
        return out
    if type(x) is InterpFn:  # (its span is its first use's: not a position of the description)
        spans(x.args, out)
        return out
    cls = type(x)
    if cls.__module__ not in (S.__name__, D.__name__, E.__name__):
        return out
    if hasattr(x, "start"):
        out.append((cls.__name__, x.start, x.end))
    names = [n for c in cls.__mro__ for n in getattr(c, "__slots__", ()) if n not in _LINKS]
    for n in dict.fromkeys(names):
        if n not in ("start", "end", "_length") and hasattr(x, n):
            spans(getattr(x, n), out)
    if cls is D.For:
        out.append(("LoopVar", x.var.start, x.var.end))
    return out


def _where(address: dict) -> tuple:
    target = address["target"]
    return (type(target).__name__, target.start, *((k, v) for k, v in address.items() if k != "target"))


def state(k: charli.Kernel) -> dict:
    """What a kernel says about its script, for comparing an edited kernel with a fresh one."""
    out = {"script": k.to_script(), "spans": spans([k.description.root, *k.description.nodes()]),
           "numbers": [(_where(p.address), p.value, p.start, p.end) for p in k.numbers()]}
    for f in FRAMES:
        try:
            r = k.goto_frame(f)
            out[f] = ([(x.kind, x.name, x.params) for x in r], np.asarray(r.world).round(12).tobytes(),
                      [sorted(a.items()) for a in r.attributes()])
        except CharliError as err:
            out[f] = ("error", err.message, err.line, err.column)
    return out


def fresh(text: str):
    try:
        return state(charli.loads(text)), None
    except CharliError as err:
        return None, err


def edits(draw, text: str) -> str:
    """One edit of a script's text."""
    kind = draw(st.sampled_from(["number", "number", "insert", "delete", "char", "line"]))
    if kind == "number":
        found = list(NUMBER.finditer(text))
        if found:
            m = draw(st.sampled_from(found))
            value = draw(st.sampled_from(["0", "1", "2.5", "0.75", "12", "3.125", "-1"]))
            return text[:m.start()] + value + text[m.end():]
    ends = [m.end() for m in re.finditer(r";[^\n]*\n", text)] or [len(text)]
    if kind == "insert":
        at = draw(st.sampled_from(ends))
        stmt = draw(st.sampled_from(["    cube(0.5) translatex(2);\n", "sphere(1) colour(1, 0, 0); // new\n",
                                     "    // a comment\n", "    rotatey(5);\n", "cube({0 at 0 sec ease 2 at 1 sec});\n"]))
        return text[:at] + stmt + text[at:]
    if kind in ("delete", "line"):
        lines = text.split("\n")
        if len(lines) > 2:
            i = draw(st.integers(0, len(lines) - 2))
            if kind == "delete":
                del lines[i]
            else:
                lines.insert(i, lines[i])
            return "\n".join(lines)
    i = draw(st.integers(0, max(0, len(text) - 1)))
    c = draw(st.sampled_from(list("();{}<>,-=.\" /*0a\n") + ["", "end", "//", "x = 1;"]))
    return text[:i] + c + text[i + draw(st.integers(0, 2)):]


@settings(max_examples=150, deadline=None, suppress_health_check=list(HealthCheck))
@given(scripts(), st.data())
def test_a_text_edit_equals_a_fresh_load(text, data):
    k = charli.loads(text)
    k.goto_frame(data.draw(st.sampled_from(FRAMES)))
    current = text
    for _ in range(data.draw(st.integers(1, 3))):
        new = edits(data.draw, current)
        want, err = fresh(new)
        if err is not None:
            before = state(k)
            with pytest.raises(CharliError) as got:
                k.update_source(new)
            assert got.value.format() == err.format()
            assert state(k) == before  # refused: nothing changed
            continue
        k.update_source(new)
        assert state(k) == want, (current, new)
        current = new


def field(n: int = 200) -> str:
    lines = ["def field"]
    for i in range(n):
        spin = " rotatey({0 at 0 sec linear 360 at 2 sec})" if i % 10 == 0 else ""
        lines.append(f"    cube(0.8){spin} translate({i % 20}, 0, {i // 20}); // cube {i}")
    return "\n".join(lines + ["end;", "field;", ""])


def test_a_number_typed_in_a_long_body_reads_two_statements_again():
    text = field()
    k = charli.loads(text)
    k.goto_frame(3)
    at = text.index("translate(7, 0, 5)") + len("translate(")
    new = text[:at] + "7.25" + text[at + 1:]
    done = k.update_source(new)
    assert not done.whole and done.statements <= 3
    k.goto_frame(3)
    assert k.stats["records_rebuilt"] <= 4
    assert state(k) == state(charli.loads(new))


def test_an_inserted_statement_is_read_with_its_neighbours_only():
    text = field()
    k = charli.loads(text)
    at = text.index("    cube(0.8) translate(3, 0, 4);")
    new = text[:at] + "    sphere(0.3) translate(3, 1, 4);\n" + text[at:]
    done = k.update_source(new)
    assert not done.whole and done.statements <= 4
    assert state(k) == state(charli.loads(new))


def test_bad_text_raises_the_load_errors_and_keeps_the_scene():
    text = field(30)
    k = charli.loads(text)
    before = state(k)
    bad = text.replace("translate(4, 0, 0)", "translate(4, 0, nope)")
    with pytest.raises(CharliError) as got:
        k.update_source(bad)
    with pytest.raises(CharliError) as loaded:
        charli.loads(bad)
    assert got.value.format() == loaded.value.format()
    assert state(k) == before


def test_an_api_edit_is_read_again_from_the_next_text():
    text = field(30)
    k = charli.loads(text)
    item = k.node("field").items[12]
    k.set_argument(item, 0, 0.25)   # the text still says 0.8 there
    k.update_source(text)           # the text is the truth
    assert state(k) == state(charli.loads(text))
    k.insert_item("field", 3, "sphere(2);")  # a statement the text cannot place: read whole
    assert k.update_source(text).whole
    assert state(k) == state(charli.loads(text))


def test_a_released_valuator_and_its_number_written_in_the_text():
    text = field(30)
    k = charli.loads(text)
    item = k.node("field").items[5]
    v = k.valuator(item, 0)
    v.value = 0.5
    k.refresh()
    v.release()
    at = text.index("cube(0.8) translate(5, 0, 0)") + len("cube(")
    new = text[:at] + "0.5" + text[at + 3:]
    done = k.update_source(new)
    assert not done.whole
    assert state(k) == state(charli.loads(new))
    assert not k.can_undo  # a text edit is undone in the text


@pytest.mark.parametrize("old, new", [
    ("cube(1) translatex(1);", "cube(1) translatex(1.5);"),                         # the first statement
    ("cube(3) translatex(3); // three", "cube(3) translatex(3.5); // three"),         # the last, its comment
    ("// before two\n    cube(2)", "// before two, again\n    cube(2)"),              # a leading comment
    ("cube(2) translatex(2);", "cube(2) /* inner */ translatex(2) /* before ; */;"),  # comments inside
])
def test_edits_at_the_ends_of_a_definition_body_are_read_alone(old, new):
    text = ("def m\n    var v = 1;\n    cube(1) translatex(1);\n    // before two\n    cube(2) translatex(2);\n"
            "    cube(3) translatex(3); // three\n    // the end\n    limit 2;\nend;\nm;\n")
    assert old in text
    edited = text.replace(old, new)
    k = charli.loads(text)
    k.goto_frame(0)
    done = k.update_source(edited)
    assert not done.whole
    assert state(k) == state(charli.loads(edited))


# ---------------------------------------------------------------- the change report of a text edit


def _shown(r) -> list:
    """Per primitive of a realisation: (its record, its world matrix, its attributes), as values (the
    world compared as numbers, -0 equal to 0, as the change report and the studio's mirror compare it)."""
    attrs = r.attributes()
    return [((p.name, p.params), np.asarray(r.world[i]).tolist(), sorted(attrs[i].items()))
            for i, p in enumerate(r.prims)]


def _as_fresh(shown: list) -> list:
    """`_shown` as compared with a fresh load's: the records and attributes exactly, the world matrices
    to rounding (`helpers.World`: a patch multiplies a placement and its transforms in another order
    than a fresh traversal does). The change report itself is compared exactly, against this kernel."""
    return [(rec, World(m), attrs) for rec, m, attrs in shown]


def _edit_and_follow(k, new: str, frame: int, want=None) -> None:
    """Edit the text and realise `frame`: the change report, applied to what was shown, gives the new
    realisation (nothing changed unreported), which is a fresh load's (`want`)."""
    want = _shown(charli.loads(new).goto_frame(frame)) if want is None else want
    shown, update = _shown(k.realisation), k.realisation.update
    k.update_source(new)
    r = k.goto_frame(frame)
    assert r.update == update + 1
    assert followed(shown, r.changes, _shown(r)) == _shown(r)
    assert _as_fresh(_shown(r)) == _as_fresh(want)


@settings(max_examples=120, deadline=None, suppress_health_check=list(HealthCheck))
@given(st.one_of(scripts(), loop_scripts()), st.data())
def test_a_text_edits_change_report_is_exact(text, data):
    """What the studio relies on to follow an edit without comparing the scene by value."""
    k = charli.loads(text)
    k.goto_frame(data.draw(st.sampled_from(FRAMES)))
    current = text
    for _ in range(data.draw(st.integers(1, 4))):
        new = edits(data.draw, current)
        frame = data.draw(st.sampled_from(FRAMES))
        try:
            want = _shown(charli.loads(new).goto_frame(frame))
        except CharliError:
            continue
        _edit_and_follow(k, new, frame, want)
        current = new


def test_a_patched_recursion_agrees_with_a_fresh_load_to_rounding():
    """Found by the property above (a text edit, then frame 7): the second branch's world matrix,
    patched under a bare `rotatez`, differed from a fresh load's in its last bit, and the exact
    comparison failed. The change report was right; a patch multiplies in another order."""
    text = ("def branch(n)\n    cube(0) translatey(n);\n    for k = 1 to 2\n"
            "        branch(n + k) rotatey(k * 120 + time * 1) scalexyz(2.5);\n    end;\n    limit 2;\nend;\n"
            "rotatez(0.1);\nbranch(1);\n")
    k = charli.loads(text)
    k.goto_frame(0)
    _edit_and_follow(k, text.replace("cube(0)", "cube(0.5)"), 7)
    _edit_and_follow(k, text.replace("cube(0)", "cube(0.5)"), 30)   # the same text again: patched
    assert k.realisation.changes.dirtied  # (the branches turned between the frames)


def test_an_edit_reports_only_the_statement_that_changed():
    """The statements parsed again beside an edit stay the objects they were: the report names one."""
    text = field()
    k = charli.loads(text)
    k.goto_frame(3)
    at = text.index("translate(7, 0, 5)") + len("translate(")
    new = text[:at] + "7.25" + text[at + 1:]
    _edit_and_follow(k, new, 3)
    c = k.realisation.changes
    assert (len(c.removed), len(c.added), len(c.dirtied)) == (0, 0, 1)   # the cube retyped, in its place
    # a statement inserted: one added, nothing removed
    at = new.index("    cube(0.8) translate(3, 0, 4);")
    newer = new[:at] + "    sphere(0.3) translate(3, 1, 4);\n" + new[at:]
    _edit_and_follow(k, newer, 3)
    c = k.realisation.changes
    assert (len(c.removed), len(c.added), len(c.dirtied)) == (0, 1, 0)


def test_edits_in_an_included_script_and_after_splices(tmp_path):
    """An including script edited around its include, with a loop whose bound varies (spliced in and
    out as frames pass) before and after the edits."""
    (tmp_path / "lib.charli").write_text("def post(h) cylinder(0.1, h) translatey(h / 2); end;\n")
    text = ('include "lib.charli";\n'
            "def row\n    for i = 1 to {1 at 0 sec linear 6 at 1 sec}\n        post(i / 2) translatex(i);\n"
            "    end;\nend;\nrow;\ncube(1) translatez(-2);\npost(1) translatez(2);\n")
    path = tmp_path / "s.charli"
    path.write_text(text)
    k = charli.load(path)
    for f in (0, 12, 24, 6):
        k.goto_frame(f)
    steps = [("translatez(-2)", "translatez(-2.5)", 12), ("post(1)", "post(1.5)", 24),
             ("post(i / 2)", "post(i / 3)", 6), ("row;\n", "row;\nrow translatey(3);\n", 18),
             ("linear 6", "linear 4", 24), ("cube(1)", "sphere(1)", 2)]
    for old, new, frame in steps:
        edited = text.replace(old, new)
        shown, update = _shown(k.realisation), k.realisation.update
        k.update_source(edited)
        r = k.goto_frame(frame)
        assert r.update == update + 1
        assert followed(shown, r.changes, _shown(r)) == _shown(r)
        assert _as_fresh(_shown(r)) == _as_fresh(_shown(charli.loads(edited, str(path)).goto_frame(frame)))
        text = edited


def test_tracks_of_constant_cues_move_without_compiling_again():
    """W2's turning cubes (`360 at 100/24 sec`: a constant expression, a cue table) hold no spans in
    their code: an edit that moves them recompiles and rebuilds the edited statement alone."""
    lines = ["def field"]
    for i in range(200):
        spin = " rotatey({0 at 0 sec linear 360 at 100/24 sec})" if i % 10 == 0 else ""
        lines.append(f"    cube(0.8){spin} translate({i % 20}, 0, {i // 20});")
    text = "\n".join(lines + ["end;", "field;", ""])
    k = charli.loads(text)
    k.goto_frame(3)
    at = text.index("translate(7, 0, 0)") + len("translate(")
    new = text[:at] + "7.25" + text[at + 1:]   # three characters longer: the spans after it move
    k.update_source(new)
    k.goto_frame(3)
    assert k.stats["records_rebuilt"] <= 4
    assert state(k) == state(charli.loads(new))


def test_a_cue_value_retyped_keeps_the_analysis():
    """The studio's keystroke on a spin's `360`: a statement whose text differs in a number's digits
    alone is compiled again without the whole description being analysed again."""
    text = field()
    k = charli.loads(text)
    k.goto_frame(12)
    analysis = k._program.analysis
    at = text.index("360") + 1
    for digit in "5675":
        text = text[:at] + digit + text[at + 1:]
        _edit_and_follow(k, text, 12)
        assert k._program.analysis is analysis
    # a statement that gains an expression is analysed again
    text = text.replace("translate(3, 0, 0)", "translate(3, time, 0)")
    _edit_and_follow(k, text, 12)
    assert k._program.analysis is not analysis


def test_an_api_edit_in_a_long_body_realises_its_run_alone():
    """`set_argument` edits a statement in place (the body's items the same objects): the statements
    compiled and realised again are those beside it, not every one after it."""
    lines = ["def field"]
    for i in range(2000):
        spin = " rotatey({0 at 0 sec linear 360 at 2 sec})" if i % 100 == 0 else ""
        lines.append(f"    cube(0.8){spin} translate({i % 50}, 0, {i // 50});")
    k = charli.loads("\n".join(lines + ["end;", "field;", ""]))
    k.goto_frame(3)
    item = k.node("field").items[150]
    k.set_argument(item, 0, 0.5)
    k.goto_frame(3)
    assert k.stats["records_rebuilt"] <= 4
    assert k.stats["records_evaluated"] <= 4 * 200   # its run of 99 statements and the turning cubes
    assert k.realisation.listing() == charli.loads(k.to_script()).goto_frame(3).listing()
