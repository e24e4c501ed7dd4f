"""Incremental update versus full traversal (issue 4).

W2      10,000 cubes on a 100 x 100 grid in one definition; every hundredth
        (1%) turns with rotatey({0 at 0 sec linear 360 at 100/24 sec}).
W2-all  the same grid with every cube turning.

For each: the median per-frame update over 100 frames (goto_frame on a kernel
that keeps its caches) against the median full traversal of the same frames
(a traversal with empty caches over the same compiled program), and the
records rebuilt per frame. Goals: W2 update >= 50x faster than its full
traversal and <= 1 ms a frame, <= 3 records rebuilt per animated cube;
W2-all update no slower than 1.2x its full traversal.

    python bench/update.py [--frames 100] [--finite-checks ROUNDS]

`--finite-checks` also times each workload's update with the checks of
DESIGN.md §8 (nothing non-finite in a realisation) and with them replaced by
no-ops, in alternating rounds in this process, and prints the ratio.

As an application would after loading a scene, the benchmark moves the
objects that exist after the first frame out of the garbage collector's
sight (`gc.freeze()`): the scene description and its caches live as long as
the kernel, and a full collection scanning them would add a pause of tens of
milliseconds to whichever frame it lands on. The collector stays on.
"""

from __future__ import annotations

import argparse
import gc
import statistics
import time
from contextlib import contextmanager

import charli
from charli.kernel.fragments import Instant
from charli.kernel.traverse import Traversal

SPIN = "rotatey({0 at 0 sec linear 360 at 100/24 sec})"


def grid_script(animated_every: int = 100, n: int = 100) -> str:
    lines = ["def field"]
    for i in range(n * n):
        x, z = i % n - n / 2, i // n - n / 2
        spin = f" {SPIN}" if i % animated_every == 0 else ""
        lines.append(f"    cube(0.8){spin} translate({x}, 0, {z});")
    lines += ["end;", "field;"]
    return "\n".join(lines) + "\n"


def run(name: str, text: str, frames: int, animated: int) -> None:
    t0 = time.perf_counter()
    k = charli.loads(text, f"{name}.charli")
    load = time.perf_counter() - t0
    k.goto_frame(0)
    updates, rebuilt, patched = [], [], 0
    gc.collect()
    gc.freeze()
    try:
        for f in range(1, frames + 1):
            t = time.perf_counter()
            k.goto_frame(f)
            updates.append(time.perf_counter() - t)
            rebuilt.append(k.stats["records_rebuilt"])
            patched += k.stats["patched"]
        fulls = []
        program, settings = k._program, k.settings
        for f in range(1, frames + 1, max(1, frames // 20)):
            fresh = Traversal(program, settings)
            t = time.perf_counter()
            fresh.run(Instant.at_frame(f, settings.fps))
            fulls.append(time.perf_counter() - t)
    finally:
        gc.unfreeze()
    up, full = statistics.median(updates), statistics.median(fulls)
    print(f"{name:7s} load {load * 1e3:7.1f} ms | full traversal median {full * 1e3:7.2f} ms | "
          f"update median {up * 1e3:7.3f} ms (max {max(updates) * 1e3:.2f}, {patched} of {frames} "
          f"patched in place) | full/update {full / up:6.1f}x | "
          f"records rebuilt per frame {statistics.median(rebuilt):.0f} "
          f"({statistics.median(rebuilt) / animated:.2f} per animated cube)")


def update_median(text: str, frames: int) -> tuple[float, float]:
    """The median per-frame update of a freshly loaded kernel over `frames` frames, and the median
    full traversal of a few of them."""
    k = charli.loads(text, "w.charli")
    k.goto_frame(0)
    times, fulls = [], []
    gc.collect()
    gc.freeze()
    try:
        for f in range(1, frames + 1):
            t = time.perf_counter()
            k.goto_frame(f)
            times.append(time.perf_counter() - t)
        for f in range(1, frames + 1, max(1, frames // 5)):
            fresh = Traversal(k._program, k.settings)
            t = time.perf_counter()
            fresh.run(f / k.settings.fps, float(f))
            fulls.append(time.perf_counter() - t)
    finally:
        gc.unfreeze()
    return statistics.median(times), statistics.median(fulls)


@contextmanager
def finite_checks_off():
    """The checks of DESIGN.md §8 replaced by no-ops (what the update cost before them)."""
    import charli.kernel.pieces as pieces
    import charli.kernel.settings as settings
    import charli.kernel.traverse as traverse

    saved = traverse.first_not_finite, pieces.check_geometry, pieces.check_value, settings.check_geometry
    traverse.first_not_finite = lambda rows: -1
    pieces.check_geometry = pieces.check_value = settings.check_geometry = lambda v: v
    try:
        yield
    finally:
        traverse.first_not_finite, pieces.check_geometry, pieces.check_value, settings.check_geometry = saved


def compare_finite_checks(frames: int, rounds: int) -> None:
    """W2 and W2-all updated with the non-finite checks and without, in alternating rounds."""
    for name, text in (("W2", grid_script(100)), ("W2-all", grid_script(1))):
        on, off = [], []
        for _ in range(rounds):
            on.append(update_median(text, frames))
            with finite_checks_off():
                off.append(update_median(text, frames))
        for i, what in ((0, "update"), (1, "full traversal")):
            a, b = statistics.median(r[i] for r in on), statistics.median(r[i] for r in off)
            print(f"{name:7s} {what} median with the non-finite checks {a * 1e3:8.3f} ms, without "
                  f"{b * 1e3:8.3f} ms: {a / b:5.3f}x (median of {rounds} alternating rounds)")


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--frames", type=int, default=100)
    ap.add_argument("--finite-checks", type=int, default=0, metavar="ROUNDS",
                    help="also time the updates with the non-finite checks and without them, "
                         "in this many alternating rounds")
    args = ap.parse_args()
    run("W2", grid_script(100), args.frames, 100)
    run("W2-all", grid_script(1), args.frames, 10_000)
    if args.finite_checks:
        compare_finite_checks(args.frames, args.finite_checks)


if __name__ == "__main__":
    main()
