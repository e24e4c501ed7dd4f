"""The shipped controllers driving their example scripts: what each must make the scene do."""

from __future__ import annotations

from pathlib import Path

import numpy as np

import charli

EXAMPLES = Path(__file__).parents[2] / "examples" / "motion"


def load(name: str):
    return charli.load(EXAMPLES / f"{name}.charli")


def test_sparks_are_born_fall_and_stay_above_the_floor():
    k = load("sparks")
    k.goto_frame(36)
    cap = k.captured("sparks")
    alive = np.array(cap[36]["alive"], dtype=bool)
    y = np.array(cap[36]["y"])
    assert 50 < alive.sum() <= 300
    assert y[alive].min() >= -1e-9          # the floor at y = 0 bounces them
    assert cap[36]["r"][int(np.flatnonzero(alive)[0])] <= 1.0
    # each drawn spark is where the capture says
    r = k.realisation
    drawn = [m[:3, 3] for rec, m, _ in r.primitives() if rec.name == "sphere"]
    assert len(drawn) == alive.sum()
    assert np.allclose(drawn[0], [cap[36][c][int(np.flatnonzero(alive)[0])] for c in "xyz"])
    # and a fresh kernel makes the same sparks: the stochastic sampling is seeded
    again = load("sparks")
    again.goto_frame(36)
    assert again.captured("sparks")[36] == cap[36]


def test_the_whip_is_held_by_the_hand():
    k = load("whip")
    for n in (0, 12, 30, 48):
        k.goto_frame(n)
        grip = k.realisation.instance_frame("hand/grip")[0][:3, 3]
        cap = k.captured("whip")[n]
        assert np.allclose([cap["x"][0], cap["y"][0], cap["z"][0]], grip, atol=1e-9)
        links = np.diff(np.column_stack([cap["x"], cap["y"], cap["z"]]), axis=0)
        lengths = np.linalg.norm(links, axis=1)
        assert 0.8 * 2.4 / 15 < lengths.min() and lengths.max() < 1.3 * 2.4 / 15  # springs, not rubber
    # the hand's motion is passed down the chain: its far end moves
    tip = [(k.captured("whip")[n]["x"][-1], k.captured("whip")[n]["y"][-1]) for n in (0, 48)]
    assert np.hypot(tip[1][0] - tip[0][0], tip[1][1] - tip[0][1]) > 0.3


def test_the_arm_reaches_the_ball_within_its_limits():
    k = load("reach")
    reached = 0
    for n in range(0, 97, 8):
        k.goto_frame(n)
        cap = k.captured("arm")[n]
        a = cap["angle"]
        assert all(-5 - 1e-9 <= x <= 160 + 1e-9 for x in a[1:])
        ball = k.realisation.instance_frame("ball")[0][:3, 3]
        # the tip of the last bone, from the realisation: its frame's origin plus 0.6 along its +X
        tips = [m @ np.array([0.5, 0, 0, 1]) for rec, m, _ in k.realisation.primitives()
                if rec.name == "cube" and abs(m[:3, 0].dot(m[:3, 0]) - 0.36) < 1e-9]
        if cap["error"] < 1e-6:
            reached += 1
            assert np.linalg.norm(tips[0][:3] - ball) < 1e-4
    assert reached >= 5


def test_the_flock_holds_together_and_follows_its_leader():
    k = load("flock")
    for n in (48, 96, 144):
        k.goto_frame(n)
        cap = k.captured("birds")[n]
        x = np.column_stack([cap["x"], cap["y"], cap["z"]])
        leader = k.realisation.instance_frame("leader")[0][:3, 3]
        gaps = np.linalg.norm(x[:, None] - x[None], axis=2) + np.eye(len(x)) * 1e9
        assert gaps.min() > 0.1                                        # separation: nobody collides
        assert np.linalg.norm(x.mean(axis=0) - leader) < 3.0           # the flock keeps near its leader
        assert np.linalg.norm(x - x.mean(axis=0), axis=1).max() < 3.0  # and together
        yaw = np.radians(cap["yaw"][0])
        v = k.controllers["birds"].flock.velocity[0]
        assert abs(np.cos(yaw) * v[0] - np.sin(yaw) * v[2] - np.hypot(v[0], v[2])) < 1e-9  # heading


def test_the_glider_follows_its_path_by_arc_length_turned_along_it():
    k = load("glider")
    previous = None
    for n in range(0, 145, 12):
        k.goto_frame(n)
        cap = k.captured("glider")[n]
        placed = k.realisation.instance_frame("plane")[0]
        pose = k.controllers["glider"].path.matrix(cap["distance"])
        assert np.max(np.abs(placed - pose)) < 1e-9       # the script's rotations rebuild the path's frame
        if previous is not None:  # the distance grows by the speed integrated over the frames between
            assert cap["distance"] > previous
        previous = cap["distance"]
    # at constant speed the arc length is speed * time: hold the speed at 2
    steady = charli.loads((EXAMPLES / "glider.charli").read_text().replace(
        "{1 at 0 sec ease 3 at 3 sec ease 1.5 at 6 sec}", "2"))
    steady.goto_frame(48)
    assert abs(steady.captured("glider")[48]["distance"] - 4.0) < 1e-9
