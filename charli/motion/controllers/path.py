"""`path`: an object following a 3D spline at a speed, along the curve's arc length, turned along it.

    control glider = path(1.5, 0, <-3, 1, 0>, <0, 2, -2>, <3, 1, 0>, <0, 0.5, 2>);
    plane rotatex(glider.rx) rotatey(glider.ry) rotatez(glider.rz)
          translate(glider.x, glider.y, glider.z);

The points are the control points of a centripetal Catmull–Rom spline
(`closed` 1 joins the last back to the first); the follower starts at the
first and travels `speed` units of arc length a second (animatable: an
interpolation speeds it up or stops it), integrated in four steps a frame.
On an open path it stops at the end; on a closed one it goes round. Its
frame is rotation-minimising with +X forward along the tangent and +Y up
(`charli.motion.physics.path`). Channels: the position `x, y, z`; the
Euler angles `rx, ry, rz` in degrees for `rotatex rotatey rotatez` in that
order, unwrapped from frame to frame so they never jump by 360; and
`distance`, the arc length travelled.
"""

from __future__ import annotations

import numpy as np

from ...types.base import Param
from ..controller import Controller
from ..physics.path import PathParameters, SplinePath

STEPS_PER_FRAME = 4


class PathFollower(Controller):
    """An object following a 3D spline at a speed, turned along the curve.

    path(speed, closed, points...): the speed in units of arc length a second
    (animatable), 1 to close the curve (0 leaves it open, and the follower
    stops at its end), and the control points of a centripetal Catmull–Rom
    spline. Channels: the position `x, y, z`; the turn as Euler angles `rx,
    ry, rz` in degrees, for `rotatex rotatey rotatez` in that order; and
    `distance`, the arc length travelled.
    """

    name = "path"
    thesis = "§2.1.2"
    example = """\
control glider = path(2, 1, <-2, 1, 0>, <0, 2, -2>, <2, 1, 0>, <0, 0.5, 2>);
cone(0.1, 0.4) rotatez(-90) rotatex(glider.rx) rotatey(glider.ry) rotatez(glider.rz)
    translate(glider.x, glider.y, glider.z);
"""
    params = (Param("speed", default=1.0, unit="scene units per second"), Param("closed", default=0.0),
              Param("points", "point", variadic=True, minimum=2, unit="scene units"))
    channels = {"x": False, "y": False, "z": False, "rx": False, "ry": False, "rz": False, "distance": False}

    def __init__(self, declared: str) -> None:
        super().__init__(declared)
        self.path: SplinePath | None = None
        self.angles = np.zeros(3)

    def prepare(self, args: tuple) -> None:
        speed, closed, *points = args
        self.path = SplinePath(PathParameters(tuple(points), closed=bool(closed), speed=speed))
        self.angles = self.path.euler(0.0).ravel()

    def start(self, ctx) -> None:
        self.ctx = ctx
        ctx.every(ctx.frame_dt / STEPS_PER_FRAME, self.step, label="path")

    def step(self) -> None:
        speed = self.ctx.args()[0]
        self.path.step(self.ctx.frame_dt / STEPS_PER_FRAME, speed)
        new = self.path.euler(self.path.distance).ravel()
        self.angles = new + 360.0 * np.round((self.angles - new) / 360.0)  # the nearest turn to the last

    def values(self):
        p = self.path.pose()
        return {"x": p[0, 3], "y": p[1, 3], "z": p[2, 3], "rx": self.angles[0], "ry": self.angles[1],
                "rz": self.angles[2], "distance": self.path.distance}
