"""`particles`: Reeves's (1983) particle systems as a controller — sparks from an emitter instance.

    control sparks = particles("nozzle", 300, 150, 1.2, 4, 20);
    for i = 1 to 300
        if sparks.alive[i]
            spark translate(sparks.x[i], sparks.y[i], sparks.z[i]) colour(sparks.r[i], sparks.g[i], sparks.b[i]);
        end;
    end;

The emitter is the instance at a path (its world origin, read at every step;
its velocity is what the particles inherit); "" is the origin. Every slot of
the pool is a channel item, numbered from 1; a dead slot keeps its last
values and has `alive` 0. Reeves's stochastic attributes are `mean ±
spread·mean` (lifetime, speed) and the rate `rate ± spread·rate` per second;
sparks start white-yellow and cool to red as they age (`r, g, b`), and fade
(`opacity`). The arguments are evaluated at every step, so a rate can be an
interpolation (a burst that dies down).
"""

from __future__ import annotations

import numpy as np

from ...types.base import Param
from ..controller import MAX_SUBSTEPS, Controller
from ..physics._common import real
from ..physics.particles import ParticleParameters, ParticleSystem
from ...errors import CharliEvaluationError


class Particles(Controller):
    """Sparks: a particle system fed from an emitter instance (Reeves 1983).

    particles(emitter, capacity, rate, lifetime, speed, cone, spread, gravity,
    ground, substeps, seed): the emitter's instance path ("" for the origin);
    the pool's size; particles born a second; their mean lifetime and speed;
    the half-angle of the cone they leave in; the spread of the stochastic
    attributes (mean ± spread·mean); gravity; the height of the floor they
    bounce on; integration steps a frame; the random seed. Every slot is an
    item from 1; a dead one has `alive` 0. Sparks cool from yellow to red
    (`r, g, b`) and fade (`opacity`) as they age.
    """

    name = "particles"
    thesis = "§3.4.2"
    example = """\
control sparks = particles("", 50, 40, 1, 3, 20);
cone(0.1, 0.2);
for i = 1 to 50
    if sparks.alive[i]
        sphere(0.03) translate(sparks.x[i], sparks.y[i], sparks.z[i]) colour(sparks.r[i], sparks.g[i], sparks.b[i]);
    end;
end;
"""
    params = (Param("emitter", "string", ""), Param("capacity", default=200, low=1),
              Param("rate", default=100, low=0, unit="per second"), Param("lifetime", default=1.0, unit="seconds"), Param("speed", default=3.0, unit="scene units per second"),
              Param("cone", default=25.0, unit="degrees"), Param("spread", default=0.3), Param("gravity", default=9.81, unit="scene units per second²"),
              Param("ground", default=0.0, unit="scene units"), Param("substeps", default=2, low=1, high=MAX_SUBSTEPS, unit="per frame"), Param("seed", default=1))
    channels = {ch: True for ch in ("x", "y", "z", "alive", "age", "size", "opacity", "r", "g", "b")}
    item_noun = "particle"
    count = "capacity"

    def __init__(self, declared: str) -> None:
        super().__init__(declared)
        self.system: ParticleSystem | None = None
        self.capacity = 0

    def parameters(self, args: tuple) -> ParticleParameters:
        _, capacity, rate, lifetime, speed, cone, spread, gravity, ground, _, seed = args
        lifetime = real("particles", "lifetime", lifetime, minimum=0.0, strict=True)  # (divided by below)
        return ParticleParameters(
            capacity=int(capacity), rate=rate, rate_variance=spread * rate, lifetime=lifetime,
            lifetime_variance=spread * lifetime, speed=speed, speed_variance=spread * speed, cone_angle=cone,
            gravity=(0.0, -gravity, 0.0), ground=ground, restitution=0.35, friction=0.2,
            colour=(1.0, 0.95, 0.6), colour_variance=(0.0, 0.05, 0.2),
            colour_rate=(-0.1 / lifetime, -0.9 / lifetime, -0.6 / lifetime),
            opacity_rate=-0.8 / lifetime, size=0.04, size_variance=0.01, seed=int(seed))

    def prepare(self, args: tuple) -> None:
        self.args = args
        self.system = ParticleSystem(self.parameters(args))
        self.capacity = self.system.params.capacity

    def start(self, ctx) -> None:
        self.ctx = ctx
        args = self.args
        self.where = self.emitter()
        ctx.every(ctx.frame_dt / int(args[9]), self.step, label="particles")

    def emitter(self) -> np.ndarray:
        path = self.args[0]
        return self.ctx.position(path) if path else np.zeros(3)

    def step(self) -> None:
        args = self.ctx.args()
        if args != self.args:  # an animated parameter: same pool, new parameters
            if int(args[1]) != self.capacity:
                raise CharliEvaluationError("a particle system's capacity cannot change while it runs")
            state = self.system.state()
            self.system = ParticleSystem(self.parameters(args))
            self.system.set_state(state)
            self.args = args
        h = self.ctx.frame_dt / int(args[9])
        where = self.emitter()
        self.system.step(h, where, (where - self.where) / h)
        self.where = where

    def values(self):
        s = self.system
        pos, col = s.position, s.colour
        return {"x": pos[:, 0], "y": pos[:, 1], "z": pos[:, 2], "alive": s.alive.astype(float), "age": s.age,
                "size": s.size, "opacity": s.opacity, "r": col[:, 0], "g": col[:, 1], "b": col[:, 2]}
