"""Where rendered frames go: video files, GIFs, PNG sequences, single pictures, all written atomically.

    with sink_for("out/h.mp4", fps=24, size=(1280, 720)) as sink:
        for n in frames:
            sink.write(n, pixels)           # (H, W, 3) uint8
    # the file appears, complete, only when the block ends without an error

Outputs, chosen by the name:

- `.mp4`: H.264 (libx264, yuv420p, CRF 18, preset "veryfast"), `+faststart`;
- `.webm`: VP9 (libvpx-vp9, yuv420p, CRF 32, realtime deadline);
- `.gif`: Pillow, 256 colours per frame, looping; frame times rounded to
  the GIF's centiseconds without drifting; Pillow merges identical
  consecutive frames into one longer frame. The frames are kept in memory
  (W x H bytes each) until the file is written;
- a pattern such as `frames/%04d.png` (printf style, filled with the frame
  number, not the index from 0): one PNG per frame, the folder made when
  missing;
- `.png`: one picture (one frame).

Encoding uses PyAV (FFmpeg) for video. H.264 and VP9 in yuv420p need even
widths and heights; an odd size is refused with the nearest even one named.

Atomic: a video or GIF is written to a hidden temporary file in the target's
folder and moved over the target with `os.replace` once complete; each PNG
likewise. An error or Ctrl-C (KeyboardInterrupt) before that removes the
temporary file, so no half-written file is left behind (the frames of a PNG
sequence already written stay: each of them is complete).
"""

from __future__ import annotations

from abc import ABC, abstractmethod

import io
import os
import queue
import tempfile
import threading
from fractions import Fraction
from pathlib import Path

import numpy as np

from ..errors import CharliError, CharliFileError
from ..fileio import write_atomic, write_target

VIDEO_FORMATS = {".mp4": ("mp4", "libx264"), ".webm": ("webm", "libvpx-vp9")}
OUTPUTS = ".mp4, .webm, .gif, .png, .svg, or a PNG sequence pattern such as frames/%04d.png"
PNG_COMPRESSION = 1   # zlib level for PNG frames: under half the default's time, files no larger for these pictures


def is_pattern(path: str) -> bool:
    return "%" in os.path.basename(os.fspath(path))


def output_kind(path) -> str:
    """"mp4", "webm", "gif", "png", "svg" or "sequence" for an output name, or a CharliError."""
    path = os.fspath(path)
    ext = os.path.splitext(path)[1].lower()
    if is_pattern(path):
        if ext != ".png":
            raise CharliError(f"a frame sequence is a pattern of PNG files such as frames/%04d.png, not {path!r}")
        try:
            path % 1
        except (TypeError, ValueError):
            raise CharliError(f"{path!r} is not a pattern with one number in it, such as frames/%04d.png") \
                from None
        return "sequence"
    kinds = {".mp4": "mp4", ".webm": "webm", ".gif": "gif", ".png": "png", ".svg": "svg"}
    if ext not in kinds:
        raise CharliError(f"cannot tell what to write to {path!r} from its name", hint=f"write {OUTPUTS}")
    return kinds[ext]


def _temp_beside(target: Path) -> str:
    target = write_target(target)  # (a symlink's target is written; the link stays)
    directory = target.parent if str(target.parent) else Path(".")
    try:
        directory.mkdir(parents=True, exist_ok=True)
        fd, tmp = tempfile.mkstemp(prefix=f".{target.name}.", suffix=".part", dir=directory)
    except OSError as exc:
        raise CharliFileError(f"cannot write: {exc.strerror or exc}", file=str(target)) from None
    os.close(fd)
    return tmp


def _commit(tmp: str, target: Path) -> None:
    shown, target = target, write_target(target)
    try:
        with open(tmp, "rb+") as f:
            os.fsync(f.fileno())
        os.chmod(tmp, target.stat().st_mode & 0o7777 if target.exists() else 0o644)
        os.replace(tmp, target)
    except OSError as exc:
        _remove(tmp)
        raise CharliFileError(f"cannot write: {exc.strerror or exc}", file=str(shown)) from None


def _remove(tmp: str | None) -> None:
    if tmp:
        try:
            os.unlink(tmp)
        except OSError:
            pass


