"""Flocking: separation, alignment and cohesion each do their part; limits, priorities, searches, snapshots."""

from __future__ import annotations

import numpy as np
import pytest
from scipy.spatial.distance import pdist

from charli.errors import CharliEvaluationError
from charli.motion.physics.flocking import DENSE_UP_TO, Flock, FlockParameters, FlockState

DT = 1 / 24


def run(flock: Flock, seconds: float) -> None:
    for _ in range(round(seconds / DT)):
        flock.step(DT)


def order(velocity: np.ndarray) -> float:
    """1 when every boid heads the same way, near 0 for random headings."""
    unit = velocity / np.linalg.norm(velocity, axis=1, keepdims=True)
    return float(np.linalg.norm(unit.mean(axis=0)))


def spread(position: np.ndarray) -> float:
    return float(np.sqrt(((position - position.mean(axis=0)) ** 2).sum(axis=1).mean()))


@pytest.mark.parametrize("bad, needle", [
    (dict(count=0), "`count` must be at least 1"),
    (dict(radius=0), "`radius` must be greater than 0"),
    (dict(separation_distance=3.0, radius=2.0), "must not exceed the neighbourhood `radius`"),
    (dict(min_speed=3.0, max_speed=2.0), "`min_speed` 3 is greater than `max_speed` 2"),
    (dict(cohesion=-1), "`cohesion` must be at least 0"),
    (dict(neighbours="octree"), '`neighbours` must be one of "auto", "dense", "kdtree"'),
    (dict(bounds=((0, 0, 0), (1, 0, 1))), "must be below the high corner"),
    (dict(goal=(1, 2)), "`goal` must be 3 numbers"),
])
def test_bad_parameters_are_refused_with_the_name(bad, needle):
    with pytest.raises(CharliEvaluationError) as info:
        FlockParameters(**bad)
    assert needle in info.value.message and info.value.message.startswith("flocking:")


def test_separation_keeps_a_minimum_distance_from_a_tight_start():
    closest = {}
    for weight in (1.5, 0.0):
        flock = Flock(FlockParameters(count=30, spread=0.2, separation=weight, separation_distance=0.8))
        run(flock, 1.0)
        nearest = []
        for _ in range(9 * 24):
            flock.step(DT)
            nearest.append(pdist(flock.position).min())
        closest[weight] = min(nearest)
    print(f"flocking: closest pair over 1–10 s {closest[1.5]:.3f} with separation, {closest[0.0]:.3f} without")
    assert closest[1.5] > 0.5 * 0.8            # measured 0.53
    assert closest[0.0] < 0.1                  # without the rule they stay bunched


def test_alignment_converges_the_velocities():
    aligned = Flock(FlockParameters(count=40, spread=3, radius=10, separation=0, cohesion=0, min_speed=1.0))
    free = Flock(FlockParameters(count=40, spread=3, radius=10, separation=0, cohesion=0, alignment=0,
                                 min_speed=1.0))
    assert order(aligned.velocity) < 0.2
    run(aligned, 5.0)
    run(free, 5.0)
    assert order(aligned.velocity) > 0.99      # measured 0.993
    assert order(free.velocity) < 0.2


def test_cohesion_shrinks_the_spread():
    together = Flock(FlockParameters(count=40, spread=3, radius=10, separation=0, cohesion=1.0))
    apart = Flock(FlockParameters(count=40, spread=3, radius=10, separation=0, cohesion=0.0))
    start = spread(together.position)
    run(together, 6.0)
    run(apart, 6.0)
    assert spread(together.position) < 0.1 * start    # measured 0.04 / 2.25
    assert spread(apart.position) > start


def test_speeds_and_accelerations_stay_within_their_limits():
    p = FlockParameters(count=60, spread=1.0, max_speed=1.5, min_speed=0.5, max_force=2.0, goal=(5, 0, 0),
                        goal_weight=1.0)
    flock = Flock(p)
    for _ in range(96):
        assert np.linalg.norm(flock.acceleration(np.array(p.goal)), axis=1).max() <= 2.0 + 1e-9
        flock.step(DT)
        speed = np.linalg.norm(flock.velocity, axis=1)
        assert speed.max() <= 1.5 + 1e-12 and speed.min() >= 0.5 - 1e-12


