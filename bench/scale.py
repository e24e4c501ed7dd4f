"""Charli at a million records (issue 9, point 5): load, realise, update and render on this machine.

Scenes (--scenes):
  text      issue 15, point 6: a 10 MB script of plain statements (the W2 field at 500 x 500,
            250,000 cubes) through the kernel and through the studio's path: see `child_text`
  H         H19: the H fractal with limit 19: 524,287 lines, 3,145,719 records (static)
  field     F700: a 700 x 700 field of cubes in one definition, every hundredth turning with
            rotatey({0 at 0 sec linear 360 at 100/24 sec}) — the W2 field of
            bench/update.py at 700 x 700: 490,000 cubes (4,900 turning, 1%), 1,964,902 records

Each scene runs in a fresh process (one at a time, so that one scene's memory
does not count for the next) and prints:
- load: parse, resolve and compile the script;
- full traversal: the median of `--runs` traversals with empty caches over the
  compiled program (as bench/update.py measures it), in records per second
  (goal >= 400,000), and the kernel's first realisation;
- memory per record, all included (the script's text, the description, the
  compiled program, the caches, the realisation and the attributes of every
  primitive): the growth of the process's resident memory from before loading
  to after the first realisation, and the same after the update frames,
  divided by the records (goal <= 1 KB); and, in another fresh process, the
  peak of the memory Python allocated (tracemalloc) over the same steps;
- update: the median (and max) of `--frames` frames of `goto_frame` on the warm
  kernel (goal <= 20 ms for the field's 1% animated), with the records rebuilt
  and the statements patched in batches per frame;
- render: the gl renderer at 1280x720 (4x MSAA): the first frame (which lays
  out the batches and uploads the geometry), written to OUT/NAME.png; then the
  median of `--render-frames` frames, each an update and a picture (prepare on
  the CPU, then draw and read back), with a camera held for the run as
  `charli render` holds it.

As bench/update.py does, each process moves what exists after the first
realisation out of the garbage collector's sight (`gc.freeze()`) before it
times updates; traversals pause the collector themselves.

    python bench/scale.py [--scenes H,field] [--runs 3] [--frames 48] [--render-frames 5]
                          [--side 700] [--limit 19] [--out out/scale] [--no-render] [--no-tracemalloc]

The tree the script sits in is the one measured (its folder's parent comes
first on sys.path).
"""

from __future__ import annotations

import argparse
import gc
import json
import os
import statistics
import subprocess
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

import charli  # noqa: E402
from charli.kernel.fragments import Instant  # noqa: E402
from charli.kernel.traverse import Traversal  # noqa: E402

from update import grid_script  # noqa: E402  (the W2 field of bench/update.py)

GOAL_RATE = 400_000       # records per second, full traversal
GOAL_BYTES = 1024         # per record, all included
GOAL_UPDATE = 0.020       # seconds per frame, the 1%-animated field
GOAL_TEXT = 30            # peak memory, as a multiple of the script's size (issue 15, point 6)


def h_script(limit: int) -> str:
    return ("def H\n    line(<-0.5, 0, 0>, <0.5, 0, 0>);\n"
            "    H scalexyz(0.7) rotatey(90) translatex(-0.5);\n"
            "    H scalexyz(0.7) rotatey(-90) translatex(0.5);\n"
            f"    limit {limit};\nend;\nH;\n")


def scene_text(name: str, args) -> tuple[str, str]:
    """(script, description) of a scene."""
    if name == "H":
        return h_script(args.limit), f"H{args.limit}: the H fractal, limit {args.limit}"
    if name == "field":
        n = args.side
        return grid_script(100, n), f"F{n}: {n} x {n} cubes, 1% turning"
    raise SystemExit(f"unknown scene {name!r} (H, field)")


def peak_rss() -> int:
    """The process's largest resident memory so far, in bytes."""
    import resource

    return resource.getrusage(resource.RUSAGE_SELF).ru_maxrss * 1024


def rss() -> int:
    """The process's resident memory in bytes (Linux /proc; elsewhere its peak, from getrusage)."""
    try:
        with open("/proc/self/statm") as f:
            return int(f.read().split()[1]) * os.sysconf("SC_PAGE_SIZE")
    except OSError:
        import resource

        return resource.getrusage(resource.RUSAGE_SELF).ru_maxrss * 1024


# ------------------------------------------------------------------ one scene, in a child process
def child_memory(name: str, args) -> dict:
    """tracemalloc's peak over load, first realisation and update frames."""
    import tracemalloc

    text, _ = scene_text(name, args)
    tracemalloc.start()
    k = charli.loads(text, f"{name}.charli")
    r = k.goto_frame(0)
    r.attributes()
    records = len(r)
    after_first = tracemalloc.get_traced_memory()
    for f in range(1, min(args.frames, 12) + 1):
        k.goto_frame(f)
    current, peak = tracemalloc.get_traced_memory()
    tracemalloc.stop()
    return {"records": records, "traced_first": after_first[0], "traced": current, "traced_peak": peak}


