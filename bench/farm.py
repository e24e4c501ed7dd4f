"""Frame farm benchmark (issue 9): one process versus a local Dask farm, and the figures of a scaling model.

W2      the field of bench/update.py: 10,000 cubes on a 100 x 100 grid, every hundredth turning;
        240 frames at 1280x720 (gl renderer, 4x multisampling) into an MP4.

Measured, in one run (each end to end as `charli render` does it: the script loaded, the frames
rendered, the video written; the farm's time includes starting its LocalCluster):
- one process (`charli render`) versus `charli render --workers N` (N = 2 by default): the
  seconds of each and the speed-up (goal: >= 1.7x with 2 workers on 2 cores); the two MP4 files
  must be identical, byte for byte;
- from the farm's chunk reports: the per-chunk overhead of a worker's first chunk (loading and
  compiling the script, the first traversal, the renderer and its GL context, the first frame's
  uploads) and of its later chunks, and the steady per-frame cost on a worker;
- the farm with a core per worker: 1 worker against N, each worker's rasteriser on one thread
  (LP_NUM_THREADS=1) and its process pinned to a core, the cluster started before the clock:
  how the farm scales with workers that have a core each (docs/farm.md says why one process
  against N workers on this 2-core machine cannot show it);
- the client's serial assembly per frame (reading a raw frame, encoding it into H.264), the bytes
  a frame puts on the shared folder, and the start of the cluster;
- the scaling model of docs/farm.md evaluated with those figures for 1 to 100 workers.

    python bench/farm.py [--frames 240] [--size 1280x720] [--workers 2] [--repeat 1]

With --repeat R the two runs alternate R times and the medians are printed (the machine is
shared: the load average is printed too).
"""

from __future__ import annotations

import argparse
import math
import os
import statistics
import tempfile
import time

import numpy as np

import charli
from charli.render.base import parse_size
from charli.render.farm import CHUNKS_PER_WORKER, chunk_size, farm, farm_source
from charli.render.gl import GLRenderer
from charli.render.loop import hold_camera, render
from charli.render.video import VideoSink, png_bytes

from update import grid_script  # noqa: E402  (the W2 field)


def one_process(path: str, out: str, frames: range, size) -> tuple[float, float]:
    """Seconds of `charli render`, and the CPU seconds its process used (all its threads)."""
    t, c = time.perf_counter(), time.process_time()
    render(charli.load(path), out, frames=frames, size=size)
    return time.perf_counter() - t, time.process_time() - c


def on_farm(path: str, out: str, frames: range, size, workers: int):
    t = time.perf_counter()
    result = farm(charli.load(path), out, workers=workers, frames=frames, size=size, source=farm_source(path))
    return time.perf_counter() - t, result


def core_per_worker(path: str, out: str, frames: range, size, workers: int) -> float:
    """Seconds of a farm whose every worker has one core of its own: Mesa's rasteriser on one
    thread (LP_NUM_THREADS=1) and the worker process pinned to a core (the client is not pinned).
    The cluster is started before the clock starts: this measures how the farm's work scales with
    workers that each have one core, as on a cluster of single-core workers."""
    from distributed import Client, LocalCluster

    from charli.render.farm import local_cluster_options

    options = local_cluster_options(workers)
    options["env"] = {"LP_NUM_THREADS": "1"}
    with LocalCluster(**options) as cluster, Client(cluster) as client:
        if hasattr(os, "sched_setaffinity"):  # (Linux; elsewhere the workers are not pinned)
            cores = sorted(os.sched_getaffinity(0))
            for i, address in enumerate(sorted(client.scheduler_info()["workers"])):
                client.run(os.sched_setaffinity, 0, {cores[i % len(cores)]}, workers=[address])
        t = time.perf_counter()
        farm(charli.load(path), out, scheduler=cluster.scheduler_address, frames=frames, size=size,
             source=farm_source(path))
        return time.perf_counter() - t


def assembly(path: str, folder: str, size, n: int = 24) -> tuple[float, float, int, float, int]:
    """The client's serial work per frame (reading a raw frame, encoding it) and a raw frame's bytes;
    what a PNG frame costs a worker instead (encoding it) and its bytes."""
    k = charli.load(path)
    with GLRenderer(size=size, camera=hold_camera(k, range(240), size)) as gl:
        pictures = [gl.render(k.goto_frame(f)).copy() for f in range(n)]
    names = []
    for i, p in enumerate(pictures):
        names.append(os.path.join(folder, f"{i}.npy"))
        np.save(names[-1], p, allow_pickle=False)
    t = time.perf_counter()
    for name in names:
        np.load(name, allow_pickle=False)
    read = (time.perf_counter() - t) / n
    t = time.perf_counter()
    with VideoSink(os.path.join(folder, "a.mp4"), 24, size) as sink:
        for i, p in enumerate(pictures):
            sink.write(i, p)
    encode = (time.perf_counter() - t) / n
    t = time.perf_counter()
    pngs = [png_bytes(p) for p in pictures]
    png = (time.perf_counter() - t) / n
    return read, encode, os.path.getsize(names[0]), png, statistics.median(map(len, pngs))


