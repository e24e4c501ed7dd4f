"""The frame farm: an animation rendered on a Dask cluster in contiguous chunks of frames.

    from charli.render.farm import farm
    result = farm(kernel, "out/film.mp4", workers=4)                   # a LocalCluster, 4 processes
    result = farm(kernel, "out/film.mp4", scheduler="tcp://host:8786")  # a cluster already running

In: a kernel (for the frame range and the default camera, worked out once on
the client), the script text that `farm_source` makes of it, and an output
name as `charli.render.loop.render` takes (.mp4, .webm, .gif or a PNG
pattern). Out: the same frames, bit for bit, as one process renders.

How a run goes:

- The frames are cut into contiguous chunks of `chunk_size(frames, workers)`
  frames: about four chunks a worker, so that a slow or lost worker costs at
  most about a quarter of its share, and at most `MAX_CHUNK` frames. Each
  chunk is one Dask task, submitted in frame order (earlier chunks first).
- The script travels as text with the folder it came from (`base_dir`:
  relative file names in it, such as `mesh("bunny.obj")`, are read there on
  the worker) inside a Dask worker plugin, `Stage`, sent once to each worker,
  together with the contents of every file the scene read on the client (its
  included scripts and mesh files): a worker reads those from the job, not
  from its disk, so it needs none of the scene's folders.
  A worker loads and compiles the script, and makes its renderer (its own
  EGL context), at its first chunk and keeps both for its later chunks, so
  the incremental update works inside a chunk and from one chunk to the next.
- Every frame is written atomically (`charli.fileio`) into a folder that the
  client and all workers see at the same path: the PNG files of a pattern
  output themselves, or, for a video or GIF, raw frames (NumPy `.npy`, no
  compression: a worker saves the 25 ms of encoding a 720p PNG, a fifth of a
  frame's cost, and the client the 9 ms of decoding it) in a hidden folder
  beside the output, removed at the end. A chunk that runs twice (its
  worker was killed, Dask ran it again) writes the same bytes again, so
  outputs are idempotent.
- A lost chunk is run again: Dask reschedules the tasks of a worker that died
  (up to `distributed.scheduler.allowed-failures` times, 3 by default), and a
  chunk that raised anything but a `CharliError` is retried (`RETRIES`). A
  `CharliError` (the script fails at some frame) is returned, not raised, so
  it is not retried, and the client raises it with its diagnostic.
- Progress is per frame: a worker logs a Dask event on the run's topic after
  each frame is written, and the client, subscribed to it, advances one Rich
  progress bar over the whole farm; a finished chunk counts all its frames
  (should an event be lost).
- A video or GIF is assembled on the client in frame order, from the frame
  files, as the frames come in: while later chunks render, the encoder
  follows the first unfinished chunk, so the serial encoding overlaps the
  rendering instead of following it (on two cores, encoding after the render
  would cost a fifth of the run). The file is moved into place, complete,
  once every chunk has finished.

A remote cluster (`scheduler=`) needs, on every worker: this version of
Charli with the same plugins (`charli.plugins` entry points), EGL and Mesa
(see `charli.render.gl`), and the output's folder mounted at the same path
as on the client (the scene's files travel with the job). One
thread a worker (`dask worker --nthreads 1`) is best: a worker thread with a
chunk holds its own kernel and GL context, and Python's lock serialises the
threads of one process.
"""

from __future__ import annotations

import logging
import math
import os
import queue
import shutil
import threading
import time
import uuid
from contextlib import contextmanager
from dataclasses import dataclass, field
from typing import Any, Callable

import numpy as np

from ..errors import CharliError, CharliFileError
from ..fileio import atomic_path, read_text, write_atomic
from .base import DEFAULT_BACKGROUND, DEFAULT_SIZE, check_size, renderer_for
from .video import output_kind, png_bytes, sink_for

try:
    from distributed import WorkerPlugin
