"""Rendering benchmark (issues 5 and 19).

W3      10,000 cubes on a 100 x 100 grid in one definition; every hundredth
        turns with rotatey({0 at 0 sec linear 360 at 100/24 sec}) (the field
        of bench/update.py). No camera or lights: the default camera frames
        the field over the animation, the default lights light it.

Measured, with the gl renderer at 1280x720 in its default look (FXAA; the key,
fill and rim rig), with shadows (and the shadow-catching ground) on, then off:
- one frame: update + draw + read back, the median of 5 frames after a first
  (which uploads the cube's buffers), the camera framing each frame alone;
- frames to an MP4 end to end (framing over the animation, update, draw, read
  back, encode H.264, write the file), as `charli render` does: frames per
  second, the median of `--repeat` runs. Goals: >= 10 frames/s with shadows,
  >= 15 without. Twice: with the kept picture (the default: a frame draws again
  only where something moved or its shadow fell, `charli.render.glkept`) and
  with every frame drawn whole (`keep_picture=False`), and the ratio of the two
  in this run. Printed beside the wall-clock figure: the CPU time the process
  used per frame, split by thread (this one; Mesa's rasteriser threads; the
  encoder's), which other load on the machine changes less, the load average,
  and what the CPU times allow on two idle cores (the frames are pipelined: the
  main thread prepares a frame while Mesa draws the last and x264 encodes the
  one before, so the bound is the larger of the main thread's time and half
  the total);
- `--stages`: one frame's CPU time by stage, each stage finished before the
  next (update, cast check, prepare, draw, read back, colour conversion,
  encode), kept picture and drawn whole;
- POV-Ray on the same scene and size, where `povray` is installed: its time
  per frame and the ratio (goal: the gl renderer >= 10x faster); "skipped"
  otherwise.

    python bench/render.py [--frames 100] [--size 1280x720] [--repeat 3] [--stages]
"""

from __future__ import annotations

import argparse
import os
import statistics
import tempfile
import threading
import time

import charli
from charli.render.base import parse_size
from charli.render.gl import GLRenderer
from charli.render.loop import hold_camera, render
from charli.render.pov import povray_path

from update import grid_script  # noqa: E402  (the W2 field of bench/update.py is W3 here)


LOOKS = {"shadows on": {}, "shadows off": {"shadows": False, "ground": False}}
GOALS = {"shadows on": 10, "shadows off": 15}
VARIANTS = {"kept picture": {}, "drawn whole": {"keep_picture": False}}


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


def thread_cpu() -> dict[int, float]:
    """CPU seconds of each of this process's threads (Linux's /proc; empty elsewhere)."""
    out = {}
    tick = os.sysconf("SC_CLK_TCK") if hasattr(os, "sysconf") else 100
    try:
        tasks = os.listdir("/proc/self/task")
    except OSError:
        return out
    for t in tasks:
        try:
            with open(f"/proc/self/task/{t}/stat") as f:
                stat = f.read()
        except OSError:
            continue
        fields = stat[stat.rindex(")") + 2:].split()
        name = stat[stat.index("(") + 1:stat.rindex(")")]
        out[int(t)] = (name, (int(fields[11]) + int(fields[12])) / tick)
    return out


def video(text: str, size, frames: int, look: str, variant: str) -> dict:
    """One run to an MP4: wall seconds, CPU seconds, and CPU seconds by thread (this one, Mesa's,
    the others: the encoder's), each a frame."""
    k = charli.loads(text, "W3.charli")
    from charli.render import video as sinks

    ends: dict = {}
    close = sinks.VideoSink.close

    def closing(sink):            # the threads' times just before the encoder's thread ends
        sink._join()
        ends.update(thread_cpu())
        close(sink)

    sinks.VideoSink.close = closing
    try:
        with tempfile.TemporaryDirectory() as d:
            out = os.path.join(d, "w3.mp4")
            start = thread_cpu()
            t, c = time.perf_counter(), time.process_time()
            result = render(k, out, frames=range(frames), size=size, **LOOKS[look], **VARIANTS[variant])
            elapsed, cpu = time.perf_counter() - t, time.process_time() - c
            mb = os.path.getsize(out) / 1e6
    finally:
        sinks.VideoSink.close = close
    main, mesa, other = threading.get_native_id(), 0.0, 0.0
    for tid, (name, v) in ends.items():
        used = v - start.get(tid, (name, 0.0))[1]
        if tid == main:
            continue
        if name.startswith("llvmpipe"):
            mesa += used
        else:
            other += used
    main_cpu = ends[main][1] - start[main][1] if main in ends and main in start else float("nan")
    n = result.frames
    return {"wall": elapsed / n, "cpu": cpu / n, "main": main_cpu / n, "mesa": mesa / n, "other": other / n,
            "mb": mb}