def test_collision_avoidance_has_the_first_claim_on_the_acceleration_budget():
    flock = Flock(FlockParameters(count=2, max_force=1.0, separation=1.0, cohesion=50.0, alignment=0))
    flock.set_state(FlockState(np.array([[0.0, 0, 0], [0.1, 0, 0]]), np.zeros((2, 3))))
    a = flock.acceleration()
    # separation asks for 100 and cohesion for 2.5, pulling the other way: the budget all goes to separation
    assert np.allclose(a, [[-1.0, 0, 0], [1.0, 0, 0]])
    flock.set_state(FlockState(np.array([[0.0, 0, 0], [1.5, 0, 0]]), np.zeros((2, 3))))
    a = flock.acceleration()      # no separation at 1.5: cohesion (50 · 0.75) is cut to the budget
    assert np.allclose(a, [[1.0, 0, 0], [-1.0, 0, 0]])


def test_the_dense_and_the_tree_search_give_the_same_accelerations():
    for count in (10, 150, 600):
        extent = 2 * (count / 10) ** (1 / 3)
        dense = Flock(FlockParameters(count=count, spread=extent, neighbours="dense", bounds=((-3, -3, -3), (3, 3, 3))))
        tree = Flock(FlockParameters(count=count, spread=extent, neighbours="kdtree", bounds=((-3, -3, -3), (3, 3, 3))))
        for _ in range(5):
            assert np.allclose(dense.acceleration(), tree.acceleration(), rtol=0, atol=1e-9)
            dense.step(DT)
            tree.step(DT)


def test_the_search_is_chosen_by_size():
    """`auto` searches densely up to DENSE_UP_TO boids and by KD-tree beyond (bench/physics.py times both)."""
    assert Flock(FlockParameters(count=DENSE_UP_TO)).search == "dense"
    assert Flock(FlockParameters(count=DENSE_UP_TO + 1)).search == "kdtree"
    assert Flock(FlockParameters(count=10, neighbours="kdtree")).search == "kdtree"
    assert Flock(FlockParameters(count=DENSE_UP_TO + 1, neighbours="dense")).search == "dense"


def test_a_goal_draws_the_flock_and_bounds_hold_it():
    for given in (None, (-20.0, 0.0, 0.0)):         # a goal given to step replaces the parameters' one
        flock = Flock(FlockParameters(count=30, goal=(20.0, 0.0, 0.0), goal_weight=1.0))
        goal = np.array(given if given is not None else (20.0, 0.0, 0.0))
        centres = []
        for frame in range(30 * 24):
            flock.step(DT, goal=given)
            if frame >= 15 * 24:
                centres.append(flock.position.mean(axis=0))
        # a constant pull overshoots and swings back: the flock circles about the goal
        away = np.linalg.norm(np.array(centres) - goal, axis=1)
        assert away.max() < 4.5 and np.linalg.norm(np.mean(centres, axis=0) - goal) < 1.0
    box = Flock(FlockParameters(count=40, speed=2.0, max_speed=2.0, min_speed=1.0, bounds=((-4, -4, -4), (4, 4, 4)),
                                bounds_weight=4.0))
    outside = 0.0
    for _ in range(30 * 24):
        box.step(DT)
        outside = max(outside, float(np.abs(box.position).max()) - 4.0)
    # a spring wall: a boid entering at max_speed goes at most max_speed / sqrt(bounds_weight) = 1 beyond it
    assert 0.0 < outside < 1.05


def test_a_snapshot_replays_exactly_and_reset_restarts_the_same_flock():
    flock = Flock(FlockParameters(count=25))
    first = flock.state()
    run(flock, 1.0)
    snapshot = flock.state()
    run(flock, 1.0)
    later = flock.state()
    flock.set_state(snapshot)
    run(flock, 1.0)
    assert np.array_equal(flock.position, later.position) and flock.time == later.time
    flock.reset()
    assert np.array_equal(flock.position, first.position)
    with pytest.raises(CharliEvaluationError, match="shape"):
        flock.set_state(FlockState(np.zeros((3, 3)), np.zeros((3, 3))))
    with pytest.raises(CharliEvaluationError, match="finite"):
        flock.set_state(FlockState(np.full((25, 3), np.nan), np.zeros((25, 3))))