except ImportError:  # reported when a farm starts (see _cluster)
    WorkerPlugin = object  # type: ignore[misc,assignment]

CHUNKS_PER_WORKER = 4
MAX_CHUNK = 240            # frames: ten seconds of film at 24 frames a second
RETRIES = 2                # further tries of a chunk that raised (a worker's death is counted apart)
POLL = 0.1                 # seconds between checks for Ctrl-C while waiting
READ_PATIENCE = 10.0       # seconds to wait for a frame reported written to show in a network folder


# ------------------------------------------------------------------ what goes to the workers
def farm_source(scene, frames: range | None = None) -> str:
    """The script text sent to the workers: a kernel's description as written by `to_script()`,
    or a file's text (comments do not change what renders).

    A script with controllers is baked first (`charli.motion.bake`, exact: a
    cue at every frame that changes), up to the last of `frames` (default the
    animation's): the controllers run once, here, and each chunk renders its
    frames from keyframes, independent of the others and the same, bit for
    bit, as the frames one process renders from the captures.
    """
    from ..kernel.kernel import Kernel, load

    if isinstance(scene, Kernel):
        kernel, text = scene, None
    else:
        path = os.fspath(scene)
        text = read_text(path)
        if "control" not in text:  # no controller can be declared: the file as written
            return text
        kernel = load(path)
    if not kernel.description.root.controls:
        return text if text is not None else kernel.to_script()
    from ..motion.bake import bake
    from ..kernel.animation import animation_frames

    frames = animation_frames(kernel) if frames is None else frames
    baked, _ = bake(kernel, range(0, frames.stop), exact=True)
    return baked


def _scene_files(kernel) -> dict[str, bytes]:
    """The files the scene has read besides its script (included scripts, mesh files), by absolute
    path: they travel with the job, so a worker needs none of the scene's folders."""
    assets = kernel.description.assets
    return dict(assets.files) if assets is not None else {}


@dataclass(frozen=True, slots=True)
class Job:
    """Everything a worker needs to render any frame of a run."""

    source: str                 # the script text
    filename: str               # its name in diagnostics
    base_dir: str               # the folder relative file names in it are read from
    settings: dict              # kernel settings: fps, max_records, max_depth, resolution
    renderer: str               # a renderer's name
    options: dict               # its options: size, background, camera, samples, ...
    target: str                 # the frame files: a pattern filled with the frame number
    topic: str                  # the Dask event topic of the run's progress
    files: dict = field(default_factory=dict)  # the included scripts and mesh files, by absolute path
    include_dirs: tuple = ()    # where the script's includes look (--include-dir)


@dataclass(frozen=True, slots=True)
class ChunkReport:
    """What one run of a chunk did and how long its parts took (seconds)."""

    frames: range               # the chunk's frames
    pid: int                    # the worker process
    load: float                 # loading and compiling the script (0 when the worker had it)
    context: float              # making the renderer and its GL context (0 when the worker had it)
    first_frame: float          # from the kernel and renderer being ready to the first frame written
    seconds: float              # the whole chunk, load and context included
    cpu: float                  # CPU seconds of the worker process (all its threads) over the chunk

    @property
    def cold(self) -> bool:
        """Whether this chunk loaded the script (its worker's first chunk of the run)."""
        return self.load > 0


@dataclass(frozen=True, slots=True)
class ChunkFailure:
    """A CharliError raised by a chunk, carried back as its diagnostic text (not retried)."""

    text: str


class WorkerError(CharliError):
    """A CharliError raised on a worker, shown with the diagnostic the worker formatted."""

    def __init__(self, text: str) -> None:
        self.text = text
        super().__init__(text.splitlines()[0] if text else "a worker failed")

    def format(self) -> str:
        return self.text


