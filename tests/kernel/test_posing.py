"""Posing (charli.kernel.posing, Kernel.pose): an instance given a new world matrix by a move, a rotation or
a scale, written into the statement's transforms; and a cue's time moved on a timeline.

The facts: after a pose the instance stands exactly where it was posed (to the six decimals a pose
writes), the other instances of the statement follow, the edit is one undoable step, and the same plan
written as text changes of the script reads back as the description the editing API made.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

import charli
from charli.errors import CharliError
from charli.kernel.posing import Address, track_at


def turned(axis: str, degrees: float) -> np.ndarray:
    c, s = math.cos(math.radians(degrees)), math.sin(math.radians(degrees))
    k = "xyz".index(axis)
    R = np.eye(4)
    i, j = [(1, 2), (2, 0), (0, 1)][k]
    R[i, i], R[i, j], R[j, i], R[j, j] = c, -s, s, c
    return R


def moved(d) -> np.ndarray:
    T = np.eye(4)
    T[:3, 3] = d
    return T


def target_for(W: np.ndarray, mode: str, amount) -> np.ndarray:
    """The world matrix a gizmo makes from W: a move in world space, a turn about the instance's origin in
    the axes of the frame `P` of its statement (as the gizmo is oriented), a scale along its own axes."""
    if mode == "translate":
        return moved(amount) @ W
    if mode == "rotate":
        axis, degrees, P = amount
        o = W[:3, 3]
        Rw = np.eye(4)
        Rw[:3, :3] = P[:3, :3] @ turned(axis, degrees)[:3, :3] @ np.linalg.inv(P[:3, :3])
        return moved(o) @ Rw @ moved(-o) @ W
    return W @ np.diag([*amount, 1.0])


def text_applied(text: str, plan) -> str:
    out, at = [], 0
    for start, end, insert in plan.text_edits():
        out += [text[at:start], insert]
        at = end
    return "".join(out) + text[at:]


# scripts whose first primitive is the one posed: a frame around it (bare transforms, a reference with
# transforms), and transforms of its own, some animated
FRAMES = ["", "rotatey(30);\n", "translate(1, 2, 3);\nrotatex(-20);\n"]
OWN = [
    "", " translatex(2)", " translate(1, -1, 0.5)", " rotatey(40) translate(0, 1, 0)", " scale(1, 2, 1) rotatez(30)",
    " scalexyz(2) translatey({0 at 0 sec linear 4 at 2 sec})", " rotatey({0 at 0 sec ease 90 at 2 sec}) translatex(1)",
    " colour(1, 0, 0) translatez(i * 2)", " translatex(1) rotatez(30) translatey(1)",
]


@st.composite
def posing_case(draw):
    frame = draw(st.sampled_from(FRAMES)).replace("\n", "\n    ")
    own = draw(st.sampled_from(OWN))
    outer = draw(st.sampled_from(["thing(3);", "thing(1) translatex(-2) rotatez(15);", "for i = 1 to 2 thing(i); end;"]))
    script = f"def thing(i)\n    {frame}cube(1){own};\nend;\n{outer}\n"
    mode = draw(st.sampled_from(["translate", "rotate", "scale"]))
    if mode == "translate":
        amount = tuple(draw(st.sampled_from([0.0, 0.5, -1.25, 2.0])) for _ in range(3))
        if not any(amount):
            amount = (0.5, 0.0, 0.0)
    elif mode == "rotate":
        amount = (draw(st.sampled_from("xyz")), draw(st.sampled_from([15.0, -30.0, 90.0])))
    else:
        amount = tuple(draw(st.sampled_from([1.0, 1.5, 0.5])) for _ in range(3))
        if all(a == 1 for a in amount):
            amount = (2.0, 2.0, 2.0)
    frame_no = draw(st.sampled_from([0, 12, 24, 30]))
    return script, mode, amount, frame_no


@settings(deadline=None)
@given(posing_case())
def test_a_posed_instance_stands_where_it_was_posed(case):
    script, mode, amount, frame = case
    k = charli.loads(script)
    k.goto_frame(frame)
    r = k.realisation
    W = np.asarray(r.world[0], dtype=float)
    if mode == "rotate":
        from charli.kernel.posing import statement_frame

        P = statement_frame(r, 0, r.prims[0].item)[0]
        amount = (*amount, P)
    target = target_for(W, mode, amount)
    plan = k.plan_pose(0, target, mode)
    others = [np.asarray(m) for m in r.world[1:]]
    k.apply_plan(plan)
    k.goto_frame(frame)
    assert np.allclose(k.realisation.world[0], target, atol=1e-5), (script, plan.ops, k.to_script())
    # the text the studio writes reads back as the description the editing API made
    again = charli.loads(text_applied(script, plan))
    assert again.to_script() == k.to_script()
    again.goto_frame(frame)
    assert np.allclose(again.realisation.world[0], target, atol=1e-5)
    # one undoable step
    assert k.undo()
    k.goto_frame(frame)
    assert np.allclose(k.realisation.world[0], W) and all(np.allclose(a, b) for a, b in zip(k.realisation.world[1:], others))
    assert k.to_script() == charli.loads(script).to_script()


def test_a_move_folds_into_the_last_translate_and_otherwise_is_appended():
    cases = {
        "cube(1) translatex(2);": ((0.5, 0, 0), "cube(1) translatex(2.5);"),
        "cube(1) translatex(2);\u200b": ((0, 1, 0), "cube(1) translate(2, 1, 0);"),
        "cube(1) translate(1, 2, 3);": ((0, 0, -1), "cube(1) translate(1, 2, 2);"),
        "cube(1) colour(1, 0, 0);": ((1, 0, 0), "cube(1) translatex(1) colour(1, 0, 0);"),
        "cube(1);": ((0, 2, 0), "cube(1) translatey(2);"),
        "cube(1) translate(1, 0, 0) rotatey(90);": ((1, 0, 0), "cube(1) translate(1, 0, 0) rotatey(90) translatex(1);"),
    }
    for text, (d, expected) in cases.items():
        text = text.replace("\u200b", "")
        k = charli.loads(text)
        W = k.realisation.world[0]
        plan = k.plan_pose(0, moved(d) @ W, "translate")
        assert text_applied(text, plan) == expected, (text, plan.ops)


def test_a_turn_goes_before_the_last_translate_and_a_scale_first():
    text = "cube(1) translatex(2);"
    k = charli.loads(text)
    W = k.realisation.world[0]
    plan = k.plan_pose(0, moved(W[:3, 3]) @ turned("y", 30) @ moved(-W[:3, 3]) @ W, "rotate")
    assert text_applied(text, plan) == "cube(1) rotatey(30) translatex(2);"
    text = "cube(1) rotatey(30) translatex(2);"
    k = charli.loads(text)
    W = k.realisation.world[0]
    plan = k.plan_pose(0, moved(W[:3, 3]) @ turned("y", 15) @ moved(-W[:3, 3]) @ W, "rotate")
    assert text_applied(text, plan) == "cube(1) rotatey(45) translatex(2);"     # folded into the turn there
    plan = k.plan_pose(0, W @ np.diag([2, 1, 1, 1.0]), "scale")
    assert text_applied(text, plan) == "cube(1) scale(2, 1, 1) rotatey(30) translatex(2);"
    text = "cube(1) scalexyz(2) translatex(1);"
    k = charli.loads(text)
    plan = k.plan_pose(0, k.realisation.world[0] @ np.diag([1.5, 1.5, 1.5, 1.0]), "scale")
    assert text_applied(text, plan) == "cube(1) scalexyz(3) translatex(1);"


def test_posing_an_animated_transform_keys_a_cue_at_the_current_time():
    text = "cube(1) translatex({0 at 0 sec linear 2 at 2 sec});"
    k = charli.loads(text)
    k.goto_frame(24)                                        # 1 sec: x = 1
    W = k.realisation.world[0]
    plan = k.plan_pose(0, moved((0.5, 0, 0)) @ W, "translate")
    assert text_applied(text, plan) == "cube(1) translatex({ 0 at 0 sec linear 1.5 at 1 sec linear 2 at 2 sec });"
    k.apply_plan(plan)
    k.goto_frame(24)
    W = k.realisation.world[0]
    plan = k.plan_pose(0, moved((0.25, 0, 0)) @ W, "translate")   # a cue at that time: it takes the value
    k.apply_plan(plan)
    assert "linear 1.75 at 1 sec linear" in k.to_script()
    k.goto_frame(0)                                         # the other cues are where they were
    assert k.realisation.world[0][0, 3] == 0
    # cues written in frames get a frame cue; before the first cue, a cue in front
    text = "cube(1) rotatey({10 at frame 12 ease 90 at frame 48});"
    k = charli.loads(text)
    k.goto_frame(6)
    W = k.realisation.world[0]
    plan = k.plan_pose(0, turned("y", 20) @ W, "rotate")
    assert text_applied(text, plan) == "cube(1) rotatey({ 30 at frame 6 ease 10 at frame 12 ease 90 at frame 48 });"


def test_the_plan_says_how_many_instances_follow():
    k = charli.loads("for i = 1 to 5 cube(0.5) translatex(i); end;")
    plan = k.plan_pose(2, moved((0, 1, 0)) @ k.realisation.world[2], "translate")
    assert plan.instances == 5 and "5 instances" in plan.message
    k.apply_plan(plan)
    assert all(w[1, 3] == 1 for w in k.refresh().world)
    assert "translate(i, 1, 0)" in k.to_script()


def test_what_cannot_be_posed_is_refused():
    k = charli.loads("def m cube(1); end; m translatex(1);")
    with pytest.raises(CharliError):
        k.plan_pose(5, np.eye(4), "translate")
    with pytest.raises(CharliError):
        k.plan_pose(0, np.eye(4), "fly")
    k = charli.loads("cube(1) scalexyz(0);")
    with pytest.raises(CharliError):
        k.plan_pose(0, moved((1, 0, 0)), "translate")


# ---------------------------------------------------------------- cues moved on a timeline
def cue_plan(text, offset_of, cue, seconds, fps=24):
    k = charli.loads(text, fps=fps)
    at = text.index(offset_of) + 1
    item = next(it for it in k.description.root.items if it.start <= at <= it.end) \
        if any(it.start <= at <= it.end for it in k.description.root.items) else None
    track, address = track_at(k.description, item, at)
    return k, k.plan_cue_time(address, cue, seconds)


def test_a_cue_whose_time_is_a_number_gets_the_new_time():
    text = "cube(1) rotatey({0 at 0 sec linear 90 at 1 sec linear 180 at 2 sec});"
    k, plan = cue_plan(text, "90", 1, 1.5)
    assert text_applied(text, plan) == text.replace("90 at 1 sec", "90 at 1.5 sec")
    k.apply_plan(plan)
    k.goto_time(1.5)
    assert abs(math.degrees(math.atan2(k.realisation.world[0][0, 2], k.realisation.world[0][0, 0])) - 90) < 1e-6
    assert k.undo() and "90 at 1 sec" in k.to_script()
    k, plan = cue_plan("cube(1) rotatey({0 at frame 0 linear 90 at frame 24});", "90", 1, 1.26)
    assert plan.ops[0].text_edit()[2] == "30"               # a frame cue lands on a frame


def test_a_cue_whose_time_is_an_expression_moves_its_variable():
    text = "var t1 = 1;\nvar t2 = t1 + 0.5;\ncube(1) rotatey({0 at 0 sec linear 90 at t1 sec linear 180 at t2 * 2 sec});"
    k, plan = cue_plan(text, "180", 2, 4.0)                 # (t1 + 0.5) * 2 = 4: t1 = 1.5
    assert text_applied(text, plan).startswith("var t1 = 1.5;\nvar t2 = t1 + 0.5;")
    assert "`t1` = 1.5" in plan.message
    k.apply_plan(plan)
    k2 = charli.loads(text_applied(text, plan))
    assert k2.to_script() == k.to_script()


def test_a_cue_that_cannot_move_there_is_refused():
    text = "cube(1) rotatey({0 at 0 sec linear 90 at 1 sec linear 180 at 2 sec});"
    with pytest.raises(CharliError, match="out of order"):
        cue_plan(text, "90", 1, 2.5)
    text = "def m(t) cube(1) rotatey({0 at 0 sec linear 90 at t sec}); end; m(1);"
    k = charli.loads(text)
    item = k.description.root.definitions[0].items[0]
    track, address = track_at(k.description, item, text.index("90"))
    with pytest.raises(CharliError, match="reads no variable"):
        k.plan_cue_time(address, 1, 2.0)
    text = "var t = 1;\ncube(1) rotatey({0 at 0 sec linear 90 at t sec});\nt = 2;"
    with pytest.raises(CharliError, match="reads no variable"):   # an assigned variable is not its initialiser
        cue_plan(text, "90", 1, 2.0)


def test_addresses_reach_cues_in_initialisers_and_bounds():
    text = "var spin = {0 at 0 sec linear 90 at 1 sec};\nfor i = 1 to {1 at 0 sec linear 3 at 2 sec} cube(1) rotatey(spin); end;"
    k = charli.loads(text)
    track, address = track_at(k.description, None, text.index("90"))
    assert isinstance(address, Address) and address.field == "init"
    plan = k.plan_cue_time(address, 1, 0.5)
    assert "90 at 0.5 sec" in text_applied(text, plan)
    loop = k.description.root.items[0]
    track, address = track_at(k.description, loop, text.index("3 at 2"))
    assert address.field == "last"
