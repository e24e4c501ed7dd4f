"""Mass–spring chains: rest layout, static sag, the stability bound, energy conservation and decay, anchors."""

from __future__ import annotations

import math

import numpy as np
import pytest

from charli.errors import CharliEvaluationError
from charli.motion.physics.springs import SAFETY, SpringChain, SpringParameters, SpringState

FRAME = 1 / 24


def run_frames(chain: SpringChain, frames: int, anchor=(0, 0, 0)) -> list[float]:
    """Energies after each frame, stepping frame by frame with the chain's substeps."""
    n = chain.substeps_for(FRAME)
    energies = []
    for _ in range(frames):
        for _ in range(n):
            chain.step(FRAME / n, anchor)
        energies.append(chain.energy())
    return energies


def hanging_energy(chain: SpringChain) -> float:
    """The gravitational energy of the chain hanging straight down from the origin, unstretched."""
    p = chain.params
    return sum(p.mass * 9.81 * -(i * chain.rest) for i in range(p.count))


@pytest.mark.parametrize("bad, needle", [
    (dict(count=1), "`count` must be at least 2"),
    (dict(length=0), "`length` must be greater than 0"),
    (dict(mass=-1), "`mass` must be greater than 0"),
    (dict(stiffness=math.inf), "`stiffness` must be finite"),
    (dict(damping=-0.1), "`damping` must be at least 0"),
    (dict(direction=(0, 0, 0)), "`direction` must not be the zero vector"),
    (dict(gravity="down"), "`gravity` must be 3 numbers"),
])
def test_bad_parameters_are_refused_with_the_name(bad, needle):
    with pytest.raises(CharliEvaluationError) as info:
        SpringParameters(**bad)
    assert needle in info.value.message and info.value.message.startswith("springs:")


def test_reset_lays_the_chain_straight_from_the_anchor():
    chain = SpringChain(SpringParameters(count=5, length=2.0, direction=(0, 0, 3), anchor=(1, 2, 3)))
    assert np.allclose(chain.position, [[1, 2, 3 + 0.5 * i] for i in range(5)])
    assert not chain.velocity.any() and chain.rest == 0.5


def test_the_chain_comes_to_rest_hanging_with_each_spring_stretched_by_the_weight_below():
    p = SpringParameters(count=6, length=1.0, mass=0.1, stiffness=50.0, damping=1.0, direction=(0, -1, 0))
    chain = SpringChain(p)
    run_frames(chain, 24 * 20)
    spans = np.linalg.norm(np.diff(chain.position, axis=0), axis=1)
    below = np.arange(p.count - 1, 0, -1)                    # masses hanging from each spring
    assert np.allclose(spans, chain.rest + below * p.mass * 9.81 / p.stiffness, atol=1e-5)
    assert np.allclose(chain.position[:, [0, 2]], 0) and np.abs(chain.velocity).max() < 1e-3


def test_max_stable_dt_is_the_bound_of_the_fastest_mode_and_nearly_tight():
    p = SpringParameters(count=20, gravity=(0, 0, 0))
    chain = SpringChain(p)
    # the chain's true fastest axial mode, from the eigenvalues of its stiffness matrix (pinned at mass 0)
    n = p.count - 1
    stiffness = np.diag(np.full(n, 2.0)) - np.diag(np.ones(n - 1), 1) - np.diag(np.ones(n - 1), -1)
    stiffness[-1, -1] = 1.0                                  # the free end has one spring
    omega = math.sqrt(np.linalg.eigvalsh(stiffness * p.stiffness / p.mass).max())
    assert chain.max_stable_dt() <= 2 / omega <= 1.01 * chain.max_stable_dt()