class Stage(WorkerPlugin):
    """A worker's copy of the run (a Dask worker plugin): the job, and per worker thread the
    kernel and renderer it made at its first chunk."""

    def __init__(self, job: Job) -> None:
        self.job = job
        self._scenes: dict[int, tuple[Any, Any]] = {}
        self._lock = threading.Lock()

    def __getstate__(self) -> dict:  # the job travels; the scenes and the lock are the worker's own
        return {"job": self.job}

    def __setstate__(self, state: dict) -> None:
        self.__init__(state["job"])

    def setup(self, worker) -> None:
        self.worker = worker

    def teardown(self, worker) -> None:
        with self._lock:
            scenes, self._scenes = self._scenes, {}
        for _, renderer in scenes.values():
            try:
                renderer.close()
            except Exception:
                pass

    def _scene(self, report: dict):
        """This thread's (kernel, renderer), made when missing (timed into `report`)."""
        key = threading.get_ident()
        with self._lock:
            scene = self._scenes.get(key)
        if scene is not None:
            return scene
        from ..kernel.kernel import loads

        job = self.job
        t = time.perf_counter()
        kernel = loads(job.source, job.filename, base_dir=job.base_dir, include_dirs=job.include_dirs,
                       files=job.files, **job.settings)
        report["load"] = time.perf_counter() - t
        t = time.perf_counter()
        renderer = renderer_for(job.renderer, registry=kernel.registry, **job.options)
        report["context"] = time.perf_counter() - t
        with self._lock:
            self._scenes[key] = (kernel, renderer)
        return kernel, renderer

    def _drop(self) -> None:
        """Forget this thread's scene (after a failure its state is not trusted)."""
        with self._lock:
            scene = self._scenes.pop(threading.get_ident(), None)
        if scene is not None:
            try:
                scene[1].close()
            except Exception:
                pass

    def render(self, frames: range) -> ChunkReport | ChunkFailure:
        """Render a chunk's frames into the job's frame files, logging each as it is written."""
        from .loop import pictures

        job, pid = self.job, os.getpid()
        log = self.worker.log_event
        begun, cpu = time.perf_counter(), time.process_time()
        log(job.topic, {"kind": "start", "first": frames[0], "pid": pid})
        report = {"load": 0.0, "context": 0.0, "first_frame": 0.0}
        raw = job.target.endswith(".npy")
        try:
            kernel, renderer = self._scene(report)
            ready = time.perf_counter()
            for f, pixels in pictures(kernel, renderer, frames):
                name = job.target % f
                if raw:
                    with atomic_path(name, suffix=".tmp") as tmp, open(tmp, "wb") as out:
                        np.save(out, pixels, allow_pickle=False)
                else:
                    write_atomic(name, png_bytes(pixels))
                if not report["first_frame"]:
                    report["first_frame"] = time.perf_counter() - ready
                log(job.topic, {"kind": "frame", "frame": f, "pid": pid})
        except CharliError as err:
            self._drop()
            return ChunkFailure(err.format())
        except BaseException:
            self._drop()
            raise
        return ChunkReport(frames, pid, report["load"], report["context"], report["first_frame"],
                           time.perf_counter() - begun, time.process_time() - cpu)


def render_chunk(stage: str, frames: range) -> ChunkReport | ChunkFailure:
    """The Dask task of one chunk: find the run's Stage on this worker and render the frames."""
    from distributed import get_worker

    plugin = get_worker().plugins.get(stage)
    if plugin is None:
        raise RuntimeError(f"the worker has no plugin {stage!r}: was it registered?")
    return plugin.render(frames)


# ------------------------------------------------------------------ the client's side
def chunk_size(frames: int, workers: int) -> int:
    """Frames per chunk: about CHUNKS_PER_WORKER chunks a worker, at most MAX_CHUNK frames."""
    return max(1, min(MAX_CHUNK, math.ceil(frames / (max(1, workers) * CHUNKS_PER_WORKER))))


def chunks(frames: range, size: int) -> list[range]:
    """Contiguous chunks of `frames`, each `size` frames but perhaps the last."""
    return [frames[i:i + size] for i in range(0, len(frames), size)]