class FrameSink(ABC):
    """Base of outputs: `write(frame_number, pixels)` each frame, then `close()` (or `abort()`).

    As a context manager it closes when the block ends normally and aborts
    when it ends with an exception, KeyboardInterrupt included.
    """

    def __init__(self, path, fps: float, size: tuple[int, int]) -> None:
        self.path = Path(path)
        self.fps = float(fps)
        self.size = (int(size[0]), int(size[1]))
        self.frames = 0
        self.written: list[str] = []  # the files made so far (complete ones only)

    @abstractmethod
    def write(self, frame: int, pixels: np.ndarray) -> None:
        """Add one frame's (H, W, 3) uint8 pixels."""

    def close(self) -> None:
        """Finish and move the output into place."""

    def abort(self) -> None:
        """Drop whatever is incomplete."""

    def _check(self, pixels: np.ndarray) -> np.ndarray:
        w, h = self.size
        if pixels.shape != (h, w, 3) or pixels.dtype != np.uint8:
            raise CharliError(f"a frame of {self.path} must be a ({h}, {w}, 3) uint8 array, "
                              f"not {pixels.shape} {pixels.dtype}")
        return pixels

    def __enter__(self) -> "FrameSink":
        return self

    def __exit__(self, exc_type, exc, tb) -> None:
        if exc_type is None:
            self.close()
        else:
            self.abort()


class VideoSink(FrameSink):
    """An MP4 (H.264) or WebM (VP9) file encoded with PyAV.

    Frames are converted to yuv420p and encoded on a worker thread (FFmpeg
    works without Python's lock), so the next frame is rendered meanwhile; an
    encoding error surfaces at the next `write` or at `close`.
    """

    def __init__(self, path, fps: float, size: tuple[int, int], kind: str = "mp4") -> None:
        super().__init__(path, fps, size)
        w, h = self.size
        if w % 2 or h % 2:
            even = f"{w + w % 2}x{h + h % 2}"
            raise CharliError(f"{kind} video needs an even width and height (yuv420p), not {w}x{h}",
                              hint=f"use --size {even}", file=str(self.path))
        try:
            import av
        except ImportError as exc:
            raise CharliError(f"writing video needs the av package (PyAV): {exc}", hint="pip install av") \
                from None
        self._av = av
        fmt, codec = VIDEO_FORMATS["." + kind]
        self._tmp = _temp_beside(self.path)
        rate = Fraction(self.fps).limit_denominator(1001)
        try:
            options = {"movflags": "+faststart"} if kind == "mp4" else {}
            self._container = av.open(self._tmp, "w", format=fmt, options=options)
            stream = self._container.add_stream(codec, rate=rate)
            stream.width, stream.height = w, h
            stream.pix_fmt = "yuv420p"
            if kind == "mp4":
                stream.options = {"crf": "18", "preset": "veryfast"}
            else:
                stream.options = {"crf": "32", "b": "0", "deadline": "realtime", "cpu-used": "8",
                                  "row-mt": "1"}
            stream.codec_context.time_base = 1 / rate
            self._stream = stream
        except Exception as exc:  # PyAV's errors are FFmpeg's, all of them about this output
            self.abort()
            raise CharliFileError(f"cannot write: {getattr(exc, 'strerror', None) or exc}", file=str(self.path)) from None
        self._queue: queue.Queue = queue.Queue(maxsize=2)
        self._error: BaseException | None = None
        self._stopping = False
        self._thread = threading.Thread(target=self._work, name="charli-encoder", daemon=True)
        self._thread.start()

    def _work(self) -> None:
        while True:
            item = self._queue.get()
            if item is None:
                return
            if self._error is not None or self._stopping:
                continue
            try:
                n, pixels = item
                vf = self._av.VideoFrame.from_ndarray(pixels, format="rgb24")
                vf.pts = n
                self._mux(vf)
            except BaseException as exc:  # handed to the thread that writes
                self._error = exc

    def _raise(self) -> None:
        if self._error is not None:
            raise self._error

    def write(self, frame: int, pixels: np.ndarray) -> None:
        self._raise()
        self._queue.put((self.frames, self._check(pixels)))
        self.frames += 1

    def _join(self) -> None:
        thread = getattr(self, "_thread", None)
        if thread is not None and thread.is_alive():
            self._queue.put(None)
            thread.join()

    def _mux(self, vf) -> None:
        try:
            for packet in self._stream.encode(vf):
                self._container.mux(packet)
        except self._av.FFmpegError as exc:
            raise CharliFileError(f"cannot write: {getattr(exc, 'strerror', None) or exc}", file=str(self.path)) from None

    def close(self) -> None:
        if self._container is None:
            return
        try:
            self._join()
            self._raise()
            self._mux(None)
            self._container.close()
        except BaseException:
            self.abort()
            raise
        self._container = None
        _commit(self._tmp, self.path)
        self._tmp = None
        self.written.append(str(self.path))

    def abort(self) -> None:
        self._stopping = True
        self._join()
        container, self._container = getattr(self, "_container", None), None
        if container is not None:
            try:
                container.close()
            except Exception:
                pass
        _remove(getattr(self, "_tmp", None))
        self._tmp = None


