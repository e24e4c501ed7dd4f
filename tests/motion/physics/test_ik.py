"""Inverse kinematics: the rotatez convention, reaching, limits, unreachable targets, warm starts."""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from charli.errors import CharliEvaluationError
from charli.motion.physics.ik import IKChain, IKParameters, IKState

CHAINS = {
    "planar": IKParameters(lengths=(1.0, 0.7, 0.5, 0.3)),
    "shoulder and elbows": IKParameters(lengths=(1.0, 0.7, 0.5, 0.3), axes=((0, 1, 0), (0, 0, 1), (0, 0, 1), (0, 0, 1))),
    "roll, yaw, pitch": IKParameters(lengths=(1.0, 0.8, 0.5), axes=((1, 0, 0), (0, 1, 0), (0, 0, 1))),
}


def matrix(rotation: np.ndarray | None = None, translation=(0.0, 0.0, 0.0)) -> np.ndarray:
    m = np.eye(4)
    if rotation is not None:
        m[:3, :3] = rotation
    m[:3, 3] = translation
    return m


def end_by_script(params: IKParameters, angles) -> np.ndarray:
    """The end effector as a script would place it: rotate(a0, axis0) translatex(L0) rotate(a1, axis1) ..."""
    ctm = np.eye(4)
    for axis, angle, length in zip(params.axes, angles, params.lengths):
        ctm = ctm @ matrix(Rotation.from_rotvec(np.radians(angle) * np.array(axis) / np.linalg.norm(axis)).as_matrix())
        ctm = ctm @ matrix(translation=(length, 0.0, 0.0))
    return ctm[:3, 3]


@pytest.mark.parametrize("bad, needle", [
    (dict(lengths=()), "`lengths` must be a non-empty list"),
    (dict(lengths=(1, -1)), "`lengths[2]` must be greater than 0"),
    (dict(lengths=(1, 1), axes=((0, 0, 1),)), "one axis for each of the 2 joints"),
    (dict(lengths=(1, 1), axes=((0, 0, 1), (0, 0, 0))), "`axes[2]` must not be the zero vector"),
    (dict(lengths=(1, 1), minimum=(0, 10), maximum=(90, 5)), "joint 2: `minimum` 10 is greater than `maximum` 5"),
    (dict(lengths=(1, 1), minimum=(0, 0), rest=(-5, 0)), "joint 1: the rest angle -5 lies outside"),
    (dict(lengths=(1, 1), maximum=(400, 0)), "`maximum[1]` must be at most 360"),
    (dict(lengths=(1,), tolerance=0), "`tolerance` must be greater than 0"),
])
def test_bad_parameters_are_refused_with_the_name(bad, needle):
    with pytest.raises(CharliEvaluationError) as info:
        IKParameters(**bad)
    assert needle in info.value.message and info.value.message.startswith("ik:")


def test_bad_targets_and_bases_are_refused():
    chain = IKChain(CHAINS["planar"])
    with pytest.raises(CharliEvaluationError, match="`target`"):
        chain.solve((1, math.nan, 0))
    with pytest.raises(CharliEvaluationError, match="4×4"):
        chain.solve((1, 0, 0), base=np.eye(3))
    with pytest.raises(CharliEvaluationError, match="invertible"):
        chain.solve((1, 0, 0), base=np.diag([1.0, 0.0, 1.0, 1.0]))


@pytest.mark.parametrize("name", list(CHAINS))
def test_joint_positions_follow_the_script_convention(name):
    params = CHAINS[name]
    chain = IKChain(params)
    angles = np.array([30.0, 45.0, -60.0, 20.0])[:len(params.lengths)]
    chain.set_state(IKState(angles))
    assert np.allclose(chain.positions()[-1], end_by_script(params, angles), atol=1e-12)
    chain.reset()
    assert np.allclose(chain.positions()[:, 0], np.cumsum((0.0,) + params.lengths))  # straight along +X


def test_a_planar_chain_turns_counter_clockwise_about_z():
    chain = IKChain(IKParameters(lengths=(1.0, 1.0)))
    chain.set_state(IKState(np.array([90.0, 90.0])))
    assert np.allclose(chain.positions(), [[0, 0, 0], [0, 1, 0], [-1, 1, 0]], atol=1e-12)


@pytest.mark.parametrize("name", list(CHAINS))
def test_reachable_targets_are_reached_within_1e_4(name):
    params = CHAINS[name]
    chain = IKChain(params)
    rng = np.random.default_rng(3)
    worst = 0.0
    for _ in range(100):
        chain.set_state(IKState(rng.uniform(-170, 170, len(params.lengths))))
        target = chain.positions()[-1]              # a pose exists: the target is reachable
        chain.reset()
        angles = chain.solve(target)
        worst = max(worst, np.linalg.norm(end_by_script(params, angles) - target))
    assert worst < 1e-4


