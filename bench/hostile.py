"""Hostile input: what bad or extreme scripts cost before their error (or their realisation).

Each workload is loaded (and realised at frame 0) in this process; the figure
is the median of several runs, beside the same size of ordinary statements as
the baseline, loaded in the same run. Goals (issue 15): the 10 MB line of junk
returns its error in <= 2 s; the 100,000-term sum loads and realises.

    python bench/hostile.py [--runs 3] [--mb 10]
"""

from __future__ import annotations

import argparse
import statistics
import time

import charli


def workloads(mb: float) -> dict[str, str]:
    n = int(mb * 1_000_000)
    return {
        f"a line of {mb:g} MB of junk ('@' * {n:,})": "@" * n,
        f"{mb:g} MB of unknown names": "nosuch(1);\n" * (n // 11),
        f"{mb:g} MB of unbalanced parentheses": "cube(1));\n" * (n // 10),
        "a 100,000-term sum": "cube(1) translatex(" + " + ".join(["time"] * 100_000) + ");\n",
        "a 100,000-term conjunction": "if " + " & ".join(["frame"] * 100_000) + " cube(1); end;\n",
        "9,000,000 cubes (the max_records budget)": "for i = 1 to 3000 for j = 1 to 3000 cube(1); end; end;\n",
    }


def baseline(mb: float) -> str:
    line = "cube(1) translatex(2);\n"
    return line * int(mb * 1_000_000 / len(line))


def run(text: str) -> tuple[float, str]:
    start = time.perf_counter()
    try:
        charli.loads(text).goto_frame(0)
        outcome = "realised"
    except charli.CharliError as err:
        outcome = err.format().splitlines()[-1 if "stopping" in err.format() else 0][:90]
    return time.perf_counter() - start, outcome


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--runs", type=int, default=3)
    parser.add_argument("--mb", type=float, default=10.0)
    args = parser.parse_args()
    base = statistics.median(run(baseline(args.mb))[0] for _ in range(args.runs))
    print(f"baseline: {args.mb:g} MB of `cube(1) translatex(2);` loads and realises in {base:.2f} s")
    for name, text in workloads(args.mb).items():
        times, outcome = [], ""
        for _ in range(args.runs):
            t, outcome = run(text)
            times.append(t)
        t = statistics.median(times)
        print(f"{name:48s} {t:7.3f} s  ({t / base:5.2f}x the baseline)  {outcome}")


if __name__ == "__main__":
    main()
