"""Rendering benchmark (issue 5).

W3      10,000 cubes on a 100 x 100 grid in one definition; every hundredth
        turns with rotatey({0 at 0 sec linear 360 at 100/24 sec}) (the field
        of bench/update.py). No camera or lights: the default camera frames
        the field, the default lights light it.

Measured, with the gl renderer at 1280x720 in its default look (FXAA; the key,
fill and rim rig), with shadows (and the shadow-catching ground) on, then off:
- one frame: update + draw + read back, the median of 5 frames after a first
  (which uploads the cube's buffers);
- 100 frames to an MP4 end to end (update, draw, read back, encode H.264,
  write the file), as `charli render` does: frames per second.
  Goals: >= 10 frames/s with shadows, >= 15 without. Printed beside the
  wall-clock figure: the CPU time the process used per frame (all its threads:
  Mesa's rasteriser threads, x264's), which other load on the machine changes
  less, and the load average.
- POV-Ray on the same scene and size, where `povray` is installed: its time
  per frame and the ratio (goal: the gl renderer >= 10x faster); "skipped"
  otherwise.

    python bench/render.py [--frames 100] [--size 1280x720]
"""

from __future__ import annotations

import argparse
import os
import statistics
import tempfile
import time

import charli
from charli.render.base import parse_size
from charli.render.gl import GLRenderer
from charli.render.loop import render
from charli.render.pov import povray_path

from update import grid_script  # noqa: E402  (the W2 field of bench/update.py is W3 here)


LOOKS = {"shadows on": {}, "shadows off": {"shadows": False, "ground": False}}
GOALS = {"shadows on": 10, "shadows off": 15}


def one_frame(text: str, size, look: str) -> None:
    k = charli.loads(text, "W3.charli")
    with GLRenderer(size=size, **LOOKS[look]) as gl:
        t = time.perf_counter()
        gl.render(k.goto_frame(0))
        first = time.perf_counter() - t
        times, updates = [], []
        for f in range(1, 6):
            t = time.perf_counter()
            r = k.goto_frame(f)
            u = time.perf_counter()
            gl.render(r)
            times.append(time.perf_counter() - t)
            updates.append(u - t)
        stats = gl.stats
    print(f"W3 one frame {size[0]}x{size[1]}, {look}: first {first * 1e3:.0f} ms (uploads), then median "
          f"{statistics.median(times) * 1e3:.1f} ms (update {statistics.median(updates) * 1e3:.1f} ms); "
          f"{stats['instances']:,} instances in {stats['draw_calls']} draw call(s)")


def video(text: str, size, frames: int, look: str) -> float:
    k = charli.loads(text, "W3.charli")
    with tempfile.TemporaryDirectory() as d:
        out = os.path.join(d, "w3.mp4")
        t, c = time.perf_counter(), time.process_time()
        result = render(k, out, frames=range(frames), size=size, **LOOKS[look])
        elapsed, cpu = time.perf_counter() - t, time.process_time() - c
        mb = os.path.getsize(out) / 1e6
    fps = result.frames / elapsed
    goal = "meets" if fps >= GOALS[look] else "MISSES"
    load = os.getloadavg()[0]
    print(f"W3 {frames} frames to MP4 end to end, {look}: {elapsed:.2f} s, {fps:.1f} frames/s "
          f"({goal} the goal of {GOALS[look]}); CPU {cpu / frames * 1e3:.0f} ms a frame on {os.cpu_count()} CPUs, "
          f"load average {load:.1f}; {mb:.1f} MB")
    return elapsed / frames


def povray(text: str, size, gl_per_frame: float) -> None:
    if povray_path() is None:
        print("POV-Ray: skipped (povray is not installed)")
        return
    try:
        from charli.render.pov import POVRenderer

        k = charli.loads(text, "W3.charli")
        with POVRenderer(size=size) as pov:
            t = time.perf_counter()
            pov.render(k.goto_frame(1))
            per = time.perf_counter() - t
    except charli.CharliError as err:
        print(f"POV-Ray: skipped ({err.message})")
        return
    print(f"POV-Ray one frame {size[0]}x{size[1]}: {per:.2f} s; gl end to end is "
          f"{per / gl_per_frame:.0f}x faster per frame (goal: 10x)")


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--frames", type=int, default=100)
    ap.add_argument("--size", default="1280x720")
    ap.add_argument("--looks", nargs="*", default=list(LOOKS), choices=list(LOOKS))
    args = ap.parse_args()
    size = parse_size(args.size)
    text = grid_script()
    per = None
    for look in args.looks:
        one_frame(text, size, look)
        t = video(text, size, args.frames, look)
        per = t if per is None else per
    povray(text, size, per)


if __name__ == "__main__":
    main()
