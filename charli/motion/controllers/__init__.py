"""The shipped high-level motion controllers (DESIGN.md §4), one module each.

    particles    Reeves's particle systems: sparks from an emitter instance
    springs      a mass–spring chain held by an animated instance (the whip)
    reach        inverse kinematics: an arm whose hand reaches an animated target
    flock        Reynolds's boids following an animated leader
    path         an object following a 3D spline by arc length, turned along it
    attachment   an object that changes parent at given times (Ostby)

Each wraps a simulation of `charli.motion.physics` (pure NumPy) in the
controller interface of `charli.motion.controller`.
"""

from __future__ import annotations

from .attachment import Attachment
from .flocking import Flocking
from .ik import Reach
from .particles import Particles
from .path import PathFollower
from .springs import Springs

SHIPPED: list = [Particles, Springs, Reach, Flocking, PathFollower, Attachment]
