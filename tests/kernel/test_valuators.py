"""Valuator tracks (thesis §3.4.2 "User Interaction"): a number bound to a valuator changes in real time
while animation time stands still; refresh() re-realises that instant rebuilding only what reads it; release
writes the value into the description."""

import random
from pathlib import Path

import pytest
from hypothesis import given, settings, strategies as st

import charli
from charli.errors import CharliError
from charli.scene.description import item_exprs
from charli.scene import expr as E
from charli.scene.expr import InterpolatorTrack, ValuatorTrack

from strategies import scripts
from helpers import snapshot

REGISTRY = charli.Registry.default()
FIELD = ("def field\n" + "".join(f"    cube(1) translate({i}, 0, 0);\n" for i in range(30)) + "end;\n"
         "field;\nsphere(1) translatey({ 0 at 0 sec linear 2 at 1 sec });\n")


def cubes_x(k):
    return [r.params[0] for r in k.realisation if r.name == "translate"]


def fresh(k):
    """A kernel loaded from the kernel's script, at its instant."""
    f = charli.loads(k.to_script(), registry=REGISTRY)
    f.goto_time(k.time)
    return f


def test_moving_a_valuator_rebuilds_only_what_reads_it():
    k = charli.loads(FIELD)
    k.goto_frame(6)
    v = k.valuator(k.node("field").items[4], 0, modifier=0)
    k.refresh()
    for x in (7.5, -2.0, 11.25):
        v.value = x
        k.refresh()
        assert k.time == 0.25 and k.frame == 6  # animation time stood still
        assert k.stats["patched"] == 1 and k.stats["records_rebuilt"] == 1  # the one translate record
        assert cubes_x(k)[4] == x and cubes_x(k)[5] == 5.0
        assert snapshot(k) == snapshot(fresh(k))
    v.value = 7.5  # a value seen before: its record is still cached
    k.refresh()
    assert k.stats["records_rebuilt"] == 0 and cubes_x(k)[4] == 7.5


def test_to_script_shows_the_current_value_and_release_writes_it():
    k = charli.loads(FIELD)
    item = k.node("field").items[2]
    v = k.valuator(item, 0, modifier=0)
    v.value = 4.5
    assert "    cube(1) translate(4.5, 0, 0);" in k.to_script()
    assert v.release() == 4.5 and v.released
    assert type(item.modifiers[0].args[0]) is E.Number and item.modifiers[0].args[0].value == 4.5
    assert k.valuators == []
    k.refresh()
    assert cubes_x(k)[2] == 4.5
    assert k.history() == ["valuator"]
    with pytest.raises(CharliError, match="released"):
        v.value = 1


def test_release_without_moving_restores_the_description_and_logs_nothing():
    k = charli.loads(FIELD)
    before = k.to_script()
    item = k.node("field").items[0]
    original = item.modifiers[0].args
    v = k.valuator(item, 1, modifier=0)
    v.release()
    assert item.modifiers[0].args is original and k.history() == [] and k.to_script() == before


def test_a_variable_initialiser_drives_everything_that_reads_it():
    k = charli.loads("var w = 1;\ndef row\n    cube(w) translatex(1);\n    cube(2) translatex(3);\nend;\n"
                     "row;\nrow translatey(2);\nsphere(w);\ncone(1, 2);\n")
    k.goto_frame(0)
    v = k.valuator(k.variable("", "w"))
    k.refresh()
    v.value = 0.5
    k.refresh()
    assert [r.params for r in k.realisation if r.kind == "primitive"] == [
        (0.5,), (2.0,), (0.5,), (2.0,), (0.5,), (1.0, 2.0)]
    assert k.stats["records_rebuilt"] == 2  # cube(w), shared by both rows, and sphere(w)
    assert k.to_script().startswith("var w = 0.5;")
    v.release()
    assert k.node().variables[0].init == E.Number(0.5)


def test_a_cue_value_and_a_point_part():
    k = charli.loads("sphere(1) translatey({ 0 at 0 sec linear 2 at 1 sec });\nline(<0, 0, 0>, <1, 2, 3>);\n")
    k.goto_time(0.5)
    sphere, line = k.node().items
    v = k.valuator(sphere, 0, modifier=0, cue=1)
    w = k.valuator(line, 1, part="y")
    v.value = 4
    w.value = -1
    k.refresh()
    assert [r.params for r in k.realisation if r.name == "translatey"] == [(2.0,)]
    assert [r.params for r in k.realisation if r.name == "line"] == [((0.0, 0.0, 0.0), (1.0, -1.0, 3.0))]
    assert "translatey({ 0 at 0 sec linear 4 at 1 sec })" in k.to_script()
    v.release()
    w.release()
    assert k.to_script() == ("sphere(1) translatey({ 0 at 0 sec linear 4 at 1 sec });\n"
                             "line(<0, 0, 0>, <1, -1, 3>);\n")
    assert type(sphere.modifiers[0].args[0]) is InterpolatorTrack


