"""The W2 field written the ways people write it (issue 14, point 2): unrolled, with loops, with a model.

Each workload has 10,000 cubes on a 100 x 100 grid with the same 100 of them
turning: those at (x, z) with x % 10 = 5 and z % 10 = 5, by
rotatey({0 at 0 sec linear 360 at 100/24 sec}) except in W2-expr.

  W2         the unrolled field of bench/update.py: 10,000 statements (the baseline)
  W2-nested  for j ... for i ... if (i % 10 = 5 & j % 10 = 5) <turning cube> else <still cube> end
  W2-flat    one loop of 10,000 iterations, the grid position computed from i
  W2-model   def tile(i, j, spin) ... end, called from the loops with spin an interpolation
             for the turning cubes and 0 for the others
  W2-expr    every cube rotatey(time * 90 * (i % 10 = 5 & j % 10 = 5)): statically every cube
             varies, but only 100 values change

and idiomatic variants beyond the five (reported, without goals):
  W2-rec     a loop inside a recursive model: the rows split in halves down to one row (a loop of
             100 cubes), seven levels deep
  W2-acc     one loop with `var` accumulators for the grid position (x = x + 1; if (x = 50) ...)
  W2-bound   the nested loops with an animated bound: a row of cubes appears every frame
  W2-cond    the nested loops with an `if` on time: 100 cubes appear over the run

For each it prints the median per-frame update over `--frames` frames
(goto_frame on a kernel that keeps its caches), the records rebuilt and the
primitives the change report names per frame (medians), and the median full
traversal (a traversal with empty caches over the same compiled program, as
bench/update.py times it), with ratios against W2 of the same run. Goals:
W2-nested, W2-flat and W2-model update in <= 2x W2's update, with <= 3
records rebuilt per turning cube; W2-expr updates in <= 10 ms a frame, its
change report naming only the 100 cubes that changed; every one of the five
traverses in full in <= 1.2x W2's full traversal.

    python bench/idioms.py [--frames 100] [--fulls 25] [--only W2,W2-expr] [--clock wall|cpu]

The workloads are timed in turns — frame f of each, then frame f + 1 of
each; a full traversal of each, then another, each round starting at the
next workload — so that the load of a shared machine weighs on all of them
alike and the ratios hold; 25 full traversals each (a median that moved by
a tenth from run to run with 9 on a loaded machine). As bench/update.py
does, the objects that exist after the first frame are moved out of the
collector's sight (`gc.freeze()`) while they are timed.
"""

from __future__ import annotations

import argparse
import gc
import statistics
import time

import charli
from charli.kernel.fragments import Instant
from charli.kernel.traverse import Traversal

SPIN = "{0 at 0 sec linear 360 at 100/24 sec}"
TURNING = 100


def w2() -> str:
    lines = ["def field"]
    for z in range(100):
        for x in range(100):
            spin = f" rotatey({SPIN})" if x % 10 == 5 and z % 10 == 5 else ""
            lines.append(f"    cube(0.8){spin} translate({x - 50}, 0, {z - 50});")
    return "\n".join(lines + ["end;", "field;"]) + "\n"


NESTED = f"""def field
    for j = 0 to 99
        for i = 0 to 99
            if (i % 10 = 5 & j % 10 = 5)
                cube(0.8) rotatey({SPIN}) translate(i - 50, 0, j - 50);
            else
                cube(0.8) translate(i - 50, 0, j - 50);
            end;
        end;
    end;
end;
field;
"""

FLAT = f"""def field
    for i = 0 to 9999
        if (i % 10 = 5 & floor(i / 100) % 10 = 5)
            cube(0.8) rotatey({SPIN}) translate(i % 100 - 50, 0, floor(i / 100) - 50);
        else
            cube(0.8) translate(i % 100 - 50, 0, floor(i / 100) - 50);
        end;
    end;
end;
field;
"""

MODEL = f"""def tile(i, j, spin)
    cube(0.8) rotatey(spin) translate(i - 50, 0, j - 50);
end;
def field
    for j = 0 to 99
        for i = 0 to 99
            if (i % 10 = 5 & j % 10 = 5)
                tile(i, j, {SPIN});
            else
                tile(i, j, 0);
            end;
        end;
    end;
end;
field;
"""

EXPR = """def field
    for j = 0 to 99
        for i = 0 to 99
            cube(0.8) rotatey(time * 90 * (i % 10 = 5 & j % 10 = 5)) translate(i - 50, 0, j - 50);
        end;
    end;
end;
field;
"""

REC = f"""def rows(j0, n)
    if (n = 1)
        for i = 0 to 99
            if (i % 10 = 5 & j0 % 10 = 5)
                cube(0.8) rotatey({SPIN}) translate(i - 50, 0, j0 - 50);
            else
                cube(0.8) translate(i - 50, 0, j0 - 50);
            end;
        end;
    else
        rows(j0, floor(n / 2));
        rows(j0 + floor(n / 2), n - floor(n / 2));
    end;
    limit 8;
end;
rows(0, 100);
"""

ACC = f"""def field
    var x = 0;
    var z = 0;
    for n = 1 to 10000
        if (x % 10 = 5 & z % 10 = 5)
            cube(0.8) rotatey({SPIN}) translate(x - 50, 0, z - 50);
        else
            cube(0.8) translate(x - 50, 0, z - 50);
        end;
        x = x + 1;
        if (x = 100)
            x = 0;
            z = z + 1;
        end;
    end;
end;
field;
"""

