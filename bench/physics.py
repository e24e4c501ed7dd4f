"""The physics' inner steps: 1,000 particles, and flocks searched densely or by a KD-tree.

Particles  a pool of 1,000 (rate 1,000/s, lifetime 1.5 +- 0.5 s) run 2 s to fill, then 300 steps
           of 1/24 s: the median step (goal: under 1 ms).
Flocking   flocks of 50 and 1,000 boids, each searched both ways: the median of 9 steps, and
           the ratio kdtree / dense (the KD-tree should win at 1,000; `neighbours="auto"`
           switches at `DENSE_UP_TO` boids).

    python bench/physics.py [--runs 3]
"""

from __future__ import annotations

import argparse
import statistics
import time

from charli.motion.physics.flocking import DENSE_UP_TO, Flock, FlockParameters
from charli.motion.physics.particles import ParticleParameters, ParticleSystem

DT = 1 / 24


def particle_step() -> float:
    system = ParticleSystem(ParticleParameters(capacity=1000, rate=1000, lifetime=1.5, lifetime_variance=0.5,
                                               speed=5, speed_variance=2, drag=0.1, ground=0.0,
                                               colour_rate=(0, -0.5, -0.5), opacity_rate=-0.2))
    for _ in range(round(2.0 / DT)):
        system.step(DT, (0, 1, 0), (0, 0, 0))
    times = []
    for _ in range(300):
        start = time.perf_counter()
        system.step(DT, (0, 1, 0), (1, 0, 0))
        times.append(time.perf_counter() - start)
    return statistics.median(times)


def flock_step(count: int, way: str) -> float:
    extent = 2 * (count / 10) ** (1 / 3)
    flock = Flock(FlockParameters(count=count, spread=extent, neighbours=way))
    times = []
    for _ in range(9):
        start = time.perf_counter()
        flock.step(DT)
        times.append(time.perf_counter() - start)
    return statistics.median(times)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--runs", type=int, default=3)
    runs = ap.parse_args().runs
    step = statistics.median(particle_step() for _ in range(runs))
    print(f"particles: 1,000 particles, median step {step * 1e6:.0f} µs ({step / 1e-3:.2f} of the 1 ms goal)")
    print(f"flocking (auto: dense up to {DENSE_UP_TO} boids), median step of {runs} runs of 9:")
    for count in (50, 1000):
        dense = statistics.median(flock_step(count, "dense") for _ in range(runs))
        tree = statistics.median(flock_step(count, "kdtree") for _ in range(runs))
        print(f"  {count:5d} boids: dense {dense * 1e3:7.2f} ms, kdtree {tree * 1e3:7.2f} ms, kdtree/dense {tree / dense:.3g}")


if __name__ == "__main__":
    main()
