"""Particle systems: emission counts, stochastic ranges, exact flight, bounces, ageing, snapshots."""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.integrate import solve_ivp

from charli.errors import CharliEvaluationError
from charli.motion.physics.particles import ParticleParameters, ParticleState, ParticleSystem

STILL = dict(gravity=(0, 0, 0), inherit=0.0)


def run(system: ParticleSystem, seconds: float, dt: float, where=(0, 0, 0), moving=(0, 0, 0)) -> None:
    for _ in range(round(seconds / dt)):
        system.step(dt, where, moving)


@pytest.mark.parametrize("bad, needle", [
    (dict(capacity=0), "`capacity` must be at least 1"),
    (dict(capacity=2.5), "`capacity` must be an integer"),
    (dict(lifetime=0), "`lifetime` must be greater than 0"),
    (dict(rate=-1), "`rate` must be at least 0"),
    (dict(rate=math.nan), "`rate` must be finite"),
    (dict(speed="fast"), "`speed` must be a number"),
    (dict(cone_angle=200), "`cone_angle` must be at most 180"),
    (dict(axis=(0, 0, 0)), "`axis` must not be the zero vector"),
    (dict(axis=(0, 1)), "`axis` must be 3 numbers"),
    (dict(colour=(1, 2, 0)), "`colour` must be at most 1"),
    (dict(restitution=1.5), "`restitution` must be at most 1"),
    (dict(ground="floor"), "`ground` must be a number"),
])
def test_bad_parameters_are_refused_with_the_name(bad, needle):
    with pytest.raises(CharliEvaluationError) as info:
        ParticleParameters(**bad)
    assert needle in info.value.message and info.value.message.startswith("particles:")


def test_bad_step_arguments_are_refused():
    system = ParticleSystem()
    for dt in (0, -0.1, math.inf):
        with pytest.raises(CharliEvaluationError, match="dt"):
            system.step(dt)
    with pytest.raises(CharliEvaluationError, match="emitter_position"):
        system.step(0.1, (0, math.nan, 0))


def test_the_same_seed_gives_the_same_particles_and_another_seed_does_not():
    params = ParticleParameters(rate=300, rate_variance=100, speed_variance=0.5, lifetime_variance=0.3, seed=7)
    a, b, c = ParticleSystem(params), ParticleSystem(params), ParticleSystem(ParticleParameters(
        rate=300, rate_variance=100, speed_variance=0.5, lifetime_variance=0.3, seed=8))
    for system in (a, b, c):
        run(system, 1.0, 1 / 24, moving=(1, 0, 0))
    assert np.array_equal(a.position, b.position) and np.array_equal(a.alive, b.alive)
    assert not np.array_equal(a.position, c.position)


def test_emission_owes_fractions_so_the_count_does_not_depend_on_the_step():
    counts = []
    for dt in (1 / 24, 1 / 240, 0.37):
        system = ParticleSystem(ParticleParameters(rate=100, lifetime=10, **STILL))
        run(system, 3.7, dt)
        counts.append(system.state().emitted)
    assert all(abs(c - 370) <= 1 for c in counts), counts


def test_rate_variance_keeps_the_mean_rate():
    system = ParticleSystem(ParticleParameters(capacity=100, rate=200, rate_variance=150, lifetime=0.1, **STILL))
    run(system, 50.0, 1 / 24)
    assert abs(system.state().emitted / 50.0 - 200) < 10      # measured 201.3 for seed 0


def test_lifetimes_and_speeds_lie_within_mean_plus_or_minus_variance():
    params = ParticleParameters(capacity=5000, rate=4000, lifetime=1.0, lifetime_variance=0.25,
                                speed=3.0, speed_variance=1.0, **STILL)
    system = ParticleSystem(params)
    run(system, 0.5, 0.05)
    alive = system.alive
    life, speed = system.lifetime[alive], np.linalg.norm(system.velocity[alive], axis=1)
    assert life.min() >= 0.75 and life.max() <= 1.25 and abs(life.mean() - 1.0) < 0.02
    assert speed.min() >= 2.0 - 1e-12 and speed.max() <= 4.0 + 1e-12 and abs(speed.mean() - 3.0) < 0.05
    assert life.std() > 0.1 and speed.std() > 0.4              # uniform: std = variance / sqrt(3)