@dataclass(frozen=True, slots=True)
class FarmResult:
    """What a farm run wrote and how it went (seconds)."""

    output: str
    frames: int
    seconds: float              # the whole run, the cluster's start included
    files: list[str] = field(default_factory=list)
    reports: tuple[ChunkReport, ...] = ()   # the run of each chunk that finished, in frame order
    runs: int = 0               # chunk runs started (more than the chunks when some ran again)
    workers: int = 0
    startup: float = 0.0        # starting the LocalCluster (or connecting to the scheduler)
    tail: float = 0.0           # from the last chunk's end to the output in place (assembly's tail)

    @property
    def fps(self) -> float:
        return self.frames / self.seconds if self.seconds > 0 else float("inf")


def local_cluster_options(workers: int) -> dict:
    """LocalCluster's arguments for a farm: one single-threaded process a worker, everything on
    the loopback interface, no dashboard (the scheduler's HTTP server on a free port)."""
    return {"n_workers": workers, "threads_per_worker": 1, "processes": True, "host": "127.0.0.1",
            "dashboard_address": None, "silence_logs": logging.ERROR,
            "scheduler_kwargs": {"dashboard": False, "dashboard_address": "127.0.0.1:0"}}


@contextmanager
def _cluster(workers: int | None, scheduler: str | None):
    """A Dask client: of a new LocalCluster of `workers` processes, or of the cluster at `scheduler`."""
    try:
        from distributed import Client, LocalCluster
    except ImportError as exc:
        raise CharliError(f"the frame farm needs Dask's distributed package ({exc})",
                          hint="pip install 'dask[distributed]'") from None
    if scheduler is not None:
        try:
            client = Client(scheduler, timeout=10)
        except (OSError, TimeoutError, ValueError) as exc:
            raise CharliError(f"cannot reach the Dask scheduler at {scheduler}: {exc}",
                              hint="is its scheduler running (`dask scheduler`) and reachable from "
                                   "here? Its address is written tcp://HOST:PORT") from None
        try:
            yield client
        finally:
            client.close()
        return
    if workers is None or workers < 1:
        raise CharliError(f"a farm needs at least one worker, not {workers}")
    cluster = LocalCluster(**local_cluster_options(workers))
    try:
        client = Client(cluster)
        try:
            yield client
        finally:
            client.close()
    finally:
        cluster.close()


def _frame_target(output: str, kind: str, token: str) -> tuple[str, str | None]:
    """The pattern the workers write frames to, and the scratch folder to remove after (or None)."""
    if kind == "sequence":
        return output, None
    folder = os.path.join(os.path.dirname(output), f".{os.path.basename(output)}.farm-{token}")
    return os.path.join(folder, "%08d.npy"), folder


def _sweep(pattern: str, frames: range) -> None:
    """Remove the temporary files a killed worker left beside the frames it was writing."""
    folder = os.path.dirname(pattern) or "."
    names = {os.path.basename(pattern % f) for f in frames}
    try:
        entries = os.listdir(folder)
    except OSError:
        return
    for entry in entries:
        if entry.startswith(".") and entry.endswith(".tmp") and entry[1:].rsplit(".", 2)[0] in names:
            try:
                os.unlink(os.path.join(folder, entry))
            except OSError:
                pass


def _lost(exc: BaseException, job: range) -> CharliError:
    """The CharliError for a chunk that Dask gave up on."""
    what = f"frames {job[0]} to {job[-1]}"
    if type(exc).__name__ == "KilledWorker":
        return CharliError(f"the workers rendering {what} died again and again; gave up",
                           hint="a worker dies when it runs out of memory or its GL driver crashes; "
                                "see the workers' logs")
    return CharliError(f"rendering {what} failed on a worker: {type(exc).__name__}: {exc}")