def child_scene(name: str, args) -> dict:
    text, _ = scene_text(name, args)
    out: dict = {}
    gc.collect()
    rss0 = rss()
    t = time.perf_counter()
    k = charli.loads(text, f"{name}.charli")
    out["load"] = time.perf_counter() - t
    t, c = time.perf_counter(), time.process_time()
    r = k.goto_frame(0)
    out["first"], out["first_cpu"] = time.perf_counter() - t, time.process_time() - c
    t = time.perf_counter()
    r.attributes()
    out["attributes"] = time.perf_counter() - t
    out["records"], out["prims"] = len(r), len(r.prims)
    gc.collect()
    out["rss_first"] = rss() - rss0
    gc.freeze()
    updates, rebuilt, batched, patched = [], [], [], 0
    cpu = []
    for f in range(1, args.frames + 1):
        t, c = time.perf_counter(), time.process_time()
        k.goto_frame(f)
        updates.append(time.perf_counter() - t)
        cpu.append(time.process_time() - c)
        rebuilt.append(k.stats["records_rebuilt"])
        batched.append(k.stats.get("statements_batched", 0))
        patched += k.stats["patched"]
    out.update(updates=updates, updates_cpu=cpu, rebuilt=rebuilt, batched=batched, patched=patched)
    gc.unfreeze()
    gc.collect()
    out["rss_updated"] = rss() - rss0
    # full traversals with empty caches over the compiled program (after the memory is read:
    # what they free is not all given back to the system)
    program, settings = k._program, k.settings
    fulls, fulls_cpu = [], []
    for _ in range(args.runs):
        fresh = Traversal(program, settings)
        gc.collect()
        t, c = time.perf_counter(), time.process_time()
        fresh.run(Instant(0.0, 0))
        fulls.append(time.perf_counter() - t)
        fulls_cpu.append(time.process_time() - c)
        del fresh
    out["full"], out["full_cpu"] = fulls, fulls_cpu
    if args.render:
        out.update(child_render(name, k, args))
        out["rss_rendered"] = rss() - rss0
    return out


def child_render(name: str, k, args) -> dict:
    from charli.render.gl import GLRenderer
    from charli.render.loop import hold_camera
    from charli.render.video import sink_for

    size = (1280, 720)
    frames = range(0, args.render_frames + 1)
    t = time.perf_counter()
    camera = hold_camera(k, frames, size)
    held = time.perf_counter() - t
    out: dict = {"hold_camera": held}
    os.makedirs(args.out, exist_ok=True)
    png = os.path.join(args.out, f"{name}.png")
    with GLRenderer(size=size, camera=camera) as gl:
        r = k.goto_frame(0)
        t = time.perf_counter()
        pixels = gl.render(r)
        out["render_first"] = time.perf_counter() - t
        with sink_for(png, k.fps, size) as sink:
            sink.write(0, pixels)
        out["png"] = png
        out["drawn"] = int((pixels != pixels[0, 0]).any(axis=2).sum())
        gc.collect()
        gc.freeze()
        per, prepare, draw, update = [], [], [], []
        for f in frames[1:]:
            t0 = time.perf_counter()
            r = k.goto_frame(f)
            t1 = time.perf_counter()
            job = gl.prepare(r)
            t2 = time.perf_counter()
            gl.submit(job)
            gl.fetch()
            t3 = time.perf_counter()
            per.append(t3 - t0)
            update.append(t1 - t0)
            prepare.append(t2 - t1)
            draw.append(t3 - t2)
        gc.unfreeze()
        out.update(render_frame=per, render_update=update, render_prepare=prepare, render_draw=draw,
                   render_stats=dict(gl.stats))
    return out


