"""Picking: a ray in world space, the primitives it hits out, nearest first, with their instance paths and
the statements that made them; `parent_in_pick` climbs to the instance; world triangles cached by change."""

import math
from pathlib import Path

import numpy as np
import pytest

import charli
from charli.errors import CharliError
from charli.kernel.picking import Picker, _ray_triangles

BODY = (Path(__file__).resolve().parents[2] / "examples" / "thesis" / "body.charli").read_text()


def test_the_nearest_hit_comes_first_with_point_distance_and_statement():
    k = charli.loads("cube(2) translatez(-5);\ncube(1);\nsphere(1) translatex(10);\n")
    far, near, _ = k.node().items
    picks = k.pick((0, 0, 10), (0, 0, -1))
    assert [p.item for p in picks] == [near, far]
    assert picks[0].point == pytest.approx((0, 0, 0.5)) and picks[0].distance == pytest.approx(9.5)
    assert picks[1].point == pytest.approx((0, 0, -4)) and picks[1].distance == pytest.approx(14)
    assert picks[0].node is k.node() and picks[0].record.name == "cube" and picks[0].path == ""
    assert k.pick((0, 5, 10), (0, 0, -1)) == []
    # the direction need not be normalised; the distance is along the ray in world units
    assert k.pick((0, 0, 10), (0, 0, -7))[0].distance == pytest.approx(9.5)
    # a ray starting inside a cube hits its far face
    assert k.pick((0, 0, 0), (1, 0, 0))[0].point == pytest.approx((0.5, 0, 0))


def test_paths_items_and_parent_in_pick_on_the_body():
    k = charli.loads(BODY)
    paths = k.realisation.instance_paths()
    picks = k.pick((-0.65, 0.75, 5), (0, 0, -1))  # the left hand (lower_arm's second cube)
    hand = picks[0]
    assert hand.path == "body/upper_body/arm/lower_arm" and hand.path == paths[hand.index]
    assert hand.item is k.node("body/upper_body/arm/lower_arm").items[1]
    assert hand.node is k.node("body/upper_body/arm/lower_arm")
    assert hand.distance == pytest.approx(4.95)
    arm = k.pick((-0.65, 0.75, 5), (0, 0, -1), parent_in_pick=True)[0]
    assert arm.path == "body/upper_body/arm" and arm.node is k.node("body/upper_body/arm")
    assert arm.item is k.node("body/upper_body/arm").items[1]  # the reference `lower_arm;`
    up = arm.parent()
    assert up.path == "body/upper_body" and up.item is k.node("body/upper_body").items[2]  # `arm translate(-0.65...`
    right = k.pick((0.65, 0.75, 5), (0, 0, -1), parent_in_pick=2)[0]
    assert right.item is k.node("body/upper_body").items[3] and right.path == "body/upper_body"
    assert k.pick((0.65, 0.75, 5), (0, 0, -1))[0].path == "body/upper_body/arm#2/lower_arm"
    top = hand
    for _ in range(6):
        top = top.parent()
    assert top.path == "" and top.item is k.node().items[0] and top.node is k.node()


def test_parent_in_pick_gives_one_result_per_instance():
    k = charli.loads("def pair\n    cube(1);\n    cube(1) translatez(-2);\nend;\npair;\npair translatez(-10);\n")
    assert len(k.pick((0, 0, 5), (0, 0, -1))) == 4
    instances = k.pick((0, 0, 5), (0, 0, -1), parent_in_pick=1)
    assert [p.item for p in instances] == k.node().items
    assert [p.distance for p in instances] == pytest.approx([4.5, 14.5])


def test_lines_are_picked_within_a_tolerance():
    k = charli.loads("line(<-1, 0, 0>, <1, 0, 0>);\npolyline(<0, 2, 0>, <1, 2, 0>, <1, 3, 0>);\n")
    assert k.pick((0.3, 0.01, 5), (0, 0, -1)) == []
    p = k.pick((0.3, 0.01, 5), (0, 0, -1), tolerance=0.02)
    assert len(p) == 1 and p[0].record.name == "line" and p[0].point == pytest.approx((0.3, 0, 0))
    assert p[0].distance == pytest.approx(5)
    q = k.pick((1.005, 2.5, 5), (0, 0, -1), tolerance=0.01)
    assert [x.record.name for x in q] == ["polyline"]


