"""The simulations behind the shipped high-level motion controllers: pure NumPy, no kernel.

Each module holds one simulation: a frozen dataclass of its parameters
(validated; a bad value raises `CharliEvaluationError`), a mutable state, and a
class that steps it, with `reset()`, `state()` (a snapshot) and `set_state()`.
The kernel's controllers wrap them; they know nothing of scripts.

- `particles` — Reeves 1983 particle systems: stochastic emission, lifetimes and
  velocities in a cone, gravity, drag, a bouncing ground, colour and size by age.
- `springs` — mass–spring chains (the whip held in an animated hand): velocity
  Verlet with its stability bound, substeps, energy.
- `ik` — inverse kinematics of a joint chain by CCD (with a Levenberg–Marquardt
  step), joint limits, warm starts; angles in degrees for `rotatez(...)` chains.
- `flocking` — Reynolds 1987 boids: separation, alignment, cohesion by prioritised
  acceleration allocation, optional goal and bounds; dense or KD-tree neighbours.
- `path` — path following: a Catmull–Rom spline (open or closed) by arc length,
  with tangents, rotation-minimising or up-vector frames (+X forward, +Y up),
  matrices and Euler angles, and a follower's distance along it.
"""
