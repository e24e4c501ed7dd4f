"""Motion control (issue 7): simulating versus replaying a capture, and the whip's energy drift.

Particles  1,000 particles (a pool of 1,000, about 700 alive) over 240 frames at 24 frames/s.
           "simulation": a fresh kernel runs the frames in order — the controller steps
           (two sub-steps a frame through the event list), each frame is captured and
           realised. "replay": the same kernel shows the 240 frames again, from the
           capture, without waking the controller. Printed as the median per frame
           over several runs, and their ratio (goal: replay >= 20x faster). For
           context, the replay is also timed with the kernel's memo of replayed frames
           switched off, so that every replayed frame is traversed again from the
           captured values.
Whip       the mass-spring chain of examples/motion/whip.charli with no damping, no
           drag and a hand that does not move, released horizontal, over 10 s: its
           total energy at every frame, and the largest drift from the start, as a
           fraction of the energy the fall releases (goal: bounded; printed).

    python bench/motion.py [--runs 3]
"""

from __future__ import annotations

import argparse
import gc
import statistics
import time

import numpy as np

import charli

PARTICLES = """\
control sparks = particles("", 1000, 480, 1.4, 4, 25, 0.3);

def spark(i)
    sphere(0.03) colour(sparks.r[i], sparks.g[i], sparks.b[i]);
end;

for i = 1 to 1000
    if sparks.alive[i]
        spark(i) translate(sparks.x[i], sparks.y[i], sparks.z[i]);
    end;
end;
"""

WHIP = """\
control whip = springs("hand/grip", 16, 2.4, 0.02, 400, 2, 0, 0);

def grip
    sphere(0.06);
end;

def hand
    grip;
end;

hand translatey(2.5);
for i = 1 to 15
    line(<whip.x[i], whip.y[i], whip.z[i]>, <whip.x[i + 1], whip.y[i + 1], whip.z[i + 1]>);
end;
"""


def per_frame(k, frames: range) -> float:
    t = time.perf_counter()
    k.run(frames)
    return (time.perf_counter() - t) / len(frames) * 1000


def particles(runs: int, frames: range) -> None:
    sim, replay, traversed = [], [], []
    alive = wakes = 0
    for _ in range(runs):
        k = charli.loads(PARTICLES)
        gc.collect()
        sim.append(per_frame(k, frames))
        before = k._motion.wakes
        replay.append(per_frame(k, frames))
        wakes = k._motion.wakes - before
        alive = int(sum(k.captured("sparks")[frames[-1]]["alive"]))
        k = charli.loads(PARTICLES)
        k.compile()
        k._traversal.FRAMES_BUDGET = 0  # no memo of replayed frames: each is traversed again
        k.run(frames)
        traversed.append(per_frame(k, frames))
    s, r, t = statistics.median(sim), statistics.median(replay), statistics.median(traversed)
    print(f"particles: 1,000 slots, {alive} alive at frame {frames[-1]}, {len(frames)} frames, median of {runs}")
    print(f"  simulation (controller + capture + realise)  {s:8.2f} ms per frame")
    print(f"  replay of the capture                         {r:8.3f} ms per frame   ({wakes} controller wakes)")
    print(f"  replay / simulation: {s / r:.1f}x faster (goal >= 20x)")
    print(f"  replay traversing every frame again (memo off) {t:7.2f} ms per frame "
          f"({s / t:.2f}x faster than simulating)")


def whip(seconds: float = 10.0) -> None:
    k = charli.loads(WHIP)
    n = int(seconds * k.fps)
    t = time.perf_counter()
    k.goto_frame(n)
    elapsed = time.perf_counter() - t
    cap = k.captured("whip")
    energy = np.array([cap[f]["energy"] for f in range(n + 1)])
    chain = k.controllers["whip"].chain
    p = chain.params
    start = np.column_stack([cap[0]["x"], cap[0]["y"], cap[0]["z"]])
    hanging = start[0, 1] - np.arange(p.count) * (p.length / (p.count - 1))
    released = float(p.mass * 9.81 * np.sum(start[:, 1] - hanging))
    drift = np.abs(energy - energy[0])
    print(f"whip: {p.count} masses, no damping, the hand still, {seconds:g} s = {n} frames "
          f"({chain.substeps_for(1 / k.fps)} sub-steps a frame), simulated in {elapsed:.2f} s")
    print(f"  energy at the start {energy[0]:.6f} J; largest drift {drift.max():.3g} J "
          f"= {100 * drift.max() / released:.3f} % of the {released:.4f} J the fall releases; "
          f"at the end {energy[-1] - energy[0]:+.3g} J")


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--runs", type=int, default=3)
    ap.add_argument("--frames", type=int, default=240)
    args = ap.parse_args()
    particles(args.runs, range(args.frames))
    whip()


if __name__ == "__main__":
    main()