def test_particles_die_at_their_lifetime_and_the_pool_holds_rate_times_lifetime():
    system = ParticleSystem(ParticleParameters(rate=240, lifetime=0.5, **STILL))
    run(system, 2.0, 1 / 24)
    assert np.all(system.age[system.alive] < 0.5)
    assert abs(system.count - 120) <= 1


@pytest.mark.parametrize("cone", [0.0, 10.0, 45.0, 120.0])
def test_directions_fill_the_cone_around_the_axis(cone):
    axis = np.array([1.0, 2.0, -0.5])
    system = ParticleSystem(ParticleParameters(capacity=4000, rate=40000, axis=tuple(axis), cone_angle=cone,
                                               **STILL))
    system.step(0.1)
    v = system.velocity[system.alive]
    cos = v @ (axis / np.linalg.norm(axis)) / np.linalg.norm(v, axis=1)
    angles = np.degrees(np.arccos(np.clip(cos, -1, 1)))
    assert angles.max() <= cone + 1e-6
    if cone > 0:
        assert angles.max() > 0.95 * cone
        # uniform over the cap: half the particles lie within the cap of half the area
        median = math.degrees(math.acos((1 + math.cos(math.radians(cone))) / 2))
        assert abs(np.median(angles) - median) < 0.05 * cone


def test_flight_is_exact_under_gravity_whatever_the_step():
    params = ParticleParameters(capacity=1, rate=0, lifetime=100, cone_angle=0, axis=(1, 1, 0), speed=math.sqrt(2))
    finals = []
    for dt in (1 / 24, 1 / 7):
        system = ParticleSystem(params)
        system.burst(1, (0, 5, 0))
        run(system, 2.0, dt)
        finals.append(system.position[0].copy())
    expected = np.array([0, 5, 0]) + np.array([1, 1, 0]) * 2.0 + 0.5 * np.array([0, -9.81, 0]) * 4.0
    for final in finals:
        assert np.allclose(final, expected, atol=1e-12)


def test_drag_gives_the_exponential_approach_to_terminal_velocity():
    k, g = 0.8, np.array([0.0, -9.81, 0.0])
    params = ParticleParameters(capacity=1, rate=0, lifetime=100, cone_angle=0, axis=(1, 0, 0), speed=4.0, drag=k)
    system = ParticleSystem(params)
    system.burst(1)
    run(system, 3.0, 0.1)
    v0 = np.array([4.0, 0.0, 0.0])
    # closed form of dv/dt = g - k v, integrated independently of the module's formula
    t = 3.0
    v = g / k + (v0 - g / k) * math.exp(-k * t)
    x = g / k * t + (v0 - g / k) * (1 - math.exp(-k * t)) / k
    assert np.allclose(system.velocity[0], v, atol=1e-12) and np.allclose(system.position[0], x, atol=1e-12)
    # and against a numerical integration, so the closed form itself is checked
    numeric = solve_ivp(lambda _, y: np.concatenate([y[3:], g - k * y[3:]]), (0.0, t), np.concatenate([np.zeros(3), v0]),
                        rtol=1e-11, atol=1e-12)
    assert np.allclose(system.position[0], numeric.y[:3, -1], atol=1e-8)
    assert np.allclose(system.velocity[0], numeric.y[3:, -1], atol=1e-8)


def test_a_ball_bounces_on_the_ground_losing_energy_by_restitution_squared():
    params = ParticleParameters(capacity=1, rate=0, lifetime=100, speed=0.0, ground=0.0, restitution=0.5)
    system = ParticleSystem(params)
    system.burst(1, (0, 2, 0))
    heights = []
    for _ in range(int(3.0 / 0.001)):
        system.step(0.001)
        heights.append(system.position[0, 1])
    heights = np.array(heights)
    assert heights.min() >= 0.0
    # the peaks after the first and second bounces: 2 · e² and 2 · e⁴
    peaks = [h for i, h in enumerate(heights[1:-1], 1) if heights[i - 1] < h >= heights[i + 1]]
    assert abs(peaks[0] - 0.5) < 0.01 and abs(peaks[1] - 0.125) < 0.01