def test_picks_follow_the_animation_and_rebuild_only_what_moved():
    field = "".join(f"cube(1) translate({i * 2}, 0, 0);\n" for i in range(50))
    k = charli.loads(field + "sphere(0.5) translatey({ -5 at 0 sec linear 5 at 1 sec });\n")
    k.goto_frame(0)
    assert k.pick((0, 0, 5), (0, 0, -1))[0].record.name == "cube"
    assert k.picker.stats["primitives_rebuilt"] == 51
    k.goto_frame(12)  # the sphere has come up to the origin, in front of the first cube
    assert [p.record.name for p in k.pick((0, 0, 5), (0, 0, -1))] == ["sphere", "cube"]
    assert k.picker.stats["primitives_rebuilt"] == 1
    k.pick((0, 0, 5), (0, 0, -1))
    assert k.picker.stats["primitives_rebuilt"] == 0
    item = k.insert_item("", 0, "cone(1, 3) translatez(2)")  # a structural change: a rebuilt realisation
    k.refresh()
    assert k.pick((0, 0.2, 5), (0, 0, -1))[0].item is item
    assert k.picker.stats["primitives_rebuilt"] == 1


def test_a_kept_picker_agrees_with_a_fresh_one_over_frames_and_edits():
    text = ("def arm(a)\n    cube(1) scale(0.3, 1, 0.3) translatey(-0.5);\n    sphere(0.3) translatey(-1);\n"
            "end;\nfor i = 0 to 3\n    arm(i) rotatez({ 0 at 0 sec ease 90 at 2 sec } * i) translatex(i);\nend;\n")
    k = charli.loads(text)
    rng = np.random.default_rng(1)
    rebuilt = []
    for step in range(16):
        if step in (5, 11):  # one update since the last pick, a rebuilt one: the picker maps what it kept
            k.insert_item("arm", -1, "cube(0.2) translatey(-1.4)")
            k.refresh()
        elif step == 8:
            k.undo()
            k.refresh()
        else:
            k.goto_frame(int(rng.integers(0, 48)))
        for ray in range(4):
            o = rng.uniform(-1, 4, size=3) + (0, 0, 6)
            d = rng.uniform(-0.5, 0.5, size=3) + (0, 0, -1) if ray else np.array([0.0, 0.0, -1.0])
            got = k.picker.hits(k.realisation, o, d)
            want = Picker().hits(k.realisation, o, d)
            assert [(i, round(t, 9)) for i, t, _ in got] == [(i, round(t, 9)) for i, t, _ in want]
            # and what every triangle, tested without the bounding boxes, says
            tris, owners = k.picker._stack()[:2]
            t, idx = _ray_triangles(o, d / np.linalg.norm(d), tris)
            assert sorted({int(i) for i in owners[idx]}) == sorted(i for i, _, _ in got)
            rebuilt.append(k.picker.stats["primitives_rebuilt"])
    first = rebuilt[::4]
    assert first[5] == first[11] == 4  # after an insertion: the four new cubes, the others kept
    assert first[8] == 0  # after undoing it: the cubes taken out, nothing to rebuild


def test_a_hit_lies_on_the_ray_and_on_the_surface():
    k = charli.loads("sphere(2) translate(1, 2, 3);\n")
    rng = np.random.default_rng(7)
    for _ in range(20):
        o = rng.uniform(-8, 8, size=3)
        d = np.array([1, 2, 3]) + rng.uniform(-0.3, 0.3, size=3) - o
        (p,) = k.pick(o, d)
        point = np.array(p.point)
        assert np.allclose(point, o + p.distance * d / np.linalg.norm(d))
        assert abs(np.linalg.norm(point - (1, 2, 3)) - 2) < 0.05  # on the tessellated sphere


def test_bad_rays_are_charli_errors():
    k = charli.loads("cube(1);\n")
    for bad in [lambda: k.pick((0, 0, 1), (0, 0, 0)), lambda: k.pick((0, 0), (0, 0, -1)),
                lambda: k.pick((0, 0, math.nan), (0, 0, -1)), lambda: k.pick("here", (0, 0, -1)),
                lambda: k.pick((0, 0, 5), (0, 0, -1), tolerance=-1),
                lambda: k.pick((0, 0, 5), (0, 0, -1), parent_in_pick=-1)]:
        with pytest.raises(CharliError):
            bad()
