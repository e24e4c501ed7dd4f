"""Edits in big scripts (issue 14, point 4): from one edit to the next realisation, against a fresh load.

Workloads (10,000 cubes each, 100 of them turning, as bench/update.py's W2):
  W2        the field written as 10,000 statements in one definition
  W2-flat   the field written as one `for` loop (issue 14's example)
  W2-nested the field as two nested loops and an `if` (bench/idioms.py); its text edits change a
            number of the turning branch (100 cubes) and of the still branch (9,900 cubes)

For each, the median over `--edits` edits of (the edit, then `goto_frame` of
the frame shown), each edit a different place and value:
  api       `set_argument` of one number of one statement
  number    `update_source` of the text with that one number retyped (its length changing)
  insert    `update_source` of the text with one statement inserted in the middle
and, in the same run, the median of `--loads` fresh loads of the text, each
with its first realisation (`charli.loads(text)` then `goto_frame`): the
ratio says how many edits a fresh load costs, and the ratio of each median to W2's one-number
text edit of the same run. Goal (W2): every edit <= 20 ms. Also printed: the statements parsed
again and the records rebuilt per edit. Figures are taken with whatever else runs on the machine.

    python bench/edit.py [--edits 21] [--loads 3]
"""

from __future__ import annotations

import argparse
import gc
import os
import statistics
import time

import charli

from update import SPIN, grid_script
from idioms import NESTED

GOAL = 0.020

FLAT = """def field
    for i = 0 to 9999
        if (i % 100 = 0)
            cube(0.8) rotatey({0 at 0 sec linear 360 at 4 sec}) translate(i % 100, 0, floor(i / 100));
        else
            cube(0.8) translate(i % 100, 0, floor(i / 100));
        end;
    end;
end;
field;
"""


def timed(fn) -> float:
    t = time.perf_counter()
    fn()
    return time.perf_counter() - t


def fresh(text: str, frame: int, runs: int) -> float:
    times = []
    for _ in range(runs):
        gc.collect()
        times.append(timed(lambda: charli.loads(text, "bench.charli").goto_frame(frame)))
    return statistics.median(times)


def w2_edits(text: str, n: int, frame: int) -> dict:
    """API, one-number and inserted-statement edits at different places of the unrolled field."""
    lines = text.split("\n")
    results = {"api": [], "number": [], "insert": []}
    parsed, rebuilt = [], []
    k = charli.loads(text, "bench.charli")
    k.goto_frame(frame)
    field = k.node("field")
    for e in range(n):
        item = field.items[(e * 997 + 500) % len(field.items)]
        results["api"].append(timed(lambda: (k.set_argument(item, 0, 0.5 + e / 1000), k.goto_frame(frame))))
    k = charli.loads(text, "bench.charli")
    k.goto_frame(frame)
    current = text
    for e in range(n):
        row = 1 + (e * 997 + 500) % 10_000  # line of the statement (line 0 is `def field`)
        line = lines[row]
        at = line.index("cube(") + len("cube(")
        value = "0.75" if e % 2 == 0 else "0.875"  # another number, of another length, each edit
        edited = lines[:row] + [line[:at] + value + line[line.index(")", at):]] + lines[row + 1:]
        lines = edited
        current = "\n".join(edited)
        done = []
        results["number"].append(timed(lambda: (done.append(k.update_source(current)), k.goto_frame(frame))))
        parsed.append(done[0].statements)
        rebuilt.append(k.stats["records_rebuilt"])
    for e in range(n):
        row = 1 + (e * 991 + 4000) % 10_000
        lines = lines[:row] + [f"    sphere(0.2) translate({e}, 2, 0);"] + lines[row:]
        current = "\n".join(lines)
        results["insert"].append(timed(lambda: (k.update_source(current), k.goto_frame(frame))))
    return {"times": results, "parsed": parsed, "rebuilt": rebuilt, "final": current}


