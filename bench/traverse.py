"""Full-traversal throughput and memory per record (issue 3).

Workloads, each realised from scratch (compiled program and caches dropped
before every run, so nothing is carried over from an earlier traversal):
  W1    the H fractal with limit 16: 65,535 lines
  tree  a four-way branching tree with limit 8: 5,461 trunks and 16,384 leaves
  field 10,000 cubes at distinct places in one definition: nothing repeats,
        so this measures the interpreter itself rather than the sharing of
        repeated subtrees that W1 and the tree benefit from

The timed path is the traversal plus the world matrices of every primitive
as `primitives()` yields them to a renderer. Prints the median of the runs
in records per second and the peak memory per record.
Goals: >= 400,000 records/s and <= 400 bytes per record.

    python bench/traverse.py [--runs 5]

Where `povray` is installed it also times POV-Ray parsing the same H
recursion as a `#macro` and prints the ratio; otherwise it says it skipped.
"""

from __future__ import annotations

import argparse
import gc
import re
import shutil
import statistics
import subprocess
import tempfile
import time
import tracemalloc
from pathlib import Path

import charli

H16 = """def H
    line(<-0.5, 0, 0>, <0.5, 0, 0>);
    H scalexyz(0.7) rotatey(90) translatex(-0.5);
    H scalexyz(0.7) rotatey(-90) translatex(0.5);
    limit 16;
end;
H;
"""

TREE8 = """def tree
    def leaf
        colour(0.2, 0.7, 0.2);
        sphere(1.5) translatey(5);
    end;
    def trunk
        colour(0.45, 0.3, 0.15);
        cylinder(0.5, 5) translatey(2.5);
    end;
    if (limit = 0)
        leaf;
    else
        trunk;
        tree scale(0.5, 0.7, 0.5) rotatez(30) rotatey(60) translatey(5);
        tree scale(0.5, 0.7, 0.5) rotatez(45) rotatey(-60) translatey(5);
        tree scale(0.5, 0.7, 0.5) rotatez(45) rotatey(180) translatey(5);
        tree scale(0.4, 0.5, 0.4) rotatez(60) translatey(3.5);
    end;
    limit 8;
end;
tree;
"""


def field_script(n: int = 100) -> str:
    lines = ["def field"]
    for i in range(n):
        for j in range(n):
            lines.append(f"    cube(0.8) translate({i - n / 2}, 0, {j - n / 2});")
    lines += ["end;", "field;"]
    return "\n".join(lines) + "\n"


POV_H = """#version 3.7;
#macro H(Level)
  cylinder {{ <-0.5,0,0>, <0.5,0,0>, 0.01 }}
  #if (Level > 1)
    object {{ union {{ H(Level - 1) }} scale 0.7 rotate <0, 90, 0> translate <-0.5, 0, 0> }}
    object {{ union {{ H(Level - 1) }} scale 0.7 rotate <0, -90, 0> translate <0.5, 0, 0> }}
  #end
#end
camera {{ location <0, 3, -3> look_at <0, 0, 0> }}
union {{ H({levels}) pigment {{ rgb 1 }} }}
"""


def realise(k: charli.Kernel) -> tuple[int, int]:
    """One full traversal, plus every primitive's world matrix as a renderer reads them."""
    k._invalidate()
    r = k.goto_frame(0)
    n = 0
    for _rec, world, _attrs in r.primitives():
        n += world.shape[0] > 0
    return len(r), n


def measure(name: str, text: str, runs: int, expect_prims: int | None) -> None:
    k = charli.loads(text, f"{name}.charli")
    records, prims = realise(k)
    if expect_prims is not None:
        assert prims == expect_prims, (name, prims)
    times = []
    for _ in range(runs):
        gc.collect()
        t0 = time.perf_counter()
        realise(k)
        times.append(time.perf_counter() - t0)
    median = statistics.median(times)
    k._invalidate()
    gc.collect()
    tracemalloc.start()
    base = tracemalloc.get_traced_memory()[0]
    realise(k)
    peak = tracemalloc.get_traced_memory()[1] - base
    tracemalloc.stop()
    print(f"{name:6s} {records:9,d} records {prims:7,d} primitives  median {median * 1e3:8.1f} ms "
          f"-> {records / median:12,.0f} records/s  peak {peak / records:6.0f} bytes/record")
    return median


def povray(runs: int) -> float | None:
    exe = shutil.which("povray")
    if exe is None:
        print("povray: not installed, POV-Ray comparison skipped")
        return None
    with tempfile.TemporaryDirectory() as tmp:
        scene = Path(tmp) / "h.pov"
        scene.write_text(POV_H.format(levels=16))
        parse_times = []
        for _ in range(runs):
            out = subprocess.run([exe, f"+I{scene}", "+W16", "+H16", "-D", "+O" + str(Path(tmp) / "h.png")],
                                 capture_output=True, text=True)
            m = re.search(r"Parse Time:\s+(\d+) hours\s+(\d+) minutes\s+([\d.]+) seconds", out.stderr)
            if m is None:
                print("povray: could not read its parse time; comparison skipped")
                return None
            h, mi, s = m.groups()
            parse_times.append(int(h) * 3600 + int(mi) * 60 + float(s))
    return statistics.median(parse_times)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--runs", type=int, default=5)
    args = ap.parse_args()
    w1 = measure("W1", H16, args.runs, 65535)
    measure("tree", TREE8, args.runs, 5461 + 16384)
    measure("field", field_script(), args.runs, 10000)
    pov = povray(args.runs)
    if pov is not None:
        print(f"POV-Ray parse of H(16): median {pov:.3f} s; Charli W1 is {pov / w1:.1f}x faster")


if __name__ == "__main__":
    main()
