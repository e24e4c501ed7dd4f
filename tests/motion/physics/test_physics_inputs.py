"""Any junk given to a simulation's parameters or steps is refused with a CharliError, never a traceback."""

from __future__ import annotations

import dataclasses
import math

import numpy as np
from hypothesis import given
from hypothesis import strategies as st

from charli.errors import CharliError
from charli.motion.physics.flocking import Flock, FlockParameters
from charli.motion.physics.ik import IKChain, IKParameters
from charli.motion.physics.particles import ParticleParameters, ParticleSystem
from charli.motion.physics.path import PathParameters, SplinePath
from charli.motion.physics.springs import SpringChain, SpringParameters

JUNK = st.one_of(
    st.none(), st.booleans(), st.integers(-10, 10), st.floats(allow_nan=True, allow_infinity=True),
    st.text(max_size=3), st.lists(st.floats(-5, 5), max_size=4),
    st.lists(st.lists(st.floats(-5, 5), min_size=3, max_size=3), max_size=4),
    st.just([[1, 2, 3], "x"]), st.just({"a": 1}), st.just(math.nan),
)

BUILDERS = [      # parameters, what they need, the simulation, and a short run of it
    (ParticleParameters, {"capacity": 20}, ParticleSystem, lambda s: [s.step(0.1, (0, 1, 0)) for _ in range(3)]),
    # (a step no longer than a second: a stiffness of 1e-87 makes the stable step 1e43 s, more than a step takes)
    (SpringParameters, {"count": 4}, SpringChain, lambda s: s.step(min(s.max_stable_dt() / 2, 1.0), (0, 0.1, 0))),
    (IKParameters, {"lengths": (1.0, 0.5)}, IKChain, lambda s: s.solve((0.5, 0.7, 0.1))),
    (FlockParameters, {"count": 5}, Flock, lambda s: [s.step(0.1) for _ in range(3)]),
    (PathParameters, {"points": ((0, 0, 0), (1, 0, 0), (1, 1, 0))}, SplinePath,
     lambda s: (s.step(0.1), s.matrix(np.linspace(-1, 5, 7)), s.euler(0.3))),
]


@given(st.sampled_from(BUILDERS), st.data())
def test_junk_parameters_are_refused_or_accepted_never_crash(builder, data):
    params_class, required, simulation, run = builder
    field = data.draw(st.sampled_from([f.name for f in dataclasses.fields(params_class)]))
    values = dict(required, **{field: data.draw(JUNK)})
    try:
        params = params_class(**values)
    except CharliError:
        return
    system = simulation(params)             # what the checks accept, the simulation can run
    state = system.state()
    run(system)
    system.set_state(state)


@given(st.sampled_from(["particles", "springs", "ik", "flocking", "path"]), JUNK, JUNK)
def test_junk_step_arguments_are_refused_or_accepted_never_crash(which, first, second):
    calls = {
        "particles": lambda: ParticleSystem(ParticleParameters(capacity=10)).step(first, second),
        "springs": lambda: SpringChain(SpringParameters(count=3)).step(first, second),
        "ik": lambda: IKChain(IKParameters(lengths=(1.0, 1.0))).solve(first, second),
        "flocking": lambda: Flock(FlockParameters(count=4)).step(first, second),
        "path": lambda: SplinePath(PathParameters(points=((0, 0, 0), (1, 0, 0)))).step(first, second),
    }
    try:
        calls[which]()
    except CharliError:
        pass


def test_set_state_refuses_a_snapshot_of_another_simulation():
    particles = ParticleSystem(ParticleParameters(capacity=4))
    springs = SpringChain(SpringParameters(count=4))
    for target, snapshot in ((particles, springs.state()), (springs, particles.state())):
        try:
            target.set_state(snapshot)
        except CharliError as error:
            assert "set_state needs" in error.message
        else:
            raise AssertionError("a foreign snapshot was accepted")
    assert np.all(springs.velocity == 0)
