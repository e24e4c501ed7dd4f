"""`flock`: Reynolds's (1987) boids — separation, alignment, cohesion — following an animated leader.

    control birds = flock("leader", 40);
    for i = 1 to 40
        bird rotatez(birds.pitch[i]) rotatey(birds.yaw[i]) translate(birds.x[i], birds.y[i], birds.z[i]);
    end;

The flock starts in a ball around the goal instance's position at the start
and is pulled towards wherever that instance is (read every step; "" for no
goal), within the rules' prioritised budget (`charli.motion.physics.flocking`).
Channels, one item per boid from 1: position `x, y, z`, and the heading as
`yaw` (degrees about Y) and `pitch` (degrees about Z) — for a model that looks
down its local +X, `rotatez(pitch) rotatey(yaw)` turns it along its velocity.
"""

from __future__ import annotations

import numpy as np

from ...types.base import Param
from ..controller import MAX_SUBSTEPS, Controller
from ..physics.flocking import Flock, FlockParameters


class Flocking(Controller):
    """Boids: a flock that keeps apart, aligns and holds together around a leader (Reynolds 1987).

    flock(goal, count, radius, separation, alignment, cohesion, max_speed,
    goal_weight, spread, seed, substeps): the leader's instance path ("" for
    none); the number of boids; how far a boid sees; the weights of the three
    rules; the top speed; the pull of the leader; the radius of the ball the
    flock starts in; the random seed; integration steps a frame. Channels,
    one per boid from 1: `x, y, z`, and the heading as `yaw` and `pitch`
    (degrees; `rotatez(pitch) rotatey(yaw)` turns a model that looks down +X).
    """

    name = "flock"
    thesis = "§2.1.2"
    example = """\
control birds = flock("leader", 10);
def leader sphere(0.01); end;
leader translate({ -3 at 0 sec ease 3 at 4 sec }, 2, 0);
for i = 1 to 10
    cone(0.05, 0.2) rotatez(birds.pitch[i] - 90) rotatey(birds.yaw[i]) translate(birds.x[i], birds.y[i], birds.z[i]);
end;
"""
    params = (Param("goal", "string", ""), Param("count", default=40), Param("radius", default=2.0, unit="scene units"),
              Param("separation", default=1.5), Param("alignment", default=1.0), Param("cohesion", default=1.0),
              Param("max_speed", default=2.5, unit="scene units per second"), Param("goal_weight", default=1.0), Param("spread", default=2.0, unit="scene units"),
              Param("seed", default=1), Param("substeps", default=2, low=1, high=MAX_SUBSTEPS, unit="per frame"))
    channels = {"x": True, "y": True, "z": True, "yaw": True, "pitch": True}
    item_noun = "boid"
    count = "count"

    def __init__(self, declared: str) -> None:
        super().__init__(declared)
        self.flock: Flock | None = None

    def prepare(self, args: tuple) -> None:
        self.args = args
        self.flock = Flock(self.parameters(args, (0.0, 0.0, 0.0)))

    def parameters(self, args: tuple, centre) -> FlockParameters:
        goal, count, radius, sep, ali, coh, vmax, gw, spread, seed, _ = args
        return FlockParameters(count=int(count), radius=radius, separation_distance=0.3 * radius, max_force=2.0 * vmax,
                               separation=sep, alignment=ali, cohesion=coh, max_speed=vmax, min_speed=0.3 * vmax,
                               goal_weight=gw if goal else 0.0, spread=spread, centre=tuple(centre),
                               speed=0.5 * vmax, seed=int(seed))

    def start(self, ctx) -> None:
        self.ctx = ctx
        goal = self.args[0]
        centre = ctx.position(goal) if goal else np.zeros(3)
        self.flock = Flock(self.parameters(self.args, centre))
        self.substeps = max(1, int(self.args[10]))
        ctx.every(ctx.frame_dt / self.substeps, self.step, label="flock")

    def step(self) -> None:
        goal = self.args[0]
        self.flock.step(self.ctx.frame_dt / self.substeps, self.ctx.position(goal) if goal else None)

    def values(self):
        x, v = self.flock.position, self.flock.velocity
        yaw = np.degrees(np.arctan2(-v[:, 2], v[:, 0]))
        pitch = np.degrees(np.arctan2(v[:, 1], np.hypot(v[:, 0], v[:, 2])))
        return {"x": x[:, 0], "y": x[:, 1], "z": x[:, 2], "yaw": yaw, "pitch": pitch}