def step_matrix(chain: SpringChain, dt: float) -> np.ndarray:
    """The linearised map of one step on the free masses' (position, velocity, acceleration), by differences."""
    base = chain.state()
    free = slice(1, None)

    def flat(state: SpringState) -> np.ndarray:
        return np.concatenate([state.position[free].ravel(), state.velocity[free].ravel(),
                               state.acceleration[free].ravel()])

    chain.step(dt, base.position[0])
    origin = flat(chain.state())
    x0 = flat(base)
    columns = []
    size = x0.size // 3
    for i in range(x0.size):
        chain.set_state(base)
        s = chain.state()
        parts = [s.position, s.velocity, s.acceleration]
        eps = 1e-7
        parts[i // size][free].reshape(-1)[i % size] += eps      # each coordinate on its own
        chain.set_state(s)
        chain.step(dt, base.position[0])
        columns.append((flat(chain.state()) - origin) / eps)
    chain.set_state(base)
    return np.array(columns).T


@pytest.mark.parametrize("extra", [dict(), dict(damping=0.5), dict(bending=80.0, damping=0.2, drag=1.0)])
def test_a_step_of_max_stable_dt_does_not_amplify_any_mode(extra):
    chain = SpringChain(SpringParameters(count=7, gravity=(0, 0, 0), **extra))
    radius = np.abs(np.linalg.eigvals(step_matrix(chain, chain.max_stable_dt()))).max()
    assert radius <= 1 + 1e-5


def test_with_dashpots_the_bound_is_tight_a_slightly_longer_step_amplifies():
    class Unguarded(SpringChain):
        def max_stable_dt(self) -> float:
            return math.inf

    chain = Unguarded(SpringParameters(count=7, gravity=(0, 0, 0), damping=0.5))
    bound = SpringChain.max_stable_dt(chain)
    assert np.abs(np.linalg.eigvals(step_matrix(chain, 1.05 * bound))).max() > 1.05


def test_a_step_longer_than_the_bound_is_refused_and_substeps_fit_inside_it():
    chain = SpringChain(SpringParameters(stiffness=5000))
    bound = chain.max_stable_dt()
    with pytest.raises(CharliEvaluationError, match="substeps_for"):
        chain.step(1.01 * bound, (0, 0, 0))
    n = chain.substeps_for(FRAME)
    assert FRAME / n <= SAFETY * bound < FRAME / (n - 1)
    assert chain.substeps_for(1e-6) == 1


def test_without_damping_and_with_a_still_anchor_the_energy_is_conserved_over_ten_seconds():
    for extra in (dict(), dict(bending=40.0), dict(count=40, stiffness=2000.0)):
        chain = SpringChain(SpringParameters(**extra))
        start = chain.energy()
        energies, lowest = [], 0.0
        for _ in range(240):
            energies += run_frames(chain, 1)
            lowest = min(lowest, chain.position[:, 1].min())
        energies = np.array(energies)
        released = start - hanging_energy(chain)
        drift = np.abs(energies - start).max() / released
        print(f"springs {extra}: largest energy excursion over 10 s {100 * drift:.3f} % of the energy released")
        assert drift < 0.005                                 # measured 0.17 %, 0.14 % and 0.11 %
        assert lowest < -0.9 * chain.params.length          # it did fall and swing


def test_with_damping_the_energy_decays():
    chain = SpringChain(SpringParameters(damping=0.05, drag=0.4))
    start = chain.energy()
    energies = np.array(run_frames(chain, 240))
    floor = hanging_energy(chain)
    assert np.all(np.diff(energies) <= 1e-9 * abs(start))   # never gains energy from one frame to the next
    assert energies[-1] - floor < 0.01 * (start - floor)


def test_the_anchor_carries_the_chain():
    chain = SpringChain(SpringParameters(direction=(0, -1, 0), damping=0.05, drag=1.0))
    hanging = chain.position.copy()
    n = chain.advance(FRAME, (0.0, 0.0, 0.0))
    assert n == chain.substeps_for(FRAME)
    for frame in range(1, 24 * 20):
        hand = (0.0, 0.0, min(frame * FRAME, 2.0))          # the hand moves 2 along z in 2 s, then stops
        chain.advance(FRAME, hand)
        assert np.array_equal(chain.position[0], hand)
    # the chain hangs below the hand again, having swung and settled
    assert np.allclose(chain.position[:, [0, 2]], hanging[:, [0, 2]] + [0.0, 2.0], atol=1e-3)
    assert np.abs(chain.velocity).max() < 1e-3


def test_a_snapshot_replays_exactly():
    chain = SpringChain(SpringParameters(bending=10.0, damping=0.01))
    run_frames(chain, 12)
    snapshot = chain.state()
    later = run_frames(chain, 12, anchor=(0, 0.3, 0))
    chain.set_state(snapshot)
    assert run_frames(chain, 12, anchor=(0, 0.3, 0)) == later
    chain.reset()
    assert chain.energy() == SpringChain(chain.params).energy()
    with pytest.raises(CharliEvaluationError, match="shape"):
        SpringChain(SpringParameters(count=3)).set_state(snapshot)


def test_a_chain_too_stiff_to_step_is_refused_when_made():
    # found by the junk-parameter property test: the stability bound underflowed to a zero step
    import pytest

    from charli.errors import CharliError
    from charli.motion.physics.springs import SpringParameters

    with pytest.raises(CharliError, match="need steps shorter than"):
        SpringParameters(stiffness=1e12, mass=1e-9)
    with pytest.raises(CharliError, match="must be at most 1e\\+12 in size"):  # (beyond any step's range)
        SpringParameters(stiffness=8.98846567431158e+305)