def test_valuators_inside_a_model_instanced_by_another():
    # the middle model's cache key must hold the valuator's value even though nothing else about it changed
    text = ("def inner\n    cube(1) translatey(time);\n    sphere(0.5);\nend;\n"
            "def middle\n    inner;\n    inner translatex(2);\nend;\nmiddle;\nmiddle translatez(5);\n")
    k = charli.loads(text)
    k.goto_frame(3)
    v = k.valuator(k.node("inner").items[1], 0)
    for x in (1.5, 2.5, 1.5):
        v.value = x
        k.refresh()
        assert [r.params for r in k.realisation if r.name == "sphere"] == [(x,)] * 4
        assert snapshot(k) == snapshot(fresh(k))
    k.goto_frame(4)  # time moves on with the valuator still bound
    assert snapshot(k) == snapshot(fresh(k))


def test_a_valuator_in_a_model_instanced_in_a_loop_of_a_body_also_bound():
    # found by the property test: binding `a` edits the script's body, binding `b` animates `m`; the body's
    # `for` was kept as compiled before, `m;` in a static run cached without `b`'s value, so `b` moved once
    text = "def m\n    translate(0, -1, 0);\nend;\ncube(1);\nfor i = 1 to 1\n    m;\nend;\ncube(time);\n"
    k = charli.loads(text)
    k.goto_frame(20)
    k.valuator(k.node().items[0], 0)
    b = k.valuator(k.node("m").items[0], 0)
    for x in (0.5, 2.0, 0.5):
        b.value = x
        k.refresh()
        assert [r.params for r in k.realisation if r.name == "translate"] == [(x, -1.0, 0.0)]
        assert snapshot(k) == snapshot(fresh(k))


def test_two_valuators_in_one_argument_list_are_released_together():
    k = charli.loads("cube(1) translate(1, 2, 3);\n")
    item = k.node().items[0]
    a = k.valuator(item, 0, modifier=0)
    b = k.valuator(item, 2, modifier=0)
    a.value, b.value = 10, 30
    b.release()
    assert a.released and b.released
    assert k.to_script() == "cube(1) translate(10, 2, 30);\n"
    k.undo()
    assert k.to_script() == "cube(1) translate(1, 2, 3);\n"


def test_an_edit_releases_the_valuators_in_use():
    k = charli.loads(FIELD)
    v = k.valuator(k.node("field").items[0], 0)
    v.value = 3
    k.set_argument(k.node("field").items[1], 0, 2)
    assert v.released and k.history() == ["valuator", "set argument"]
    assert k.to_script().splitlines()[1] == "    cube(3) translate(0, 0, 0);"


def test_bad_bindings_and_values_are_charli_errors():
    k = charli.loads("var g;\ncube(1 + 2) translate(1, 2, 3);\nline(<0, 0, 0>, <1, 1, 1>);\n")
    cube, line = k.node().items
    before = k.to_script()
    for bad in [lambda: k.valuator(cube, 0), lambda: k.valuator(cube, 5), lambda: k.valuator(line, 0),
                lambda: k.valuator(line, 0, part=7), lambda: k.valuator(cube, 0, modifier=0, cue=0),
                lambda: k.valuator(k.variable("", "g")), lambda: k.valuator(cube, None)]:
        with pytest.raises(CharliError):
            bad()
    v = k.valuator(cube, 0, modifier=0)
    with pytest.raises(CharliError):
        k.valuator(cube, 0, modifier=0)
    for x in (float("nan"), float("inf"), "3", True, None):
        with pytest.raises(CharliError):
            v.value = x
    v.release()
    assert k.to_script() == before


def test_analysis_treats_a_valuator_as_varying():
    k = charli.loads(FIELD)
    k.compile()
    item = k.node("field").items[0]
    assert not k._program.analysis.item_varying(item, k.node("field"))
    k.valuator(item, 0)
    k.refresh()
    analysis = k._program.analysis
    assert analysis.item_varying(item, k.node("field"))
    assert analysis.facts[k.node("field")].valuators == analysis.facts[k.node()].valuators
    assert any(type(e) is ValuatorTrack for e in item_exprs(item))