def model(n: int, frames: int, m: dict, video: bool = True) -> float:
    """Predicted seconds of a farm of n workers (docs/farm.md, "A scaling model"): start-up, then the
    later of the render's end plus the assembly's tail and the serial assembly as a whole."""
    chunk = chunk_size(frames, n)
    rounds = math.ceil(math.ceil(frames / chunk) / n)
    per_frame = m["frame"] if video else m["frame"] + m["png"]
    rendered = m["cold"] + rounds * (m["warm"] + chunk * per_frame)
    if not video:
        return m["startup"] + rendered
    a = m["assemble"]
    return m["startup"] + max(m["cold"] + per_frame + frames * a, rendered + min(frames, (n - 1) * chunk) * a)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--frames", type=int, default=240)
    ap.add_argument("--size", default="1280x720")
    ap.add_argument("--workers", type=int, default=2)
    ap.add_argument("--repeat", type=int, default=1)
    args = ap.parse_args()
    size, frames = parse_size(args.size), range(args.frames)
    with tempfile.TemporaryDirectory() as d:
        path = os.path.join(d, "W2.charli")
        with open(path, "w") as f:
            f.write(grid_script())
        ones, cpus, farms, results, loads = [], [], [], [], []
        for _ in range(args.repeat):
            seconds, cpu = one_process(path, os.path.join(d, "one.mp4"), frames, size)
            ones.append(seconds)
            cpus.append(cpu)
            seconds, result = on_farm(path, os.path.join(d, "farm.mp4"), frames, size, args.workers)
            farms.append(seconds)
            results.append(result)
            loads.append(os.getloadavg()[0])
            with open(os.path.join(d, "one.mp4"), "rb") as a, open(os.path.join(d, "farm.mp4"), "rb") as b:
                same = a.read() == b.read()
        one, many = statistics.median(ones), statistics.median(farms)
        speedup = one / many
        print(f"W2 {len(frames)} frames {size[0]}x{size[1]} to MP4: one process {one:.2f} s "
              f"({len(frames) / one:.1f} frames/s); --workers {args.workers} {many:.2f} s "
              f"({len(frames) / many:.1f} frames/s); speed-up {speedup:.2f}x "
              f"({'meets' if speedup >= 1.7 else 'MISSES'} the goal of 1.7x); videos identical: "
              f"{'yes' if same else 'NO'}; runs {len(ones)}, load average {statistics.median(loads):.1f} "
              f"on {os.cpu_count()} CPUs")

        reports = [r for res in results for r in res.reports]
        steady = statistics.median((r.seconds - r.load - r.context - r.first_frame) / (len(r.frames) - 1)
                                   for r in reports if len(r.frames) > 1)
        cold = [r for r in reports if r.cold]
        warm = [r for r in reports if not r.cold]
        cpu_frame = statistics.median(r.cpu / len(r.frames) for r in warm) if warm else float("nan")
        cold_over = statistics.median(r.load + r.context + r.first_frame - steady for r in cold)
        warm_over = statistics.median(r.first_frame - steady for r in warm) if warm else 0.0
        startup = statistics.median(res.startup for res in results)
        print(f"chunks of {len(results[0].reports[0].frames)} frames ({CHUNKS_PER_WORKER} a worker): "
              f"per-frame cost on a worker {steady * 1e3:.0f} ms (CPU {cpu_frame * 1e3:.0f} ms; one process: "
              f"CPU {statistics.median(cpus) / len(frames) * 1e3:.0f} ms a frame, "
              f"{statistics.median(cpus) / one:.2f} cores busy); a worker's first chunk costs "
              f"{cold_over:.2f} s more (load + compile {statistics.median(r.load for r in cold):.2f} s, "
              f"renderer and GL context {statistics.median(r.context for r in cold):.2f} s, first traversal "
              f"and first frame {statistics.median(r.first_frame for r in cold) - steady:.2f} s over a frame), "
              f"a later chunk {warm_over * 1e3:.0f} ms more; cluster start {startup:.2f} s; "
              f"tail after the last chunk {statistics.median(res.tail for res in results):.2f} s")

        singles, doubles = [], []
        for _ in range(args.repeat):
            singles.append(core_per_worker(path, os.path.join(d, "c1.mp4"), frames, size, 1))
            doubles.append(core_per_worker(path, os.path.join(d, "c2.mp4"), frames, size, args.workers))
        c1, c2 = statistics.median(singles), statistics.median(doubles)
        print(f"a core per worker (Mesa on one thread, each worker pinned to a core; cluster started "
              f"beforehand): 1 worker {c1:.2f} s, {args.workers} workers {c2:.2f} s: the farm scales "
              f"{c1 / c2:.2f}x with {args.workers} single-core workers")

        read, encode, nbytes, png, png_size = assembly(path, d, size)
        print(f"assembly on the client, serial: read a raw frame {read * 1e3:.1f} ms + encode it "
              f"{encode * 1e3:.1f} ms = {(read + encode) * 1e3:.1f} ms a frame; {nbytes / 1e6:.2f} MB a raw frame "
              f"through the shared folder ({nbytes / steady / 1e6:.0f} MB/s a worker); a PNG frame instead "
              f"(a pattern output, no assembly): {png * 1e3:.0f} ms more on the worker, {png_size / 1e3:.0f} kB")

    m = {"startup": startup, "cold": cold_over, "warm": max(0.0, warm_over), "frame": steady,
         "assemble": read + encode, "png": png}
    for video in (True, False):
        for total in (len(frames), 14_400):
            cells = []
            for n in (1, 2, 4, 8, 16, 32, 100):
                t = model(n, total, m, video)
                cells.append(f"{n}: {t:.1f} s ({model(1, total, m, video) / t:.1f}x)")
            print(f"model, {total:,} frames to {'MP4' if video else 'PNG files'}, seconds (speed-up over one "
                  f"worker) by workers: " + "; ".join(cells))
    print(f"model check: {args.workers} workers predicted {model(args.workers, len(frames), m):.1f} s, "
          f"measured {many:.1f} s")


if __name__ == "__main__":
    main()