def test_colour_opacity_and_size_change_with_age_and_faded_particles_die():
    params = dict(capacity=10, rate=0, lifetime=10, colour=(1.0, 0.8, 0.2), colour_rate=(0, -0.5, 0.4),
                  size=0.1, size_rate=0.05, **STILL)
    system = ParticleSystem(ParticleParameters(opacity_rate=-0.8, **params))
    system.burst(3)
    run(system, 1.0, 0.125)
    assert np.allclose(system.colour[:3], [1.0, 0.3, 0.6]) and np.allclose(system.opacity[:3], 0.2)
    assert np.allclose(system.size[:3], 0.15) and system.count == 3
    run(system, 0.25, 0.125)
    assert system.count == 0                                      # faded out at 1.25 s, before the lifetime
    lasting = ParticleSystem(ParticleParameters(**params))
    lasting.burst(3)
    run(lasting, 2.5, 0.125)
    assert np.allclose(lasting.colour[:3], [1.0, 0.0, 1.0]) and lasting.count == 3     # clipped to [0, 1]


def test_a_full_pool_drops_births_and_recycles_slots_of_the_dead():
    system = ParticleSystem(ParticleParameters(capacity=50, rate=100, lifetime=1.0, **STILL))
    run(system, 1.0, 0.1)
    assert system.count == 50 and system.state().dropped > 0
    run(system, 3.0, 0.1)
    assert system.count <= 50 and system.state().emitted > 100 and np.all(system.age[system.alive] < 1.0)


def test_births_inside_a_step_trail_a_moving_emitter():
    system = ParticleSystem(ParticleParameters(rate=1000, speed=0, lifetime=10, **STILL))
    system.step(0.1, (1.0, 0, 0), (10.0, 0, 0))          # the emitter went from x = 0 to x = 1 in this step
    x = system.position[system.alive]
    assert np.allclose(x[:, 1:], 0) and x[:, 0].min() >= 0 and x[:, 0].max() <= 1.0
    assert x[:, 0].std() > 0.25                          # spread along the way, not clumped at the end
    assert np.allclose(system.age[system.alive], (1.0 - x[:, 0]) / 10.0)


def test_a_snapshot_restores_everything_including_the_random_generator():
    params = ParticleParameters(rate=500, rate_variance=200, speed_variance=1, lifetime_variance=0.4, ground=0.0)
    system = ParticleSystem(params)
    run(system, 0.5, 1 / 24, where=(0, 1, 0))
    snapshot = system.state()
    run(system, 0.5, 1 / 24, where=(0, 1, 0))
    after = system.state()
    system.set_state(snapshot)
    run(system, 0.5, 1 / 24, where=(0, 1, 0))
    again = system.state()
    assert np.array_equal(after.position, again.position) and again.emitted == after.emitted
    assert np.array_equal(snapshot.position, system.state().position) is False
    system.reset()
    assert system.count == 0 and system.time == 0.0
    with pytest.raises(CharliEvaluationError, match="shape"):
        ParticleSystem(ParticleParameters(capacity=10)).set_state(snapshot)
    with pytest.raises(CharliEvaluationError, match="ParticleState"):
        system.set_state({"position": None})
    assert isinstance(snapshot, ParticleState)


def test_a_pool_of_a_thousand_particles_stays_nearly_full():
    """The workload bench/physics.py times: emission at the pool's rate keeps it nearly full."""
    system = ParticleSystem(ParticleParameters(capacity=1000, rate=1000, lifetime=1.5, lifetime_variance=0.5,
                                               speed=5, speed_variance=2, drag=0.1, ground=0.0,
                                               colour_rate=(0, -0.5, -0.5), opacity_rate=-0.2))
    run(system, 2.0, 1 / 24, where=(0, 1, 0))
    assert system.count > 900
    for _ in range(24):
        system.step(1 / 24, (0, 1, 0), (1, 0, 0))
        assert 900 < system.count <= 1000
