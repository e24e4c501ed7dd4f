"""Spline paths: through the points, arc length to 1e-6, uniform speed, tangents, frames, matrices, Euler angles."""

from __future__ import annotations

import math

import numpy as np
import pytest

from charli.errors import CharliEvaluationError
from charli.motion.physics.path import PathParameters, PathState, SplinePath

POINTS = [(0, 0, 0), (2, 1, 0), (4, 0, 2), (3, 2, 4), (0, 3, 2)]
PATHS = {
    "open": PathParameters(points=POINTS),
    "closed": PathParameters(points=POINTS, closed=True),
    "uniform": PathParameters(points=POINTS, alpha=0.0),
    "up frame": PathParameters(points=POINTS, closed=True, frame="up"),
}


def rx(a):
    c, s = math.cos(math.radians(a)), math.sin(math.radians(a))
    return np.array([[1, 0, 0], [0, c, -s], [0, s, c]])


def ry(a):
    c, s = math.cos(math.radians(a)), math.sin(math.radians(a))
    return np.array([[c, 0, s], [0, 1, 0], [-s, 0, c]])


def rz(a):
    c, s = math.cos(math.radians(a)), math.sin(math.radians(a))
    return np.array([[c, -s, 0], [s, c, 0], [0, 0, 1]])


def polyline_length(path: SplinePath, t_end: float, n: int = 400_000) -> float:
    """The length up to spline parameter t_end, by a fine polyline (error ~ (κ h)² / 24)."""
    x = path.at_parameter(np.linspace(0.0, t_end, n))
    return float(np.linalg.norm(np.diff(x, axis=0), axis=1).sum())


@pytest.mark.parametrize("bad, needle", [
    (dict(points=[(0, 0, 0)]), "`points` needs at least 2 points"),
    (dict(points=[(0, 0, 0), (1, 0, 0)], closed=True), "`points` needs at least 3 points"),
    (dict(points=[(0, 0), (1, 0)]), "shape (N, 3)"),
    (dict(points=[(0, 0, 0), (0, 0, 0), (1, 0, 0)]), "points 1 and 2 coincide"),
    (dict(points=[(0, 0, 0), (1, 0, 0), (1, 1, 0), (0, 0, 0)], closed=True), "the last point repeats the first"),
    (dict(points=POINTS, alpha=2), "`alpha` must be at most 1"),
    (dict(points=POINTS, frame="frenet"), '`frame` must be one of "rmf", "up"'),
    (dict(points=POINTS, up=(0, 0, 0)), "`up` must not be the zero vector"),
    (dict(points=POINTS, closed="yes"), "`closed` must be true or false"),
])
def test_bad_parameters_are_refused_with_the_name(bad, needle):
    with pytest.raises(CharliEvaluationError) as info:
        PathParameters(**bad)
    assert needle in info.value.message and info.value.message.startswith("path:")


def test_bad_distances_are_refused():
    path = SplinePath(PATHS["open"])
    with pytest.raises(CharliEvaluationError, match="finite"):
        path.position(math.nan)
    with pytest.raises(CharliEvaluationError, match="dt"):
        path.step(0.0)


@pytest.mark.parametrize("name", list(PATHS))
def test_the_path_passes_through_every_control_point_and_ends_where_it_should(name):
    path = SplinePath(PATHS[name])
    assert np.allclose(path.at_parameter(np.arange(len(POINTS))), POINTS, atol=1e-12)
    assert np.allclose(path.position(0.0), POINTS[0], atol=1e-12)
    end = POINTS[0] if PATHS[name].closed else POINTS[-1]
    assert np.allclose(path.position(path.length), end, atol=1e-9)
    assert path.segments == (len(POINTS) if PATHS[name].closed else len(POINTS) - 1)


@pytest.mark.parametrize("name", ["open", "closed", "uniform"])
def test_arc_length_is_accurate_to_1e_6_of_the_length(name):
    path = SplinePath(PATHS[name])
    assert abs(path.length - polyline_length(path, path.segments)) < 1e-6 * path.length
    for fraction in (0.137, 0.5, 0.861):
        s = fraction * path.length
        assert abs(polyline_length(path, path.parameter(s)) - s) < 1e-6 * path.length


@pytest.mark.parametrize("name", ["open", "closed", "uniform"])
def test_equal_steps_of_s_give_equal_chords(name):
    path = SplinePath(PATHS[name])
    step = path.length / 2000
    chords = np.linalg.norm(np.diff(path.position(np.arange(2001) * step), axis=0), axis=1)
    assert np.all(np.abs(chords - step) < 1e-4 * step)
    # against the raw parameter, which is far from uniform on this path
    raw = np.linalg.norm(np.diff(path.at_parameter(np.linspace(0, path.segments, 2001)), axis=0), axis=1)
    assert raw.max() / raw.min() > 1.5


@pytest.mark.parametrize("name", ["open", "closed"])
def test_the_tangent_is_the_unit_derivative_of_position_by_distance(name):
    path = SplinePath(PATHS[name])
    h = 1e-5
    s = np.linspace(0.01, path.length - 0.01, 300)
    derivative = (path.position(s + h) - path.position(s - h)) / (2 * h)
    assert np.allclose(np.linalg.norm(derivative, axis=1), 1.0, atol=1e-6)      # unit speed in s
    assert np.allclose(derivative, path.tangent(s), atol=1e-6)


