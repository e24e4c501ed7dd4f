"""The long fuzz campaign (issue 15): generated, almost-valid and mutated scripts against the kernel.

Each case runs in a child process with a time and memory limit (`tests/fuzz/harness.py`):
load, a few frames, `to_script()` and a re-load. Goal: 0 exceptions other than CharliError,
0 cases over 5 s of CPU, 0 over 1 GB resident, and every case that loads round-trips.

    python bench/fuzz.py [--cases 100000] [--workers 2] [--seed 0] [--out DIR] [--minimise] [--minutes M]

Prints the counts by outcome, the slowest case and the largest peak, the throughput, and each
failure's outcome; with --out, writes each failing case (and with --minimise its smallest form
that fails the same way) into DIR. With --minutes, the campaign stops after the round under way
when that much time has passed (on a busy machine), and reports the cases it ran.
"""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent.parent / "tests" / "fuzz"))
from campaign import campaign  # noqa: E402
from harness import Pool, minimise, signature  # noqa: E402


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--cases", type=int, default=100_000)
    ap.add_argument("--workers", type=int, default=2)
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--out", type=Path, default=None, help="write the failing cases into this folder")
    ap.add_argument("--minimise", action="store_true", help="also write each failure's smallest form")
    ap.add_argument("--minutes", type=float, default=None, help="stop after the round under way then")
    args = ap.parse_args()
    start = time.monotonic()
    deadline = None if args.minutes is None else start + 60 * args.minutes

    def progress(report) -> None:
        rate = report.cases / max(1e-9, time.monotonic() - start)
        print(f"[{time.monotonic() - start:7.0f} s] {report.summary()} ({rate:.1f} cases/s)", flush=True)

    report = campaign(args.cases, args.workers, args.seed, progress,
                      None if deadline is None else lambda: time.monotonic() > deadline)
    seconds = time.monotonic() - start
    print(f"\n{report.summary()}\n{report.cases / seconds:.1f} cases/s over {seconds:.0f} s "
          f"with {args.workers} workers (seed {args.seed})"
          + ("" if report.cases >= args.cases else f"; stopped at the deadline, {args.cases:,} asked for"))
    if args.out is not None:
        args.out.mkdir(parents=True, exist_ok=True)
        for name, text in (("slowest", report.slowest_case), ("largest", report.largest_case)):
            (args.out / f"{name}.charli").write_text(text, encoding="utf-8", errors="surrogatepass")
    seen: dict[str, int] = {}
    for index, text, result in report.failures:
        sig = signature(result)
        seen[sig] = seen.get(sig, 0) + 1
        if seen[sig] > 1:
            continue
        print(f"\n--- case {index}: {result['outcome']}: {result.get('detail', '')}")
        if args.out is not None:
            args.out.mkdir(parents=True, exist_ok=True)
            (args.out / f"case{index}.charli").write_text(text, encoding="utf-8", errors="surrogatepass")
            if args.minimise:
                small = minimise(text, lambda t, sig=sig: _fails(t, sig))
                (args.out / f"case{index}.min.charli").write_text(small, encoding="utf-8", errors="surrogatepass")
                print(f"minimised to {len(small)} characters:\n{small}")
    for sig, n in sorted(seen.items(), key=lambda kv: -kv[1]):
        print(f"{n:6d} x {sig}")


def _fails(text: str, sig: str) -> bool:
    pool = Pool(1)
    pool.submit(text)
    report = pool.finish()
    return bool(report.failures) and signature(report.failures[0][2]) == sig


if __name__ == "__main__":
    main()