BOUND = NESTED.replace("for j = 0 to 99", "for j = 0 to {0 at 0 sec linear 99 at 99/24 sec}")
COND = NESTED.replace("""            if (i % 10 = 5 & j % 10 = 5)
                cube(0.8) rotatey""", """            if (i % 10 = 5 & j % 10 = 5)
                if (time * 24 > i + j)
                    cube(0.8) translatey(1) translate(i - 50, 0, j - 50);
                end;
                cube(0.8) rotatey""")

WORKLOADS = [("W2", w2()), ("W2-nested", NESTED), ("W2-flat", FLAT), ("W2-model", MODEL), ("W2-expr", EXPR),
             ("W2-rec", REC), ("W2-acc", ACC), ("W2-bound", BOUND), ("W2-cond", COND)]
GOALS = {"W2-nested", "W2-flat", "W2-model", "W2-expr"}


def measure(workloads: list, frames: int, fulls: int, clock=time.perf_counter) -> list[dict]:
    """Update and full-traversal figures of each workload, timed in turns (frame by frame, traversal
    by traversal) so that the load of the machine weighs on all of them alike."""
    kernels = []
    for name, text in workloads:
        k = charli.loads(text, f"{name}.charli")
        k.goto_frame(0)
        kernels.append(k)
    rows = [{"name": name, "updates": [], "rebuilt": [], "named": [], "patched": 0, "fulls": []}
            for name, _ in workloads]
    gc.collect()
    gc.freeze()
    try:
        for f in range(1, frames + 1):
            for k, row in zip(kernels, rows):
                t = clock()
                r = k.goto_frame(f)
                row["updates"].append(clock() - t)
                row["rebuilt"].append(k.stats["records_rebuilt"])
                row["patched"] += k.stats["patched"]
                changes = r.changes
                row["named"].append(len(changes.dirtied) + len(changes.added))
        pairs = list(zip(kernels, rows))
        for n in range(fulls):
            f = 1 + (n * frames) // max(1, fulls)
            turn = n % len(pairs)  # (each round starts at another workload: none is always timed first)
            for k, row in pairs[turn:] + pairs[:turn]:
                fresh = Traversal(k._program, k.settings)
                t = clock()
                fresh.run(Instant.at_frame(f, k.settings.fps))
                row["fulls"].append(clock() - t)
                del fresh
    finally:
        gc.unfreeze()
    for k, row in zip(kernels, rows):
        row.update(records=len(k.realisation), update=statistics.median(row["updates"]), max=max(row["updates"]),
                   full=statistics.median(row["fulls"]), frames=frames)
        row["rebuilt"] = statistics.median(row["rebuilt"])
        row["named"] = statistics.median(row["named"])
    return rows


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--frames", type=int, default=100)
    ap.add_argument("--fulls", type=int, default=25, help="full traversals timed per workload (median)")
    ap.add_argument("--only", default="", help="comma-separated workload names (W2 always runs)")
    ap.add_argument("--clock", choices=("wall", "cpu"), default="wall",
                    help="wall-clock time, or the process's CPU time (what other sessions' load does not inflate)")
    args = ap.parse_args()
    clock = time.perf_counter if args.clock == "wall" else time.process_time
    only = {"W2", *filter(None, args.only.split(","))} if args.only else None
    rows = measure([(name, text) for name, text in WORKLOADS if only is None or name in only],
                   args.frames, args.fulls, clock)
    print(f"{args.clock} clock, {args.frames} frames, {args.fulls} full traversals each")
    base = rows[0]
    print(f"{'workload':10s} {'records':>8s} | {'full ms':>8s} {'/W2':>5s} | {'update ms':>9s} {'/W2':>6s} "
          f"{'max ms':>7s} {'patched':>7s} | {'rebuilt':>7s} {'/turning':>8s} {'named':>6s} | goals")
    failed = []
    for r in rows:
        full_ratio, up_ratio = r["full"] / base["full"], r["update"] / base["update"]
        goals = []
        if r["name"] in GOALS:
            goals.append(("full<=1.2x", full_ratio <= 1.2))
            if r["name"] == "W2-expr":
                goals += [("update<=10ms", r["update"] <= 0.010), ("names 100", r["named"] == TURNING)]
            else:
                goals += [("update<=2x", up_ratio <= 2.0), ("rebuilt<=3/turning", r["rebuilt"] <= 3 * TURNING)]
        failed += [f"{r['name']} {g}" for g, ok in goals if not ok]
        print(f"{r['name']:10s} {r['records']:8d} | {r['full'] * 1e3:8.1f} {full_ratio:5.2f} | "
              f"{r['update'] * 1e3:9.3f} {up_ratio:6.2f} {r['max'] * 1e3:7.2f} {r['patched']:4d}/{r['frames']:<3d}| "
              f"{r['rebuilt']:7.0f} {r['rebuilt'] / TURNING:8.2f} {r['named']:6.0f} | "
              + " ".join(f"{g} {'ok' if ok else 'MISSED'}" for g, ok in goals))
    print("all goals met" if not failed else "goals missed: " + "; ".join(failed))


if __name__ == "__main__":
    main()