@pytest.mark.parametrize("name", list(PATHS))
def test_frames_are_right_handed_orthonormal_with_x_forward(name):
    path = SplinePath(PATHS[name])
    s = np.linspace(0, path.length, 500)
    frames = path.frame(s)
    assert np.allclose(np.einsum("nij,nik->njk", frames, frames), np.eye(3), atol=1e-12)
    assert np.allclose(np.linalg.det(frames), 1.0)
    assert np.allclose(frames[:, :, 0], path.tangent(s), atol=1e-12)
    assert np.all(frames[:, 1, 1] > 0)               # this path never turns its Y upside down


def test_the_up_frame_keeps_z_level_and_y_towards_up():
    path = SplinePath(PATHS["up frame"])
    frames = path.frame(np.linspace(0, path.length, 300))
    assert np.allclose(frames[:, 1, 2], 0.0, atol=1e-12)        # Z has no vertical part: the horizon is level
    assert np.all(frames[:, 1, 1] > 0)


@pytest.mark.parametrize("name", ["open", "closed"])
def test_the_rotation_minimising_frame_does_not_twist_about_the_tangent(name):
    path = SplinePath(PATHS[name])
    h = 1e-5
    s = np.linspace(0.01, path.length - 0.01, 300)
    dy = (path.frame(s + h)[:, :, 1] - path.frame(s - h)[:, :, 1]) / (2 * h)
    twist = np.einsum("ni,ni->n", dy, path.frame(s)[:, :, 2])
    if PATHS[name].closed:     # the lap's twist spread evenly: a constant rate
        assert np.allclose(twist, path.lap_twist / path.length, atol=1e-5) and path.lap_twist != 0
    else:
        assert np.abs(twist).max() < 1e-5
    up = SplinePath(PathParameters(points=POINTS, frame="up"))
    dy = (up.frame(s + h)[:, :, 1] - up.frame(s - h)[:, :, 1]) / (2 * h)
    assert np.abs(np.einsum("ni,ni->n", dy, up.frame(s)[:, :, 2])).max() > 0.1      # the up frame does twist


def test_a_closed_path_and_its_frame_join_at_the_seam():
    path = SplinePath(PATHS["closed"])
    assert np.allclose(path.frame(1e-9), path.frame(path.length - 1e-9), atol=1e-7)
    assert np.allclose(path.tangent(path.length + 0.3), path.tangent(0.3))      # distances wrap
    assert np.allclose(path.position(-0.2), path.position(path.length - 0.2))


def test_the_matrix_places_an_object_facing_forward_with_its_top_up():
    path = SplinePath(PATHS["open"])
    m = path.matrix(3.7)
    assert np.allclose(m @ [0, 0, 0, 1], np.append(path.position(3.7), 1.0))
    assert np.allclose(m[:3, :3] @ [1, 0, 0], path.tangent(3.7))
    assert np.allclose(m[:3, :3] @ [0, 1, 0], path.frame(3.7)[:, 1]) and np.allclose(m[3], [0, 0, 0, 1])


def test_euler_angles_rebuild_the_frame_in_the_script_order_and_unwrap():
    path = SplinePath(PATHS["closed"])
    s = np.linspace(0, 2 * path.length, 800)         # two laps
    angles = path.euler(s)
    frames = path.frame(s)
    for (a, b, c), frame in zip(angles[::7], frames[::7]):
        # rotatex(a) rotatey(b) rotatez(c): the matrix is Rz(c) · Ry(b) · Rx(a)
        assert np.allclose(rz(c) @ ry(b) @ rx(a), frame, atol=1e-9)
    assert np.abs(np.diff(angles, axis=0)).max() < 20.0        # no 360° jumps between neighbouring samples
    assert np.allclose(rz(path.euler(1.0)[2]) @ ry(path.euler(1.0)[1]) @ rx(path.euler(1.0)[0]), path.frame(1.0))


def test_a_two_point_path_is_the_straight_segment_at_uniform_speed():
    path = SplinePath(PathParameters(points=[(0, 0, 0), (3, 0, 4)]))
    assert abs(path.length - 5.0) < 1e-12
    assert np.allclose(path.position(np.array([0, 1, 2.5, 5])), [[0, 0, 0], [0.6, 0, 0.8], [1.5, 0, 2], [3, 0, 4]])
    assert np.allclose(path.frame(2.0)[:, 1], [0, 1, 0])      # level: Y is up


def test_a_follower_moves_at_its_speed_wrapping_or_holding_at_the_end():
    closed = SplinePath(PathParameters(points=POINTS, closed=True, speed=2.0, start=1.0))
    for _ in range(24):
        closed.step(1 / 24)
    assert abs(closed.distance - 3.0) < 1e-12 and np.allclose(closed.pose(), closed.matrix(3.0))
    snapshot = closed.state()
    for _ in range(240):
        closed.step(1 / 24)
    assert abs(closed.distance - (3.0 + 20.0) % closed.length) < 1e-9
    closed.set_state(snapshot)
    assert closed.distance == snapshot.distance and isinstance(snapshot, PathState)
    closed.reset()
    assert closed.distance == 1.0
    open_path = SplinePath(PathParameters(points=POINTS, speed=5.0))
    for _ in range(100):
        open_path.step(0.1)
    assert open_path.distance == open_path.length
    open_path.step(0.1, speed=-5.0)
    assert abs(open_path.distance - (open_path.length - 0.5)) < 1e-12