@settings(max_examples=30, deadline=None)
@given(scripts(), st.randoms(use_true_random=False), st.integers(0, 48))
def test_moving_valuators_equals_a_fresh_load_of_the_script(text, rnd: random.Random, frame):
    k = charli.loads(text, "gen.charli", registry=REGISTRY, max_records=200_000)
    try:
        k.goto_frame(frame)
    except CharliError:
        return
    places = k.numbers()  # anywhere: arguments, points, cue values and times, operands, initialisers, limits
    if not places:
        return
    bound = [k.valuator(**p.address) for p in rnd.sample(places, min(3, len(places)))]
    for _ in range(3):
        for v in bound:
            v.value = rnd.choice([0.0, 0.5, -1.5, 2.0, v.value])
        try:
            k.refresh()
            got = snapshot(k)
        except CharliError as err:
            got = ("error", err.message)
        try:
            want_k = charli.loads(k.to_script(), "gen.charli", registry=REGISTRY, max_records=200_000)
        except CharliError:
            # a loader's checks of constants (cue times in order) meet a bound number only where it is
            # evaluated, as for any animated value: a model never instanced is never checked
            continue
        try:
            want_k.goto_frame(frame)
            want = snapshot(want_k)
        except CharliError as err:
            want = ("error", err.message)
        assert got == want
    script = k.to_script()
    for v in bound:
        v.release()
    assert k.to_script() == script


def test_every_number_of_a_script_can_be_found_by_its_span_and_bound():
    text = ("var g = 2;\ndef m(a)\n    cube(a) translate(1, { 0 at 0 sec linear 3 at 1 sec }, 0);\n    limit 1;\nend;\n"
            "m(4) rotatey(30);\nline(<0, 0, 0>, <5, 6, 7>);\ng = 8;\nif (g > 9)\n    sphere(1);\nend;\n")
    k = charli.loads(text)
    places = k.numbers()
    written = [text[p.start:p.end] for p in places]
    values = [p.value for p in places]
    assert written == [str(int(v)) for v in values]
    assert values == [2, 1, 0, 0, 3, 1, 0, 1, 4, 30, 0, 0, 0, 5, 6, 7, 8, 9, 1]  # cue values and times too
    at = next(p for p in places if p.value == 6)  # the y of the line's second point, by its span
    assert text.index("6") == at.start
    v = k.valuator(**at.address)
    v.value = 60
    cue = next(p for p in places if p.value == 3)
    w = k.valuator(**cue.address)
    w.value = 33
    k.goto_time(1)
    assert [r.params for r in k.realisation if r.name == "line"] == [((0.0, 0.0, 0.0), (5.0, 60.0, 7.0))]
    assert [r.params for r in k.realisation if r.name == "translate"] == [(1.0, 33.0, 0.0)]
    for p in places:
        if p.target is not at.target and p.target is not cue.target:
            k.valuator(**p.address).value = p.value + 1
    k.refresh()
    fresh = charli.loads(k.to_script())
    fresh.goto_time(1)
    assert snapshot(k) == snapshot(fresh)
    others = [p for p in places if p.target is not at.target and p.target is not cue.target]
    assert len(k.valuators) == 2 + len(others) and k.numbers(k.node("m")) == []  # bound: no longer plain numbers
    for v in k.valuators:
        v.release()
    assert k.to_script() == fresh.to_script()
    assert [p.value for p in k.numbers(k.node("m"))] == [2]  # the definition's own: its limit (now 2)
    assert len(k.numbers(k.node().items[0])) == 2  # m(4) rotatey(30)
    if_item = k.node().items[-1]
    (nine,) = k.numbers(if_item)  # inside `g > 9`: reached by a path
    assert nine.path == (("right", 0),) and nine.value == 10
    k.replace_number(if_item, None, "{ 0 at 0 sec step 20 at 1 sec }", path=nine.path)
    assert "if (g > { 0 at 0 sec step 20 at 1 sec })" in k.to_script()


def test_a_valuator_moved_on_a_frame_replayed_from_a_capture():
    script = (Path(__file__).resolve().parents[2] / "examples" / "motion" / "glider.charli").read_text()
    k = charli.loads(script)
    for f in (0, 5, 6, 5):  # frame 5 shown again: replayed from its capture
        k.goto_frame(f)
    assert k.stats.get("frames_replayed") == 1
    wing = k.node("plane").items[1]
    v = k.valuator(wing, 0, modifier=0)  # the wing's span, scale(0.2, ...)
    k.refresh()
    for x in (0.5, 0.9):
        v.value = x
        k.refresh()
        assert [r.params[0] for r in k.realisation if r.name == "scale"][0] == x
        k.goto_frame(6)
        k.goto_frame(5)
        assert [r.params[0] for r in k.realisation if r.name == "scale"][0] == x
    fresh = charli.loads(k.to_script())
    for f in (0, 5):
        fresh.goto_frame(f)
    assert snapshot(k) == snapshot(fresh)


def test_a_valuator_moved_from_minus_zero_to_zero_writes_zero():
    """-0 and 0 are written apart (`-0` keeps its sign), so moving a valuator from one to the other is
    a move: released, the script says the value it was left at (the property test's failing case)."""
    k = charli.loads("cube(-(0));\n")
    k.goto_frame(0)
    v = k.valuator(**k.numbers()[0].address)
    v.value = 0.0
    k.refresh()
    bound = k.to_script()
    v.release()
    assert bound == k.to_script() == "cube(0);\n"