def videos(text: str, size, frames: int, look: str, repeat: int) -> float:
    medians = {}
    for variant in VARIANTS:
        runs = [video(text, size, frames, look, variant) for _ in range(repeat)]
        m = {key: statistics.median(r[key] for r in runs) for key in runs[0]}
        medians[variant] = m
        fps = 1.0 / m["wall"]
        goal = "meets" if fps >= GOALS[look] else "MISSES"
        idle = 1.0 / max(m["main"], (m["main"] + m["mesa"] + m["other"]) / 2.0)
        print(f"W3 {frames} frames to MP4 end to end, {look}, {variant}: {fps:.1f} frames/s, median of {repeat} "
              f"({goal} the goal of {GOALS[look]}); CPU {m['cpu'] * 1e3:.0f} ms a frame (main thread "
              f"{m['main'] * 1e3:.0f}, Mesa {m['mesa'] * 1e3:.0f}, encoder and others {m['other'] * 1e3:.0f}); "
              f"on 2 idle cores at most {idle:.0f} frames/s; load average {os.getloadavg()[0]:.1f}; {m['mb']:.1f} MB")
    kept, whole = medians["kept picture"], medians["drawn whole"]
    print(f"    kept picture / drawn whole, {look}: {whole['wall'] / kept['wall']:.1f}x the frames a second, "
          f"{whole['cpu'] / kept['cpu']:.1f}x less CPU a frame")
    return kept["wall"]


def stages(text: str, size, look: str, variant: str, frames: int = 16) -> None:
    """One frame's CPU by stage, each finished before the next, medians over frames 6 on."""
    import av

    k = charli.loads(text, "W3.charli")
    camera = hold_camera(k, range(frames), size, ground=look == "shadows on")
    out = {}

    def note(name, t0, c0):
        out.setdefault(name, []).append((time.perf_counter() - t0, time.process_time() - c0))
        return time.perf_counter(), time.process_time()

    with tempfile.TemporaryDirectory() as d, GLRenderer(size=size, camera=camera, **LOOKS[look],
                                                        **VARIANTS[variant]) as gl:
        container = av.open(os.path.join(d, "s.mp4"), "w", format="mp4")
        stream = container.add_stream("libx264", rate=24)
        stream.width, stream.height, stream.pix_fmt = size[0], size[1], "yuv420p"
        stream.options = {"crf": "18", "preset": "veryfast"}
        for f in range(frames):
            t, c = time.perf_counter(), time.process_time()
            k.goto_frame(f)
            t, c = note("update", t, c)
            r = k.realisation_for(gl.accepts)
            t, c = note("casts and extent check", t, c)
            job = gl.prepare(r)
            t, c = note("prepare (layout, order, instance data, damage)", t, c)
            gl.submit(job)
            gl.ctx.finish()
            t, c = note("draw (upload, shadow map, picture; Mesa's threads)", t, c)
            pixels = gl.fetch()
            gl.ctx.finish()
            t, c = note("anti-alias and read back", t, c)
            picture = av.VideoFrame.from_ndarray(pixels, format="rgb24").reformat(format="yuv420p")
            t, c = note("colour conversion (rgb24 to yuv420p)", t, c)
            for packet in stream.encode(picture):
                container.mux(packet)
            note("encode (libx264 veryfast)", t, c)
        for packet in stream.encode(None):
            container.mux(packet)
        container.close()
    print(f"W3 one frame by stage, {look}, {variant} (CPU ms, all threads; wall ms):")
    total = 0.0
    for name, v in out.items():
        v = v[6:]
        cpu = statistics.median(x[1] for x in v) * 1e3
        total += cpu
        print(f"    {name:52s} {cpu:6.1f} {statistics.median(x[0] for x in v) * 1e3:6.1f}")
    print(f"    {'total':52s} {total:6.1f}")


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
    ap.add_argument("--repeat", type=int, default=3)
    ap.add_argument("--looks", nargs="*", default=list(LOOKS), choices=list(LOOKS))
    ap.add_argument("--stages", action="store_true", help="also one frame's CPU by stage")
    args = ap.parse_args()
    size = parse_size(args.size)
    text = grid_script()
    per = None
    for look in args.looks:
        one_frame(text, size, look)
        t = videos(text, size, args.frames, look, args.repeat)
        per = t if per is None else per
        if args.stages:
            for variant in VARIANTS:
                stages(text, size, look, variant)
    povray(text, size, per)


if __name__ == "__main__":
    main()
