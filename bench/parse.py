"""Parse-plus-resolve throughput and description memory on a generated 5 MB script.

The workload mixes what real scripts hold: nested definitions with parameters
and variables, statements with transforms, attributes and arithmetic, `if`
and `for`, comments, and long interpolation specifications like a baked
controller capture (thousands of `step` cues with six-digit values).

    python bench/parse.py [--mb 5] [--runs 5]

Prints the median of the runs in MB/s and the description's memory as a
multiple of the source size. Goals (issue 2): >= 1.5 MB/s, <= 20x.
"""

from __future__ import annotations

import argparse
import gc
import random
import statistics
import time
import tracemalloc

from charli.kernel.registry import Registry
from charli.lang.load import read_description


def model_block(rng: random.Random, k: int) -> str:
    """A definition with nested ones, parameters, variables, expressions and flow control."""
    a, b = rng.uniform(-5, 5), rng.uniform(0.1, 2)
    return f"""// model {k}: a limb with a nested joint
def limb{k}(len, bend)
    var half = len / 2;
    def joint{k}(angle)
        var s = 0.5 + 0.25 * sin(angle);
        cube(0.3) scale(s, half, s) rotatez(angle) translatey(-half);
        if (angle > 45 & len neq 0)
            sphere(0.2) translatey(-len) colour(0.8, 0.2, {a:.4f});
        else
            cylinder(0.1, len) rotatex(90);
        end;
    end;
    for i = 1 to 3
        joint{k}(bend * i + {b:.3f}) translate({a:.3f}, i * 0.5, -{b:.3f});
    end;
    cube(1) scale(0.4, len, 0.4) translatey(-len / 2) rotatez(bend);
    limit 2;
end;
@@limb{k}({b:.3f}, {{ 0 at 0 sec ease {a:.2f} at 2 sec spline 45 at frame 72 }}) translatex({a:.3f});
"""


def capture_block(rng: random.Random, k: int, cues: int) -> str:
    """A baked capture: one variable driven by thousands of per-frame step cues."""
    parts = [f"{rng.uniform(-90, 90):.6f} at frame 0"]
    for f in range(1, cues):
        parts.append(f"step {rng.uniform(-90, 90):.6f} at frame {f}")
    body = "\n    ".join(parts)
    return f"""def captured{k}(angle)
    cube(1) rotatey(angle);
end;
@@captured{k}({{
    {body}
}});
"""


def generate(target_bytes: int, seed: int = 1) -> str:
    rng = random.Random(seed)
    chunks: list[str] = []
    size = k = 0
    while size < target_bytes:
        block = capture_block(rng, k, 3000) if k % 4 == 3 else model_block(rng, k)
        chunks.append(block)
        size += len(block)
        k += 1
    # definitions come before statements: split each block at its instancing statement
    defs, stmts = [], []
    for block in chunks:
        d, st = block.split("@@", 1)
        defs.append(d)
        stmts.append(st)
    return "".join(defs) + "".join(stmts)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--mb", type=float, default=5.0)
    ap.add_argument("--runs", type=int, default=5)
    args = ap.parse_args()
    text = generate(int(args.mb * 1_000_000))
    mb = len(text.encode()) / 1e6
    registry = Registry.default()
    read_description(generate(20000), "warm-up", registry)

    times = []
    for _ in range(args.runs):
        gc.collect()
        t0 = time.perf_counter()
        description = read_description(text, "bench.charli", registry)
        times.append(time.perf_counter() - t0)
        del description
    median = statistics.median(times)

    gc.collect()
    tracemalloc.start()
    before = tracemalloc.get_traced_memory()[0]
    description = read_description(text, "bench.charli", registry)
    gc.collect()
    held = tracemalloc.get_traced_memory()[0] - before
    tracemalloc.stop()
    del description

    print(f"script: {mb:.2f} MB, {text.count(chr(10)):,} lines")
    print(f"parse + resolve: median {median:.3f} s of {args.runs} runs "
          f"(min {min(times):.3f}, max {max(times):.3f}) -> {mb / median:.2f} MB/s  (goal >= 1.5)")
    print(f"description memory: {held / 1e6:.1f} MB = {held / len(text.encode()):.1f}x the source "
          f"(goal <= 20x; the source text itself is kept for diagnostics and counted)")


if __name__ == "__main__":
    main()