def farm(kernel, output, *, workers: int | None = None, scheduler: str | None = None,
         frames: range | None = None, renderer: str | None = None, size: tuple[int, int] | None = None,
         background=DEFAULT_BACKGROUND, fps: float | None = None, chunk: int | None = None,
         source: str | None = None, progress: bool | None = False,
         on_frame: Callable[[int, int, int], None] | None = None, camera_fit: str = "animation",
         **options) -> FarmResult:
    """Render `frames` of a kernel into `output` on a Dask cluster (see the module's documentation).

    workers: start a LocalCluster of that many processes; scheduler: or use
    the cluster at that address (tcp://HOST:PORT). chunk: frames per chunk
    (default `chunk_size`). source: the script the workers load (default
    `farm_source(kernel)`). The other arguments are `render`'s: frames
    (default the whole animation), renderer ("gl"), size, background, fps,
    the renderer's options, camera_fit ("animation" or "frame"), progress (a bar on standard error), and
    on_frame(frame, done, total) called as frames are reported done.
    """
    from .loop import animation_frames, ground_shadows, hold_camera

    started = time.perf_counter()
    if (workers is None) == (scheduler is None):
        raise CharliError("a farm runs on a new local cluster (workers=N) or an existing one "
                          "(scheduler=ADDRESS): give one of them")
    output = os.path.abspath(os.fspath(output))
    kind = output_kind(output)
    if kind in ("png", "svg"):
        raise CharliError(f"{os.path.basename(output)} holds one picture: it needs no farm",
                          hint="render it without --workers/--scheduler, or write a video, a GIF "
                               "or a pattern such as frames/%04d.png")
    if fps is not None:
        kernel.fps = fps
    frames = animation_frames(kernel) if frames is None else frames
    if not len(frames):
        raise CharliError("no frames to render")
    if chunk is not None and chunk < 1:
        raise CharliError(f"a chunk holds at least one frame, not {chunk}")
    size = check_size(size or DEFAULT_SIZE)
    name = renderer or "gl"
    if not isinstance(name, str):
        raise CharliError("a farm's renderer is given by name (gl, svg or pov)")
    camera = options.pop("camera", None) or hold_camera(kernel, frames, size, camera_fit,
                                                        ground_shadows(name, options))
    text = farm_source(kernel, frames) if source is None else source
    described = kernel.description.source
    filename = described.filename if described is not None else "<string>"
    s = kernel.settings
    token = uuid.uuid4().hex[:12]
    target, scratch = _frame_target(output, kind, token)
    job = Job(text, filename, s.build.base_dir,
              {"fps": s.fps, "max_records": s.max_records, "max_depth": s.max_depth,
               "resolution": s.build.resolution},
              name, {"size": size, "background": background, "camera": camera, **options},
              target, f"charli-farm-{token}", files=_scene_files(kernel),
              include_dirs=tuple(kernel.description.include_dirs))
    folder = os.path.dirname(target)
    sink = None
    try:
        try:
            os.makedirs(folder, exist_ok=True)
        except OSError as exc:
            raise CharliFileError(f"cannot make the folder {folder}: {exc.strerror or exc}",
                                  file=folder) from None
        # the output is opened first: what it refuses (an odd size for H.264, say) costs no cluster
        sink = sink_for(output, kernel.fps, size) if scratch is not None else None
        with _cluster(workers, scheduler) as client:
            startup = time.perf_counter() - started
            return _run(client, job, frames, sink, output, size, chunk, progress, on_frame, started, startup)
    except BaseException:
        if sink is not None:
            sink.abort()
        raise
    finally:
        if scratch is not None:
            shutil.rmtree(scratch, ignore_errors=True)
        else:
            _sweep(target, frames)


