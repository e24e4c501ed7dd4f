"""`charli check` from a cold start: the default (compile and realise frame 0) against --shallow.

Each run is a fresh `charli check` process on a small script (the thesis's H
fractal); the figures are medians of the runs' wall-clock and CPU times
(user + system, which other sessions' load disturbs less), alternating the two
commands. Also the in-process cost of the deep part alone (compile, realise
frame 0) for the same script. Budget (issue 15): the default check of a small
file within the cold-start budget of 0.3 s.

    python bench/check.py [--runs 7] [FILE]
"""

from __future__ import annotations

import argparse
import os
import resource
import statistics
import subprocess
import sys
import time
from pathlib import Path

EXAMPLE = Path(__file__).resolve().parent.parent / "examples" / "thesis" / "h.charli"


def cold(args: list[str]) -> tuple[float, float]:
    """(wall, cpu) seconds of one `charli` process."""
    before = resource.getrusage(resource.RUSAGE_CHILDREN)
    t = time.perf_counter()
    subprocess.run([sys.executable, "-m", "charli.cli", *args], check=True, stdout=subprocess.DEVNULL)
    wall = time.perf_counter() - t
    after = resource.getrusage(resource.RUSAGE_CHILDREN)
    return wall, (after.ru_utime - before.ru_utime) + (after.ru_stime - before.ru_stime)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--runs", type=int, default=7)
    ap.add_argument("file", nargs="?", default=str(EXAMPLE))
    args = ap.parse_args()
    results: dict[str, list[tuple[float, float]]] = {"check": [], "check --shallow": []}
    for _ in range(args.runs):
        results["check"].append(cold(["check", args.file]))
        results["check --shallow"].append(cold(["check", "--shallow", args.file]))
    print(f"{os.path.basename(args.file)}, {args.runs} fresh processes each:")
    med = {}
    for name, runs in results.items():
        wall, cpu = statistics.median(r[0] for r in runs), statistics.median(r[1] for r in runs)
        med[name] = (wall, cpu)
        print(f"  charli {name:16s} wall {wall:6.3f} s  cpu {cpu:6.3f} s")
    print(f"  deep / shallow: wall {med['check'][0] / med['check --shallow'][0]:.2f}x, "
          f"cpu {med['check'][1] / med['check --shallow'][1]:.2f}x")

    import charli

    text = Path(args.file).read_text()
    times = []
    for _ in range(args.runs):
        t = time.perf_counter()
        charli.loads(text, args.file).goto_frame(0)
        times.append(time.perf_counter() - t)
    print(f"  in one process, load + realise frame 0: {statistics.median(times) * 1e3:.2f} ms (median)")


if __name__ == "__main__":
    main()
