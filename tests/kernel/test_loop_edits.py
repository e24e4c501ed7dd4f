"""Edits of a number inside a `for` body keep the loop and its realised iterations.

The edited statement is compiled again in place (`charli.kernel.loopedit`) and
only its records whose expressions changed are written where they stand, in
every iteration that realised it, through `set_argument` and as text typed
(`update_source`). The counts say so; the property says that a viewer that
applies only the change reports holds what a fresh load shows, for random loop
scripts and random edits of the numbers inside their loops (nested loops, `if`s
on loop variables, bounds that vary and numbers that feed them, so that loops
splice).
"""

from __future__ import annotations

import re

import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

import charli
from charli.errors import CharliError
from charli.scene.description import walk_items

from helpers import followed, snapshot
from strategies import loop_scripts

FLAT = """def field
    for i = 0 to 1999
        if (i % 100 = 0)
            cube(0.8) rotatey({0 at 0 sec linear 360 at 4 sec}) translate(i % 100, 0, floor(i / 100));
        else
            cube(0.8) translate(i % 100, 0, floor(i / 100));
        end;
    end;
end;
field;
"""

NESTED = """def field
    for i = 0 to 39
        for j = 0 to 49
            if (i % 10 = 5 & j % 10 = 5)
                cube(0.8) rotatey({0 at 0 sec linear 360 at 4 sec}) translate(i, 0, j);
            else
                cube(0.8) translate(i, 0, j);
            end;
        end;
    end;
end;
field;
"""


def _shown(r) -> list:
    attrs = r.attributes()
    return [((p.name, p.params), [round(x, 9) + 0.0 for x in r.world[i].ravel().tolist()], sorted(attrs[i].items()))
            for i, p in enumerate(r.prims)]


def _fresh(text: str, frame: int):
    k = charli.loads(text)
    k.goto_frame(frame)
    return snapshot(k)


def _retyped(text: str, old: str, new: str, last: bool = True) -> str:
    i = text.rindex(old) if last else text.index(old)
    return text[:i] + new + text[i + len(old):]


def test_a_number_typed_in_a_loop_body_rewrites_only_its_records():
    """W2-flat's still cubes resized as text: the loop stays, one cube record is made for the 1,980
    iterations that realise it, nothing is realised again, and the report names those cubes alone."""
    k = charli.loads(FLAT)
    k.goto_frame(12)
    new = _retyped(FLAT, "cube(0.8)", "cube(0.75)")
    done = k.update_source(new)
    r = k.goto_frame(12)
    assert not done.whole
    assert k.stats["patched"] == 1 and k.stats["statements_compiled"] == 1
    assert k.stats["records_rebuilt"] == 1
    assert k.stats["swapped"] == 1980   # the statement written in place in each of its iterations
    assert k.stats["records_evaluated"] <= 1980 + 4 * 20   # the cube's record in each iteration, the turning cubes
    assert not r.changes.rebuilt and not r.changes.added and not r.changes.removed
    assert len(r.changes.dirtied) == 1980 and all(a == {"geometry"} for a in r.changes.dirtied.values())
    assert snapshot(k) == _fresh(new, 12)
    k.goto_frame(13)
    assert k.stats["swapped"] == 0   # (counted in the update that wrote them, as every counter is)


def test_set_argument_inside_nested_loops_rewrites_the_iterations_of_its_branch():
    """`set_argument` of the turning cubes' size in W2-nested's `if`: 20 records written, none rebuilt
    but the new cube; then the still cubes' size: 1,980."""
    k = charli.loads(NESTED)
    k.goto_frame(5)
    branch = k.node("field").items[0].body[0].body[0]
    for item, n in ((branch.then[0], 20), (branch.orelse[0], 2000 - 20)):
        before = _shown(k.realisation)
        k.set_argument(item, 0, 0.5)
        r = k.goto_frame(5)
        assert k.stats["patched"] == 1 and k.stats["records_rebuilt"] <= (21 if n == 20 else 1)
        assert len([i for i, a in r.changes.dirtied.items() if "geometry" in a]) == n
        assert followed(before, r.changes, _shown(r)) == _shown(r)
        assert snapshot(k) == _fresh(k.to_script(), 5)


def test_an_edited_transform_that_reads_the_loop_variable_is_evaluated_for_its_iterations():
    """`translate(i, 0, j)` becoming `translate(i, 1, j)`: a record per iteration (each its own
    place), their world matrices moved; the cube records stand."""
    k = charli.loads(NESTED)
    k.goto_frame(3)
    new = _retyped(NESTED, "translate(i, 0, j)", "translate(i, 1, j)")
    before = _shown(k.realisation)
    k.update_source(new)
    r = k.goto_frame(3)
    assert k.stats["patched"] == 1 and k.stats["records_rebuilt"] == 2000 - 20
    assert len(r.changes.dirtied) == 2000 - 20
    assert all(a == {"transform"} for a in r.changes.dirtied.values())
    assert followed(before, r.changes, _shown(r)) == _shown(r) == _shown(charli.loads(new).goto_frame(3))


def test_edits_the_loop_cannot_follow_in_place_rebuild_it():
    """A bound edited, or a statement that gains a modifier: the loop is compiled and realised again,
    and the realisation is a fresh load's."""
    k = charli.loads(FLAT)
    k.goto_frame(4)
    for old, new in (("0 to 1999", "0 to 1499"), ("cube(0.8) translate", "cube(0.8) rotatex(3) translate")):
        text = _retyped(FLAT, old, new)
        k.update_source(text)
        k.goto_frame(4)
        assert k.stats["patched"] == 0
        assert snapshot(k) == _fresh(text, 4)
        k.update_source(FLAT)
        k.goto_frame(4)