# ------------------------------------------------------------------ a 10 MB script, in a child process
def child_text(path: str, args) -> dict:
    """Memory and time of a big script of plain statements, `path` being "kernel" or "studio".

    kernel: `charli.loads` and the first realisation; then a one-number edit as text
    (`Kernel.update_source`) and its realisation; then the kernel dropped.
    studio: the studio's view of a buffer (`SceneView.load`: a kernel, its realisation cast for
    drawing) and its first scene packet; then the same edit applied as the studio applies a new
    buffer; then the view dropped.
    Peak is the process's largest resident memory above what it held before the script was
    made; kept, what it holds above that after each step (after a collection and handing the C
    heap's free pages back: `charli.kernel.collector.give_back`).
    """
    from charli.kernel.collector import give_back

    text = grid_script(100, args.text_side)
    size = len(text.encode())
    at = text.index("cube(0.8) translate(", len(text) // 2) + len("cube(")
    edited = text[:at] + "0.75" + text[at + 3:]
    out: dict = {"bytes": size, "statements": args.text_side ** 2}

    def kept() -> int:
        gc.collect()
        give_back()
        return rss() - rss0

    small = grid_script(100, 100)  # a 0.4 MB script of the same kind: does the time follow the size?
    t = time.perf_counter()
    warm = charli.loads(small, "small.charli")
    warm.goto_frame(0)
    out["small_seconds"], out["small_bytes"] = time.perf_counter() - t, len(small.encode())
    del warm
    gc.collect()
    give_back()
    rss0 = rss()
    peak0 = peak_rss()
    t = time.perf_counter()
    if path == "kernel":
        k = charli.loads(text, "text.charli")
        k.goto_frame(0)
        out["load"] = time.perf_counter() - t
        out["peak_load"] = peak_rss() - rss0
        out["kept_load"] = kept()
        t = time.perf_counter()
        k.update_source(edited)
        k.goto_frame(0)
        out["edit"] = time.perf_counter() - t
        out["kept_edit"] = kept()
        del k
    else:
        from charli.studio.view import SceneView

        view = SceneView(str(Path(args.out) / "text.charli"))
        problems = view.load(text)
        assert not problems, problems
        view.sync()
        out["load"] = time.perf_counter() - t
        out["peak_load"] = peak_rss() - rss0
        out["kept_load"] = kept()
        t = time.perf_counter()
        problems = view.load(edited)  # (what the studio does with a new buffer)
        assert not problems, problems
        view.sync()
        out["edit"] = time.perf_counter() - t
        out["kept_edit"] = kept()
        del view
    out["peak"] = peak_rss() - rss0
    out["peak_before"] = max(0, peak0 - rss0)
    out["kept_after"] = kept()
    return out


def report_text(got: dict) -> None:
    size = got["bytes"]
    mb = size / 1e6

    def x(v: int) -> str:
        return f"{v / 1e6:,.0f} MB = {v / size:.1f}x"

    speed = (got["small_seconds"] / got["small_bytes"]) * size
    print(f"  {got['path']}: load and first realisation {got['load']:.1f} s ({mb / got['load']:.2f} MB/s; "
          f"{got['load'] / speed:.2f}x what a 0.4 MB script of the same kind takes for its size); "
          f"peak {x(got['peak_load'])} ({verdict(got['peak_load'] <= GOAL_TEXT * size)} <= {GOAL_TEXT}x); "
          f"kept {x(got['kept_load'])}")
    print(f"  {got['path']}: a one-number edit of the text {got['edit']:.2f} s; peak over both {x(got['peak'])} "
          f"({verdict(got['peak'] <= GOAL_TEXT * size)}); kept after it {x(got['kept_edit'])}; "
          f"after dropping it all {x(got['kept_after'])}")


# ------------------------------------------------------------------ the parent: run and print
def spawn(mode: str, name: str, argv: list[str]) -> dict:
    cmd = [sys.executable, str(Path(__file__).resolve()), f"--{mode}", name, *argv]
    proc = subprocess.run(cmd, capture_output=True, text=True)
    if proc.returncode != 0:
        sys.stderr.write(proc.stderr)
        raise SystemExit(f"{name}: the {mode} run failed")
    return json.loads(proc.stdout.strip().splitlines()[-1])


def verdict(ok: bool) -> str:
    return "meets" if ok else "MISSES"


def report(name: str, what: str, got: dict, mem: dict | None) -> None:
    rec, prims = got["records"], got["prims"]
    full = statistics.median(got["full"])
    rate = rec / full
    print(f"{what} — {rec:,} records, {prims:,} primitives")
    print(f"  load (parse, resolve, compile) {got['load']:6.2f} s; attributes of every primitive "
          f"{got['attributes'] * 1e3:.0f} ms")
    print(f"  full traversal, median of {len(got['full'])} with empty caches: {full:.2f} s -> {rate:,.0f} records/s "
          f"({verdict(rate >= GOAL_RATE)} >= {GOAL_RATE:,}; CPU {statistics.median(got['full_cpu']):.2f} s); "
          f"the kernel's first realisation (which also checks the constant parameters once) "
          f"{got['first']:.2f} s -> {rec / got['first']:,.0f} records/s (CPU {got['first_cpu']:.2f} s)")
    per = got["rss_first"] / rec
    print(f"  memory, RSS growth: {got['rss_first'] / 1e6:,.0f} MB after the first realisation = {per:.0f} B/record "
          f"({got['rss_first'] / prims:.0f} B/primitive; {verdict(per <= GOAL_BYTES)} <= {GOAL_BYTES}); "
          f"{got['rss_updated'] / rec:.0f} B/record after {len(got['updates'])} updates")
    if mem is not None:
        print(f"  memory, tracemalloc: peak {mem['traced_peak'] / rec:.0f} B/record "
              f"({verdict(mem['traced_peak'] / rec <= GOAL_BYTES)}); held {mem['traced_first'] / rec:.0f} "
              f"B/record after the first realisation, {mem['traced'] / rec:.0f} after the updates")
    up = got["updates"]
    med = statistics.median(up)
    goal = f" ({verdict(med <= GOAL_UPDATE)} <= {GOAL_UPDATE * 1e3:.0f} ms)" if name == "field" else ""
    print(f"  update, median of {len(up)} frames: {med * 1e3:.2f} ms{goal} (the first, which plans the patch, "
          f"{up[0] * 1e3:.1f} ms; max of the others {max(up[1:] or up) * 1e3:.1f} ms; "
          f"CPU median {statistics.median(got['updates_cpu']) * 1e3:.2f} ms); "
          f"{got['patched']} of {len(up)} patched in place; per frame {statistics.median(got['rebuilt']):,.0f} "
          f"records rebuilt, {statistics.median(got['batched']):,.0f} statements patched in batches")
    if "render_first" in got:
        frame = statistics.median(got["render_frame"])
        print(f"  render gl 1280x720 4x MSAA: first frame {got['render_first']:.2f} s (layout, upload) "
              f"-> {got['png']} ({got['drawn']:,} pixels drawn); then per frame {frame:.2f} s median of "
              f"{len(got['render_frame'])} (update {statistics.median(got['render_update']) * 1e3:.0f} ms, "
              f"prepare {statistics.median(got['render_prepare']) * 1e3:.0f} ms, draw and read back "
              f"{statistics.median(got['render_draw']) * 1e3:.0f} ms); {got['render_stats']['instances']:,} "
              f"instances in {got['render_stats']['draw_calls']} draw calls; holding the camera "
              f"{got['hold_camera']:.2f} s; RSS growth with the renderer {got['rss_rendered'] / rec:.0f} B/record")


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--scenes", default="H,field")
    ap.add_argument("--runs", type=int, default=3, help="full traversals timed (median)")
    ap.add_argument("--frames", type=int, default=48, help="update frames timed (median)")
    ap.add_argument("--render-frames", type=int, default=5)
    ap.add_argument("--side", type=int, default=700)
    ap.add_argument("--limit", type=int, default=19)
    ap.add_argument("--out", default=str(ROOT / "out" / "scale"))
    ap.add_argument("--no-render", dest="render", action="store_false")
    ap.add_argument("--no-tracemalloc", dest="tracemalloc", action="store_false")
    ap.add_argument("--scene", help=argparse.SUPPRESS)    # a child: measure one scene, print JSON
    ap.add_argument("--memory", help=argparse.SUPPRESS)   # a child: tracemalloc one scene, print JSON
    ap.add_argument("--text", help=argparse.SUPPRESS)     # a child: the big script's path, print JSON
    ap.add_argument("--text-side", type=int, default=500, help="the text scene's field is N x N cubes")
    args = ap.parse_args()
    if args.text:
        print(json.dumps(child_text(args.text, args)))
        return
    if args.scene:
        print(json.dumps(child_scene(args.scene, args)))
        return
    if args.memory:
        print(json.dumps(child_memory(args.memory, args)))
        return
    argv = [f"--runs={args.runs}", f"--frames={args.frames}", f"--render-frames={args.render_frames}",
            f"--side={args.side}", f"--limit={args.limit}", f"--out={args.out}", f"--text-side={args.text_side}"]
    if not args.render:
        argv.append("--no-render")
    print(f"charli from {Path(charli.__file__).parent}; {os.cpu_count()} CPUs, "
          f"load average {os.getloadavg()[0]:.1f}")
    for name in args.scenes.split(","):
        if name == "text":
            n = args.text_side
            print(f"text — a script of {n * n:,} plain statements (the W2 field at {n} x {n}), "
                  f"{len(grid_script(100, n).encode()) / 1e6:.1f} MB")
            for path in ("kernel", "studio"):
                got = spawn("text", path, argv)
                got["path"] = path
                report_text(got)
            continue
        _, what = scene_text(name, args)
        got = spawn("scene", name, argv)
        mem = spawn("memory", name, argv) if args.tracemalloc else None
        report(name, what, got, mem)


if __name__ == "__main__":
    main()
