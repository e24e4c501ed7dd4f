"""Reading scripts: parse, and load end to end, in MB of source a second (issue 2; issue 14, point 3).

Scripts:
  mixed     a generated script (`--mb`, 5 MB) of what real scripts hold: nested
            definitions with parameters and variables, statements with transforms,
            attributes and arithmetic, `if` and `for`, comments, and now and then a
            baked capture (a variable driven by 3,000 `step` cues)
  tracks    the same size, half its bytes long tracks: baked captures as `charli bake`
            writes them (linear cues at frames, 17-digit values), read through `choose`
  W2        the 10,000-cube field of bench/update.py (390 KB)
  baked/*   `charli bake` of each of examples/motion/* at its default range

For each, the median of `--runs` runs of
  parse     parse and resolve (`read_description`: the scene description)
  load      what `charli.loads` does before the first realisation: parse, resolve, compile (the
            Python code of each generated expression function is compiled when it is first
            called, `charli.kernel.codegen.lazy`: a function the traversal never calls costs nothing)
  +frame 0  load and then realise frame 0, the time to the first realisation (what the lazily
            compiled functions cost shows here, not in `load`)
Goals: parse >= 1.5 MB/s (mixed); load >= 2 MB/s (W2 and every baked example).
Also: the description's memory as a multiple of the source (mixed; goal <= 20x),
and one call of a 6,000-cue track's compiled expression (goal <= 5 us), with the
binary search it rests on timed both ways: `bisect` on a list and
`numpy.searchsorted` (the faster is the one `charli.motion.table` uses).
The baseline: POV-Ray (when installed) reading the W2 scene as `charli export`
writes it and tracing one pixel, a whole process, its CPU time beside the CPU
time of W2's load, and their ratio (the issue's POV-Ray parses W2 in 0.18 s).

    python bench/parse.py [--mb 5] [--runs 5] [--no-baked] [--clock wall|cpu]
"""

from __future__ import annotations

import argparse
import gc
import random
import resource
import statistics
import sys
import time
import timeit
import tracemalloc
from bisect import bisect_right
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))
sys.path.insert(0, str(ROOT / "bench"))

import charli  # noqa: E402
from charli.kernel.registry import Registry  # noqa: E402
from charli.lang.load import read_description  # noqa: E402

from update import grid_script  # noqa: E402  (the W2 field)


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


def baked_block(rng: random.Random, k: int, items: int = 8, frames: int = 240) -> str:
    """A flock baked as `charli bake` writes it: per item a track of linear cues at the frames a
    reduction kept, read through `choose`."""
    tracks = []
    for _ in range(items):
        frame, value, cues = 0, rng.uniform(-5, 5), []
        while frame <= frames:
            cues.append(f"{'linear ' if cues else ''}{value!r} at frame {frame}")
            frame += rng.choice((1, 1, 1, 2, 3))
            value += rng.uniform(-0.2, 0.2)
        tracks.append("{\n            " + "\n            ".join(cues) + "\n        }")
    return f"""def flyer{k}
    cone(0.08, 0.3) rotatez(-90);
end;
@@for i = 1 to {items}
    flyer{k} translatex(choose(i, {", ".join(tracks)}));
end;
"""


def generate(target_bytes: int, seed: int = 1, tracks: bool = False) -> str:
    """The mixed script; with `tracks`, half its bytes are baked tracks."""
    rng = random.Random(seed)
    chunks: list[str] = []
    size = k = 0
    baked = 0
    while size < target_bytes:
        if tracks and baked < size / 2:
            block = baked_block(rng, k)
            baked += len(block)
        else:
            block = capture_block(rng, k, 3000) if k % 4 == 3 and not tracks else model_block(rng, k)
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


def baked_examples(out: Path) -> dict[str, str]:
    """`charli bake` of each of examples/motion/* at its default range (made once, kept in `out`)."""
    from charli.motion.bake import TOLERANCE, bake
    from charli.render.loop import animation_frames

    out.mkdir(parents=True, exist_ok=True)
    texts = {}
    for path in sorted((ROOT / "examples" / "motion").glob("*.charli")):
        target = out / path.name
        if not target.exists() or target.stat().st_mtime < path.stat().st_mtime:
            k = charli.load(path)
            text, _ = bake(k, animation_frames(k), TOLERANCE)
            target.write_text(text)
        texts[f"baked/{path.stem}"] = target.read_text()
    return texts


def povray_parse(text: str, out: Path, runs: int) -> float | None:
    """Median CPU time (user + system) of POV-Ray reading the W2 scene as `charli export` writes it and tracing one
    pixel (its parse, the baseline the issue names), or None without povray."""
    import shutil
    import subprocess

    from charli.export.pov import write

    exe = shutil.which("povray")
    if exe is None:
        return None
    out.mkdir(parents=True, exist_ok=True)
    pov = out / "W2.pov"
    write(charli.loads(text, "W2.charli"), str(pov), range(0, 1))
    cmd = [exe, f"+I{pov}", "+W1", "+H1", "-D", "-F", "-GA"]
    times = []
    for _ in range(runs):
        before = resource.getrusage(resource.RUSAGE_CHILDREN)
        subprocess.run(cmd, capture_output=True, check=True)
        after = resource.getrusage(resource.RUSAGE_CHILDREN)
        times.append(after.ru_utime + after.ru_stime - before.ru_utime - before.ru_stime)
    return statistics.median(times)