def flat_edits(text: str, n: int, frame: int) -> dict:
    results = {"api": [], "number": [], "insert": []}
    parsed, rebuilt = [], []
    k = charli.loads(text, "bench.charli")
    k.goto_frame(frame)
    loop = k.node("field").items[0]
    still = loop.body[0].orelse[0]  # cube(0.8) translate(...) of the cubes that do not turn
    for e in range(n):
        results["api"].append(timed(lambda: (k.set_argument(still, 0, 0.5 + e / 1000), k.goto_frame(frame))))
    k = charli.loads(text, "bench.charli")
    k.goto_frame(frame)
    current = text
    for e in range(n):
        value = "0.75" if e % 2 == 0 else "0.8"   # (0.8 and 0.75 in turn: each edit changes the text)
        head, tail = current.split("        else\n", 1)
        tail = tail.replace("cube(0.8)" if value == "0.75" else "cube(0.75)", f"cube({value})", 1)
        current = head + "        else\n" + tail
        done = []
        results["number"].append(timed(lambda: (done.append(k.update_source(current)), k.goto_frame(frame))))
        parsed.append(done[0].statements)
        rebuilt.append(k.stats["records_rebuilt"])
    for e in range(n):
        current = current.replace("field;\n", f"sphere(0.2) translate({e}, 2, 0);\nfield;\n", 1)
        results["insert"].append(timed(lambda: (k.update_source(current), k.goto_frame(frame))))
    return {"times": results, "parsed": parsed, "rebuilt": rebuilt, "final": current}


def nested_edits(text: str, n: int, frame: int) -> dict:
    """Text edits of a number in each branch of W2-nested's `if` (the turning cubes' size, then the
    still cubes'), and an API edit of the turning cubes' size."""
    results = {"api": [], "turning": [], "still": []}
    rebuilt = {"turning": [], "still": []}
    parsed = []
    k = charli.loads(text, "bench.charli")
    k.goto_frame(frame)
    branch = k.node("field").items[0].body[0].body[0]
    for e in range(n):
        results["api"].append(timed(lambda: (k.set_argument(branch.then[0], 0, 0.5 + e / 1000),
                                             k.goto_frame(frame))))
    k = charli.loads(text, "bench.charli")
    k.goto_frame(frame)
    current = text
    for kind, marker in (("turning", "cube(%s) rotatey"), ("still", "cube(%s) translate")):
        for e in range(n):
            old, new = ("0.8", "0.75") if e % 2 == 0 else ("0.75", "0.8")
            current = current.replace(marker % old, marker % new, 1)
            done = []
            results[kind].append(timed(lambda: (done.append(k.update_source(current)), k.goto_frame(frame))))
            parsed.append(done[0].statements)
            rebuilt[kind].append(k.stats["records_rebuilt"])
    return {"times": results, "parsed": parsed, "rebuilt": rebuilt["turning"], "rebuilt_still": rebuilt["still"],
            "final": current}


def report(name: str, text: str, out: dict, load: float, baseline: float | None) -> None:
    print(f"{name}: {len(text) / 1e3:.0f} KB; a fresh load with its first realisation: {load * 1e3:.0f} ms")
    for kind, times in out["times"].items():
        med = statistics.median(times)
        goal = f"  (goal <= {GOAL * 1e3:.0f} ms: {'ok' if med <= GOAL else 'MISSED'})" if name == "W2" else ""
        ratio = f"  {med / baseline:6.2f}x W2's number edit" if baseline else ""
        print(f"  {kind:7s} median {med * 1e3:8.2f} ms  max {max(times) * 1e3:8.2f} ms  "
              f"{load / med:7.1f}x a fresh load{ratio}{goal}")
    print(f"  text edits: statements parsed again median {statistics.median(out['parsed']):.0f}, "
          f"records rebuilt median {statistics.median(out['rebuilt']):.0f}"
          + (f" (turning branch; still branch {statistics.median(out['rebuilt_still']):.0f})"
             if "rebuilt_still" in out else ""))


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--edits", type=int, default=21)
    ap.add_argument("--loads", type=int, default=3)
    ap.add_argument("--frame", type=int, default=12)
    args = ap.parse_args()
    assert SPIN in grid_script(100, 2)
    w2 = grid_script()
    out = w2_edits(w2, args.edits, args.frame)
    report("W2", w2, out, fresh(w2, args.frame, args.loads), None)
    baseline = statistics.median(out["times"]["number"])
    out = flat_edits(FLAT, args.edits, args.frame)
    report("W2-flat", FLAT, out, fresh(FLAT, args.frame, args.loads), baseline)
    out = nested_edits(NESTED, args.edits, args.frame)
    report("W2-nested", NESTED, out, fresh(NESTED, args.frame, args.loads), baseline)
    print(f"load average {os.getloadavg()[0]:.2f}")


if __name__ == "__main__":
    main()
