"""`reach`: inverse kinematics — a planar arm whose hand reaches for an animated target.

    control arm = reach("shoulder", "ball", -10, 150, 1.2, 1, 0.6);
    def segment(n) ... end;
    shoulder rotatez(arm.angle[1]) ... ;

The chain's root frame is the instance at the base path (read every frame);
the target is the world origin of the instance at the target path. Every
joint turns about the root's Z axis, each angle relative to its parent and
all but the first limited to [minimum, maximum] degrees (the shoulder turns
freely); the segments run along their local +X
(`charli.motion.physics.ik`: CCD with a Levenberg–Marquardt step, warm
started from the previous frame so the elbow does not flip). Channels:
`angle`, one item per joint from 1, in degrees; `error`, how far the hand is
from the target (0 when it is within reach).
"""

from __future__ import annotations

from ...types.base import Param
from ..controller import Controller
from ..physics.ik import IKChain, IKParameters


class Reach(Controller):
    """Inverse kinematics: a planar arm whose hand reaches for an animated target.

    reach(base, target, minimum, maximum, lengths...): the instance path of
    the arm's root frame, that of the target, the joint limits in degrees
    (every joint but the first) and the segments' lengths, one per joint.
    Every joint turns about the root's Z axis, each angle relative to its
    parent. Channels: `angle`, one per joint from 1, in degrees; `error`, how
    far the hand is from the target.
    """

    name = "reach"
    thesis = "§2.1.2"
    example = """\
control arm = reach("shoulder", "ball", -5, 160, 1, 0.8);
def shoulder
    cube(1) scale(1, 0.1, 0.1) translatex(0.5) rotatez(arm.angle[1]);
    cube(1) scale(0.8, 0.1, 0.1) translatex(0.4) rotatez(arm.angle[2]) translatex(1) rotatez(arm.angle[1]);
end;
def ball sphere(0.1); end;
shoulder;
ball translate({ 1.5 at 0 sec linear -1 at 2 sec }, 0.8, 0);
"""
    params = (Param("base", "string"), Param("target", "string"), Param("minimum", unit="degrees"), Param("maximum", unit="degrees"),
              Param("lengths", variadic=True, minimum=1, unit="scene units"))
    channels = {"angle": True, "error": False}
    item_noun = "joint"

    def __init__(self, declared: str) -> None:
        super().__init__(declared)
        self.chain: IKChain | None = None
        self.error = 0.0

    def prepare(self, args: tuple) -> None:
        base, target, low, high, *lengths = args
        n = len(lengths)
        self.base, self.target = base, target
        self.chain = IKChain(IKParameters(tuple(lengths), minimum=(-360.0,) + (low,) * (n - 1),
                                          maximum=(360.0,) + (high,) * (n - 1), tolerance=1e-7))

    def start(self, ctx) -> None:
        self.ctx = ctx
        self.solve()
        ctx.every(ctx.frame_dt, self.solve, label="reach")

    def solve(self) -> None:
        base = self.ctx.world_matrix(self.base)
        self.chain.solve(self.ctx.position(self.target), base)
        self.error = float(self.chain.state().error)

    def values(self):
        return {"angle": self.chain.angles, "error": self.error}
