"""The change report: what an update added, removed and dirtied, by primitive.

Geometry and transform changes are reported exactly; an attribute record that
changed is reported even when a later attribute of the same kind hides it.
"""


import numpy as np
from hypothesis import given, settings, strategies as st

import charli

from strategies import scripts

REGISTRY = charli.Registry.default()


def state(r):
    return list(r.prims), np.array(r.world), [dict(a) for a in r.attributes()]


def test_first_update_adds_everything():
    k = charli.loads("cube(1);\nsphere(1);\n")
    ch = k.realisation.changes
    assert ch.rebuilt and ch.added == (0, 1) and not ch.removed and not ch.dirtied


def test_a_turning_cube_dirties_only_its_transform():
    cubes = "\n".join(f"    cube(1) translate({i}, 0, 0);" for i in range(20))
    k = charli.loads(f"def f\n{cubes}\n    cube(1) rotatey(time * 90);\n{cubes}\nend;\nf;\n")
    k.goto_frame(0)
    k.goto_frame(1)
    ch = k.realisation.changes
    assert not ch.rebuilt
    assert dict(ch.dirtied) == {20: frozenset({"transform"})}
    k.goto_frame(1)
    assert k.realisation.changes.empty


def test_an_animated_colour_dirties_attributes_and_a_new_shape_its_geometry():
    k = charli.loads("cube(1) colour(time, 0, 0);\nsphere({ 1 at 0 sec linear 2 at 1 sec });\ncube(3);\n")
    k.goto_frame(0)
    k.goto_frame(6)
    ch = k.realisation.changes
    assert not ch.rebuilt
    assert dict(ch.dirtied) == {0: frozenset({"attributes"}), 1: frozenset({"geometry"})}


def test_an_if_that_switches_reports_added_and_removed():
    k = charli.loads("cube(1);\nif (time > 1)\n    sphere(1);\n    sphere(2);\nend;\ncone(1, 1);\n")
    k.goto_time(0)
    k.goto_time(2)
    ch = k.realisation.changes
    assert ch.rebuilt and ch.added == (1, 2) and ch.removed == () and not ch.dirtied
    k.goto_time(0)
    ch = k.realisation.changes
    assert ch.removed == (1, 2) and ch.added == ()


@settings(max_examples=40)
@given(scripts(), st.lists(st.integers(0, 100), min_size=2, max_size=5))
def test_primitives_the_report_leaves_out_did_not_change(text, frames):
    k = charli.loads(text, registry=REGISTRY, max_records=200_000)
    k.goto_frame(frames[0])
    before = state(k.realisation)
    for f in frames[1:]:
        k.goto_frame(f)
        r = k.realisation
        after = state(r)
        ch = r.changes
        assert len(after[0]) == len(before[0]) - len(ch.removed) + len(ch.added)
        if not ch.rebuilt:
            assert not ch.added and not ch.removed
            for i in range(len(after[0])):
                same_geometry = before[0][i] is after[0][i]
                same_place = np.array_equal(before[1][i], after[1][i])
                same_look = before[2][i] == after[2][i]
                aspects = ch.dirtied.get(i, frozenset())
                # what the report leaves out did not change; geometry and transform are reported exactly
                assert same_geometry == ("geometry" not in aspects), i
                assert same_place == ("transform" not in aspects), i
                assert same_look or "attributes" in aspects, i  # attributes may be reported conservatively
        else:
            kept = [i for i in range(len(after[0])) if i not in ch.added]
            assert len(kept) == len(before[0]) - len(ch.removed)
        before = after


def test_a_change_hidden_by_a_zero_scale_is_not_reported():
    # found by the property test: the matrix after scalexyz(0) does not move, so nothing changed
    k = charli.loads("scalexyz(0);\nline(<0, 0, 0>, <0, 0, 1>) translatex(time);\n")
    k.goto_frame(0)
    k.goto_frame(1)
    assert k.realisation.changes.empty