def _run(client, job: Job, frames: range, sink, output: str, size, chunk: int | None, progress, on_frame,
         started: float, startup: float) -> FarmResult:
    """Submit the chunks, follow their progress, assemble into `sink` (None: the frames are the
    output); cancel every chunk on failure."""
    from .loop import progress_bar

    threads = sum(client.nthreads().values()) or 1
    parts = chunks(frames, chunk or chunk_size(len(frames), threads))
    stage = job.topic
    inbox: queue.SimpleQueue = queue.SimpleQueue()
    wanted = set(frames)
    client.register_plugin(Stage(job), name=stage)
    client.subscribe_topic(job.topic, lambda event: inbox.put(("event", event[1])))
    futures = {}
    for i, part in enumerate(parts):
        fut = client.submit(render_chunk, stage, part, key=f"{stage}-{part[0]}",
                            retries=RETRIES, priority=len(parts) - i, pure=False)
        futures[fut.key] = (fut, part)
        fut.add_done_callback(lambda f: inbox.put(("done", f.key)))
    done: set[int] = set()
    reports: dict[int, ChunkReport] = {}
    runs = 0
    bar = progress_bar(progress, len(frames), os.path.basename(output))
    last_chunk = started
    try:
        order = iter(frames)
        upcoming = next(order, None)
        while len(reports) < len(parts) or upcoming is not None:
            try:
                what, value = inbox.get(timeout=POLL)
            except queue.Empty:
                what, value = None, None
            fresh = []
            if what == "event":
                if value.get("kind") == "start":
                    runs += 1
                elif value.get("frame") in wanted and value["frame"] not in done:
                    fresh.append(value["frame"])
            elif what == "done":
                fut, part = futures[value]
                try:
                    result = fut.result()
                except Exception as exc:
                    raise _lost(exc, part) from None
                if isinstance(result, ChunkFailure):
                    raise WorkerError(result.text)
                reports[part[0]] = result
                last_chunk = time.perf_counter()
                fresh.extend(f for f in part if f not in done)
            for f in fresh:
                done.add(f)
                if bar is not None:
                    bar.advance(bar.task)
                if on_frame is not None:
                    on_frame(f, len(done), len(frames))
            # the output follows in frame order, as far as the frames are there
            while upcoming is not None and upcoming in done:
                if sink is not None:
                    sink.write(upcoming, _read_frame(job.target % upcoming, size))
                upcoming = next(order, None)
        if sink is not None:
            sink.close()
            files = sink.written
        else:
            files = [job.target % f for f in frames]
    except BaseException:
        client.cancel([fut for fut, _ in futures.values()])
        raise
    finally:
        if bar is not None:
            bar.stop()
        for call in (lambda: client.unsubscribe_topic(job.topic), lambda: client.unregister_worker_plugin(stage)):
            try:
                call()
            except Exception:
                pass
    end = time.perf_counter()
    return FarmResult(output, len(frames), end - started, files,
                      tuple(reports[p[0]] for p in parts), runs, threads, startup, end - last_chunk)


def _read_frame(path: str, size) -> np.ndarray:
    """A raw frame a worker wrote, removed once read (the folder goes at the end anyway)."""
    waited = 0.0
    while True:
        try:
            pixels = np.load(path, allow_pickle=False)
            break
        except FileNotFoundError:
            # a network folder may show a file renamed into place by another machine a little late
            if waited >= READ_PATIENCE:
                raise CharliFileError(f"the rendered frame {path} is not there",
                                      hint="the folder of the output must be shared by the client and "
                                           "every worker, at the same path", file=path) from None
            time.sleep(0.05)
            waited += 0.05
        except (OSError, ValueError) as exc:
            raise CharliFileError(f"cannot read the rendered frame: {getattr(exc, 'strerror', None) or exc}", file=path) from None
    try:
        os.unlink(path)
    except OSError:
        pass
    w, h = size
    if pixels.shape != (h, w, 3) or pixels.dtype != np.uint8:
        raise CharliFileError(f"the rendered frame {path} is {pixels.shape} {pixels.dtype}, not ({h}, {w}, 3)",
                              file=path)
    return pixels

