"""`springs`: a mass–spring chain held by an animated instance — the thesis's whip (§3.4.2).

    control whip = springs("hand/grip", 16, 2.4);
    for i = 1 to 15
        link(<whip.x[i], whip.y[i], whip.z[i]>, <whip.x[i + 1], whip.y[i + 1], whip.z[i + 1]>);
    end;

The first mass is pinned to the world origin of the instance at the anchor
path. The chain is stepped by notices of its own between frames, as many as
the chain's stability bound needs; at each frame it reads where the anchor
will be at the next frame, and the sub-steps move it linearly there (one
realisation of the scene a frame, instead of one a sub-step) (`charli.motion.physics.springs`: velocity Verlet, at most an eighth of
the bound). Channels: the masses' positions `x, y, z`, one item per mass
from 1 (the anchored one), and `energy`, the chain's total energy.
"""

from __future__ import annotations

import numpy as np

from ...types.base import Param
from ..controller import Controller
from ..physics.springs import SpringChain, SpringParameters


class Springs(Controller):
    """A whip: a mass–spring chain held by an animated instance (thesis §3.4.2).

    springs(anchor, count, length, mass, stiffness, bending, damping, drag,
    gravity, direction): the instance path the first mass is pinned to; the
    number of masses; the chain's rest length; each mass; the stretching and
    bending stiffness; damping and air drag; gravity; the direction the chain
    is laid out in at the start. Channels: `x, y, z` of each mass from 1 (the
    anchored one), and `energy`, the chain's total energy.
    """

    name = "springs"
    thesis = "§3.4.2"
    example = """\
control whip = springs("hand", 8, 2);
def hand sphere(0.1); end;
def lash(i) line(<whip.x[i], whip.y[i], whip.z[i]>, <whip.x[i + 1], whip.y[i + 1], whip.z[i + 1]>); end;
hand translate({ -1 at 0 sec ease 1 at 1 sec }, 2, 0);
for i = 1 to 7 lash(i); end;
"""
    params = (Param("anchor", "string"), Param("count", default=16), Param("length", default=2.0, unit="scene units"),
              Param("mass", default=0.02, unit="kg"), Param("stiffness", default=400.0), Param("bending", default=2.0),
              Param("damping", default=0.02), Param("drag", default=0.3), Param("gravity", default=9.81, unit="scene units per second²"),
              Param("direction", "point", (1.0, 0.0, 0.0)))
    channels = {"x": True, "y": True, "z": True, "energy": False}
    item_noun = "mass"
    count = "count"

    def __init__(self, declared: str) -> None:
        super().__init__(declared)
        self.chain: SpringChain | None = None

    def prepare(self, args: tuple) -> None:
        anchor, count, length, mass, stiffness, bending, damping, drag, gravity, direction = args
        self.anchor = anchor
        self.chain = SpringChain(SpringParameters(
            count=int(count), length=length, mass=mass, stiffness=stiffness, bending=bending, damping=damping,
            drag=drag, gravity=(0.0, -gravity, 0.0), direction=direction))

    def start(self, ctx) -> None:
        self.ctx = ctx
        p = self.chain.params
        held = ctx.position(self.anchor)
        # laid out straight from where the hand is at the start, at rest
        self.chain = SpringChain(SpringParameters(p.count, p.length, p.mass, p.stiffness, p.bending, p.damping,
                                                  p.drag, p.gravity, p.direction, tuple(held)))
        self.substeps = self.chain.substeps_for(ctx.frame_dt)
        self.frame_start = ctx.time
        self.held, self.next_held = held, ctx.position(self.anchor, ctx.time + ctx.frame_dt)
        self.k = 0
        ctx.every(ctx.frame_dt / self.substeps, self.step, label="springs")

    def step(self) -> None:
        self.k += 1
        f = self.k / self.substeps
        self.chain.step(self.ctx.frame_dt / self.substeps, self.held + (self.next_held - self.held) * f)
        if self.k == self.substeps:  # a frame reached: read ahead to the next one
            self.k = 0
            self.held = self.next_held
            self.next_held = self.ctx.position(self.anchor, self.ctx.time + self.ctx.frame_dt)

    def values(self):
        x = self.chain.position
        return {"x": x[:, 0], "y": x[:, 1], "z": x[:, 2], "energy": self.chain.energy()}