def test_a_number_typed_in_a_loop_statement_with_a_cast_keeps_its_loop_variable_bound():
    """Bug: retyping a number of a statement inside a `for` whose cast's modifiers read the loop
    variable raised a bare KeyError: the graft bound again the loop variables of the statement's
    arguments and modifiers, not of its cast's modifiers."""
    text = "def f\n    for i = 0 to 3\n        cube(0.8) cast to mesh translate(i, 0, 0);\n    end;\nend;\nf;\n"
    k = charli.loads(text)
    k.goto_frame(0)
    new = _retyped(text, "0.8", "0.5")
    k.update_source(new)
    k.goto_frame(0)
    assert snapshot(k) == _fresh(new, 0)


@pytest.mark.parametrize("extra", [0, 17])  # a tile realised in line, and one too long for that
def test_a_number_retyped_in_a_model_reaches_its_instances_that_do_not_vary(extra):
    """Bug (found by the text-edit property): a number retyped in a model whose parameters vary in
    one call left the model's still instances in a loop (constant arguments, realised once with their
    iteration, no entry a patch comes to) with their old records; the edit rebuilds there now."""
    body = "".join(f"    cube(0.1) translatey({i});\n" for i in range(extra))
    text = ("def tile(a, b, s)\n    cube(0.3) rotatey(s) translate(a, 0, b);\n" + body + "end;\n"
            "def field\n    for i1 = 0 to 3\n        tile(i1, time * 5 * i1, i1);\n        tile(i1, i1, i1);\n"
            "    end;\nend;\nfield;\n")
    k = charli.loads(text)
    k.goto_frame(0)
    new = _retyped(text, "translate(a, 0, b)", "translate(a, 1, b)")
    for frame in (0, 7):
        k.update_source(new)
        k.goto_frame(frame)
        assert snapshot(k) == _fresh(new, frame)


NUMBER = re.compile(r"(?<![\w.])\d+(\.\d+)?")


def _loop_number_edit(draw, text: str) -> str:
    """One number inside the script's loops retyped (a bound, a condition, an argument)."""
    at = text.index("    for ")
    found = [m for m in NUMBER.finditer(text) if m.start() > at]
    m = draw(st.sampled_from(found))
    value = draw(st.sampled_from(["0", "1", "2", "0.5", "0.75", "3", "1.25"]))
    return text[:m.start()] + value + text[m.end():]


FRAMES = (0, 7, 30)


@settings(max_examples=120, deadline=None, suppress_health_check=list(HealthCheck))
@given(st.one_of(loop_scripts(), loop_scripts(plain=True)), st.data())
def test_number_edits_inside_loops_report_exactly_what_a_fresh_load_shows(text, data):
    """What the studio relies on: the change report of each edit, applied to what was shown, gives
    the new realisation, which is a fresh load's, through text edits and `set_argument` alike."""
    k = charli.loads(text)
    k.goto_frame(data.draw(st.sampled_from(FRAMES)))
    current = text
    for _ in range(data.draw(st.integers(1, 4))):
        frame = data.draw(st.sampled_from(FRAMES))
        new = _loop_number_edit(data.draw, current)
        try:
            want = _shown(charli.loads(new).goto_frame(frame))
        except CharliError:
            continue
        shown, update = _shown(k.realisation), k.realisation.update
        k.update_source(new)
        r = k.goto_frame(frame)
        assert r.update == update + 1
        assert followed(shown, r.changes, _shown(r)) == _shown(r) == want, (current, new)
        current = new
        # and the same through the API: a number of a statement inside the field's loop
        items = [it for it in walk_items(k.node("field").items[0].body) if getattr(it, "args", None)
                 and type(it.args[0]).__name__ == "Number"]
        if items:
            item = data.draw(st.sampled_from(items))
            k.set_argument(item, 0, data.draw(st.sampled_from([0.25, 0.5, 2.0])))
            shown, update = _shown(r), r.update
            r = k.goto_frame(frame)
            current = k.to_script()
            assert followed(shown, r.changes, _shown(r)) == _shown(r) == _shown(charli.loads(current).goto_frame(frame))
            k.update_source(current)
            r = k.goto_frame(frame)


def _long_body(n: int = 300) -> str:
    lines = ["def field"]
    for i in range(n):
        spin = " rotatey({0 at 0 sec linear 360 at 2 sec})" if i % 10 == 0 else ""
        lines.append(f"    cube(0.8){spin} translate({i % 20}, 0, {i // 20});")
    return "\n".join(lines + ["end;", "field;", ""])


def test_a_number_typed_in_a_statement_of_a_long_body_patches_it_in_place():
    """Outside loops too: a cube's size retyped (a statement inside a run of constant ones) and a
    spin's cue retyped (a statement the patch evaluates) keep the realisation, which is patched: the
    one cube record made, nothing realised again, the report naming the one instance."""
    text = _long_body()
    k = charli.loads(text)
    k.goto_frame(6)
    for old, new in (("cube(0.8) translate(7, 0, 7)", "cube(0.75) translate(7, 0, 7)"), ("360", "350")):
        before = _shown(k.realisation)
        text = text.replace(old, new, 1)
        k.update_source(text)
        r = k.goto_frame(6)
        assert k.stats["patched"] == 1 and k.stats["statements_compiled"] == 1
        assert k.stats["records_rebuilt"] <= 1
        assert len(r.changes.dirtied) == 1
        assert followed(before, r.changes, _shown(r)) == _shown(r)
        assert snapshot(k) == _fresh(text, 6)