def test_limits_are_respected_and_the_other_elbow_is_found():
    free = IKChain(IKParameters(lengths=(1.0, 1.0)))
    free.set_state(IKState(np.array([60.0, -90.0])))
    target = free.positions()[-1]                  # reached with the elbow bent clockwise
    limited = IKChain(IKParameters(lengths=(1.0, 1.0), minimum=(-180.0, 0.0), maximum=(180.0, 150.0)))
    limited.set_state(IKState(np.array([10.0, 20.0])))
    angles = limited.solve(target)
    assert 0.0 <= angles[1] <= 150.0 and abs(angles[1] - 90.0) < 1e-3     # the mirror pose, elbow anticlockwise
    assert limited.state().error < 1e-6
    rng = np.random.default_rng(5)
    params = IKParameters(lengths=(1.0, 0.8, 0.6), minimum=(-45.0, -30.0, 0.0), maximum=(45.0, 90.0, 120.0))
    chain = IKChain(params)
    for _ in range(100):
        angles = chain.solve(rng.uniform(-2.5, 2.5, 3) * (1, 1, 0))
        assert np.all(angles >= np.array(params.minimum) - 1e-9) and np.all(angles <= np.array(params.maximum) + 1e-9)


@pytest.mark.parametrize("start", [(0.0, 0.0, 0.0), (40.0, -100.0, 60.0), (-170.0, 120.0, 150.0)])
def test_an_unreachable_target_gets_the_chain_straight_towards_it(start):
    chain = IKChain(IKParameters(lengths=(1.0, 0.8, 0.5)))
    chain.set_state(IKState(np.array(start)))
    angles = chain.solve((3.0, 2.0, 0.0))
    assert abs(angles[0] - math.degrees(math.atan2(2.0, 3.0))) < 1e-3
    assert np.all(np.abs(angles[1:]) < 1e-3)
    assert abs(chain.state().error - (math.hypot(3.0, 2.0) - 2.3)) < 1e-8


def test_a_limited_root_leaves_the_rest_of_the_chain_reaching_towards_the_target():
    chain = IKChain(IKParameters(lengths=(1.0, 1.0), minimum=(-20.0, -180.0), maximum=(20.0, 180.0)))
    angles = chain.solve((0.0, 5.0, 0.0))           # straight up is 90°, beyond the root's limit
    assert abs(angles[0] - 20.0) < 1e-9
    elbow = chain.positions()[1]
    direction = (np.array([0.0, 5.0, 0.0]) - elbow) / np.linalg.norm(np.array([0.0, 5.0, 0.0]) - elbow)
    assert np.allclose(chain.positions()[2] - elbow, direction, atol=1e-5)


def test_a_warm_start_follows_a_moving_target_without_jumps_or_flips():
    chain = IKChain(IKParameters(lengths=(1.0, 0.8, 0.5)))
    chain.set_state(IKState(np.array([20.0, 40.0, 30.0])))
    previous = chain.solve((1.6 * math.cos(math.pi / 4), 1.6 * math.sin(math.pi / 4), 0.0))
    for k in range(1, 361):                        # a circle around the shoulder, one degree a step
        a = math.radians(45.0 + k)
        angles = chain.solve((1.6 * math.cos(a), 1.6 * math.sin(a), 0.0))
        jump = np.abs((angles - previous + 180.0) % 360.0 - 180.0).max()
        assert jump < 3.0 and chain.state().error < 1e-6
        assert np.all(angles[1:] > 0)               # the elbow stays on the side it started on
        previous = angles


def test_a_base_matrix_places_the_chain_in_the_world():
    params = CHAINS["shoulder and elbows"]
    base = matrix(Rotation.from_euler("xyz", [10, 70, -30], degrees=True).as_matrix(), (2.0, -1.0, 0.5))
    chain = IKChain(params)
    chain.set_state(IKState(np.array([30.0, 20.0, 50.0, -40.0])))
    world_target = chain.positions(base)[-1]
    assert np.allclose(world_target, (base @ np.append(end_by_script(params, chain.angles), 1.0))[:3])
    chain.reset()
    chain.solve(world_target, base=base)
    assert np.linalg.norm(chain.positions(base)[-1] - world_target) < 1e-5


def test_state_round_trips_and_reset_returns_to_rest():
    chain = IKChain(IKParameters(lengths=(1.0, 1.0), rest=(10.0, 20.0)))
    assert np.array_equal(chain.angles, [10.0, 20.0])
    chain.solve((0.5, 1.2, 0.0))
    snapshot = chain.state()
    chain.solve((-1.0, 0.3, 0.0))
    chain.set_state(snapshot)
    assert np.array_equal(chain.angles, snapshot.angles) and chain.state().error == snapshot.error
    chain.reset()
    assert np.array_equal(chain.angles, [10.0, 20.0])
    with pytest.raises(CharliEvaluationError, match="shape"):
        chain.set_state(IKState(np.zeros(3)))