def median_time(fn, runs: int, clock=time.perf_counter) -> float:
    """The median time of one call of `fn` over `runs` runs; a run of a call that takes under 20 ms
    (a baked example loads in about a millisecond) times as many calls as take 20 ms, and counts
    their mean, so that the clock's granularity and one preemption weigh little."""
    t = clock()
    fn()
    reps = max(1, min(200, int(0.02 / max(clock() - t, 1e-6))))
    times = []
    for _ in range(runs):
        gc.collect()
        t = clock()
        for _ in range(reps):
            kept = fn()
            del kept
        times.append((clock() - t) / reps)
    return statistics.median(times)


def track_call() -> tuple[float, float, float]:
    """(µs a call of a 6,000-cue track's compiled expression, µs a bisect, µs a searchsorted)."""
    from charli.kernel.codegen import ExprCompiler

    rng = random.Random(3)
    values = [rng.uniform(-90, 90) for _ in range(6000)]
    cues = " ".join(f"{'linear ' if i else ''}{v!r} at frame {i}" for i, v in enumerate(values))
    k = charli.loads("var x = 0;\nx = {" + cues + "};\ncube(1) rotatey(x);")
    track = k.description.root.items[0].value
    program = k._program
    fn = program.ec.scalar(track, k.description.root)

    class Instant:
        time = 0.0
        frame = 0.0

    instants = []
    for _ in range(1000):
        c = Instant()
        c.time = rng.uniform(0, 6000 / 24)
        instants.append(c)
    n = 20
    call = timeit.timeit(lambda: [fn(None, c) for c in instants], number=n) / n / len(instants)
    empty = timeit.timeit(lambda: [None for c in instants], number=n) / n / len(instants)
    times = sorted(rng.uniform(0, 250) for _ in range(6000))
    arr = np.array(times)
    ts = [c.time for c in instants]
    bis = timeit.timeit(lambda: [bisect_right(times, t) for t in ts], number=n) / n / len(ts)
    ss = timeit.timeit(lambda: [arr.searchsorted(t, "right") for t in ts], number=n) / n / len(ts)
    assert isinstance(ExprCompiler, type)
    return (call - empty) * 1e6, (bis - empty) * 1e6, (ss - empty) * 1e6


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--mb", type=float, default=5.0)
    ap.add_argument("--runs", type=int, default=5)
    ap.add_argument("--clock", choices=("wall", "cpu"), default="wall",
                    help="wall-clock time, or the process's CPU time (what other sessions' load inflates least)")
    ap.add_argument("--no-baked", action="store_true", help="leave out the baked examples")
    ap.add_argument("--out", default="out/parse")
    args = ap.parse_args()
    clock = time.perf_counter if args.clock == "wall" else time.process_time
    registry = Registry.default()
    scripts = {"mixed": generate(int(args.mb * 1_000_000)),
               "tracks": generate(int(args.mb * 1_000_000), tracks=True),
               "W2": grid_script()}
    if not args.no_baked:
        scripts.update(baked_examples(Path(args.out)))
    read_description(generate(20000), "warm-up", registry)
    charli.loads(generate(20000), registry=registry)

    print(f"{'script':16s} {'MB':>6s} {'parse s':>8s} {'MB/s':>6s} {'load s':>8s} {'MB/s':>6s} "
          f"{'+frame 0':>8s}  goal")
    for name, text in scripts.items():
        mb = len(text.encode()) / 1e6
        parse = median_time(lambda: read_description(text, "bench.charli", registry), args.runs, clock)
        load = median_time(lambda: charli.loads(text, "bench.charli", registry=registry), args.runs, clock)
        first = median_time(lambda: charli.loads(text, "bench.charli", registry=registry).goto_frame(0),
                            args.runs, clock) if name != "mixed" and name != "tracks" else float("nan")
        goal = ""
        if name == "mixed":
            goal = f"parse >= 1.5: {'ok' if mb / parse >= 1.5 else 'MISSED'}"
        elif name == "W2" or name.startswith("baked/"):
            goal = f"load >= 2: {'ok' if mb / load >= 2 else 'MISSED'}"
        print(f"{name:16s} {mb:6.2f} {parse:8.3f} {mb / parse:6.2f} {load:8.3f} {mb / load:6.2f} "
              f"{first:8.3f}  {goal}")

    pov = povray_parse(scripts["W2"], Path(args.out), args.runs)
    w2 = median_time(lambda: charli.loads(scripts["W2"], "bench.charli", registry=registry), args.runs,
                     time.process_time)
    if pov is not None:  # (CPU times, measured one after the other: what other sessions' load inflates least)
        print(f"W2, CPU time: POV-Ray reads it (as exported) and traces a pixel in {pov:.3f} s; Charli "
              f"loads it in {w2:.3f} s = {w2 / pov:.2f}x POV-Ray's")
    text = scripts["mixed"]
    gc.collect()
    tracemalloc.start()
    before = tracemalloc.get_traced_memory()[0]
    description = read_description(text, "bench.charli", registry)
    gc.collect()
    held = tracemalloc.get_traced_memory()[0] - before
    tracemalloc.stop()
    del description
    print(f"description memory (mixed): {held / 1e6:.1f} MB = {held / len(text.encode()):.1f}x the source "
          f"(goal <= 20x; the source text itself is kept for diagnostics and counted)")
    call, bis, ss = track_call()
    print(f"a 6,000-cue track: {call:.2f} us a call (goal <= 5); its search alone: bisect {bis:.2f} us, "
          f"numpy.searchsorted {ss:.2f} us")


if __name__ == "__main__":
    main()