class GifSink(FrameSink):
    """An animated GIF (Pillow), looping, 256 colours per frame."""

    def __init__(self, path, fps: float, size: tuple[int, int]) -> None:
        super().__init__(path, fps, size)
        self._images: list = []

    def write(self, frame: int, pixels: np.ndarray) -> None:
        from PIL import Image

        img = Image.fromarray(self._check(pixels), "RGB")
        self._images.append(img.quantize(256, method=Image.Quantize.FASTOCTREE))
        self.frames += 1

    def durations(self) -> list[int]:
        """Each frame's time in milliseconds, whole centiseconds, without drift."""
        ends = [round((i + 1) * 100.0 / self.fps) for i in range(self.frames)]
        return [max(1, e - s) * 10 for s, e in zip([0, *ends[:-1]], ends)]

    def close(self) -> None:
        if not self._images:
            raise CharliError(f"no frames to write to {self.path}")
        tmp = _temp_beside(self.path)
        try:
            first, *rest = self._images
            first.save(tmp, format="GIF", save_all=True, append_images=rest, duration=self.durations(),
                       loop=0, optimize=False)
        except BaseException as exc:
            _remove(tmp)
            if isinstance(exc, OSError):
                raise CharliFileError(f"cannot write: {getattr(exc, 'strerror', None) or exc}", file=str(self.path)) from None
            raise
        _commit(tmp, self.path)
        self._images = []
        self.written.append(str(self.path))

    def abort(self) -> None:
        self._images = []


def png_bytes(pixels: np.ndarray) -> bytes:
    """The pixels as a PNG file's bytes."""
    from PIL import Image

    buf = io.BytesIO()
    Image.fromarray(pixels, "RGB").save(buf, format="PNG", compress_level=PNG_COMPRESSION)
    return buf.getvalue()


class PNGSequenceSink(FrameSink):
    """One PNG per frame, named by filling a pattern (`frames/%04d.png`) with the frame number."""

    def __init__(self, path, fps: float, size: tuple[int, int]) -> None:
        super().__init__(path, fps, size)
        self.pattern = os.fspath(path)
        folder = os.path.dirname(self.pattern % 0)
        if folder:
            try:
                os.makedirs(folder, exist_ok=True)
            except OSError as exc:
                raise CharliFileError(f"cannot make the folder {folder}: {exc.strerror or exc}",
                                      file=folder) from None

    def write(self, frame: int, pixels: np.ndarray) -> None:
        name = self.pattern % frame
        write_atomic(name, png_bytes(self._check(pixels)))
        self.written.append(name)
        self.frames += 1


class PNGSink(FrameSink):
    """One picture: the first (and only) frame written."""

    def write(self, frame: int, pixels: np.ndarray) -> None:
        if self.frames:
            raise CharliError(f"{self.path} holds one picture; write frames to a pattern such as "
                              f"frames/%04d.png")
        self._pixels = self._check(pixels)
        self.frames = 1

    def close(self) -> None:
        if self.frames:
            write_atomic(self.path, png_bytes(self._pixels))
            self.written.append(str(self.path))


def sink_for(path, fps: float, size: tuple[int, int]) -> FrameSink:
    """The output for a file name (see the module's documentation for the kinds)."""
    kind = output_kind(path)
    if kind in ("mp4", "webm"):
        return VideoSink(path, fps, size, kind)
    if kind == "gif":
        return GifSink(path, fps, size)
    if kind == "sequence":
        return PNGSequenceSink(path, fps, size)
    if kind == "png":
        return PNGSink(path, fps, size)
    raise CharliError(f"{path} is a vector drawing: render it with the svg renderer")
