"""The kernel: one scene description, its settings and registry, and its realisation at an instant.

    k = charli.load("scene.charli")
    k.goto_frame(12)
    for record in k.realisation: ...

Loading parses, resolves and compiles the script (the Python code of each
generated expression function is compiled when it is first called:
`charli.kernel.codegen.lazy`); `goto_time` / `goto_frame` traverse it at
that instant. Caches survive between updates, so an update
after the first costs what changed (thesis §3.4.4). Changing a setting that
affects the realisation drops the compiled program and its caches.
"""

from __future__ import annotations

import math
import os

from ..errors import MAX_TIME, CharliError, CharliEvaluationError
from ..lang.load import read_description
from ..lang.writer import write
from ..scene.description import Description
from ..types.assets import Assets
from .control import MotionControl
from .fragments import Instant
from .editing import EditingMixin
from .extent import check_extent
from .loopedit import add_swaps
from .program import Program
from .collector import paused_collector
from .realisation import Changes, Realisation
from .registry import Registry
from .settings import Settings, check_fps
from .textedit import UNPLACED
from .traverse import Traversal
from ..lang.declare import plan_add_script
from ..fileio import read_text


class Kernel(EditingMixin):
    """A loaded scene: description, registry, settings, and the realisation of the current instant."""

    def __init__(self, description: Description, registry: Registry | None = None, *, fps: float = 24,
                 max_records: int = 5_000_000, max_depth: int = 10_000, use_prototypes: bool = False,
                 resolution: int = 24, base_dir: str = ".") -> None:
        self.description = description
        self.registry = registry if registry is not None else Registry.default()
        self.settings = Settings(fps, max_records, max_depth, use_prototypes, resolution, base_dir,
                                 description.assets)
        self._program: Program | None = None
        self._traversal: Traversal | None = None
        self._registry_version = -1
        self._autocaster = None
        self._updates = 0
        self._edited: set = set()        # nodes whose bodies were edited since the last update
        self._edited_items: set = set()  # items changed by those edits (compiled afresh)
        self._realisation: Realisation | None = None
        self._superseded: Realisation | None = None  # the realisation a dropped cache last showed
        self._motion: MotionControl | None = None  # the script's controllers, when it declares any
        self._time = 0.0                            # the instant asked for (goto_time, goto_frame)
        self._frame = 0
        # the last update's counters (traverse.py's), with programs_compiled and statements_compiled
        # (the compiling done for it), functions_compiled (the generated Python functions compiled since
        # the update before: each when first called, `charli.kernel.codegen.lazy`) and, after
        # realisation_for, autocasts_performed (that call's casts)
        self.stats: dict[str, int] = {}
        self._compiled = [0, 0]  # programs and statements compiled since the last update (for stats)
        self._functions_seen: tuple = (None, 0)  # (program, its functions compiled) at the last update

    # -------------------------------------------------------------------- settings
    @property
    def fps(self) -> float:
        return self.settings.fps

    @fps.setter
    def fps(self, value: float) -> None:
        self.settings.fps = check_fps(value)
        self._invalidate()

    @property
    def use_prototypes(self) -> bool:
        return self.settings.use_prototypes

    @use_prototypes.setter
    def use_prototypes(self, value: bool) -> None:
        self.settings.use_prototypes = bool(value)
        self._invalidate()

    @property
    def max_records(self) -> int:
        return self.settings.max_records

    @max_records.setter
    def max_records(self, value: int) -> None:
        self.settings.max_records = int(value)
        self._invalidate()

    @property
    def max_depth(self) -> int:
        return self.settings.max_depth

    @max_depth.setter
    def max_depth(self, value: int) -> None:
        self.settings.max_depth = int(value)

    def _invalidate(self) -> None:
        """Forget the compiled program and every cache: the next update is a fresh traversal."""
        self._program = None
        self._traversal = None
        if self._realisation is not None:  # the next realisation's change report is against it
            self._superseded = self._realisation
        self._realisation = None
        self._autocaster = None
        self._motion = None  # captures are per frame: a new frame rate or binding starts them again

    # -------------------------------------------------------------------- time
    @property
    def time(self) -> float:
        return self._time

    @property
    def frame(self) -> int:
        return self._frame

    def goto_time(self, t: float) -> Realisation:
        """Update the realisation for time t (seconds); the frame is the one under way at t."""
        try:
            t = float(t)
        except OverflowError:
            t = math.inf
        if not math.isfinite(t) or abs(t) > MAX_TIME:
            raise CharliEvaluationError(f"time must be a finite number of seconds of at most {MAX_TIME:g} "
                                        f"in size, not {t!r}")
        self._time = t
        self._frame = math.floor(t * self.settings.fps + 1e-9)
        return self._update()

    def goto_frame(self, n: int) -> Realisation:
        """Update the realisation for frame n (time n / fps)."""
        if isinstance(n, float) and not n.is_integer():
            raise CharliEvaluationError(f"a frame is a whole number, not {n!r}")
        n = int(n)
        if abs(n) > MAX_TIME * self.settings.fps:
            raise CharliEvaluationError(f"frame {n:.6g} is too far: a frame's time is at most {MAX_TIME:g} s "
                                        "in size")
        self._frame = n
        self._time = self._frame / self.settings.fps
        return self._update()

    def _update(self) -> Realisation:
        """Realise the kernel's current instant (`time`, `frame`), with its controllers' values."""
        if self._program is None or self._edited or self.registry.version != self._registry_version:
            self._prepare()
        channels, key, wakes = {}, None, 0
        if self.description.root.controls:
            if self._motion is None:
                self._motion = MotionControl(self, self.description.root.controls)
            before = self._motion.wakes
            channels, key = self._motion.channels_for(self._frame)  # may run the event list (and traverse)
            wakes = self._motion.wakes - before
        realisation = self._realise(Instant(self._time, self._frame, key), channels)
        self.stats["controller_wakes"] = wakes
        return realisation

    def _prepare(self) -> None:
        """Bring the compiled program up to date with the registry and the edits made since the last update."""
        if self._program is not None and self.registry.version != self._registry_version:
            # names are bound to registered types at load: bind them again (a type may have been
            # replaced or removed; an unknown name is reported as at load)
            source = self.description.source
            self.description = read_description(write(self.description),
                                                source.filename if source is not None else "<string>",
                                                self.registry, include_dirs=self.description.include_dirs,
                                                assets=self.description.assets)
            self._invalidate()
            self.__dict__["_unsynced"] = UNPLACED  # (the description is the canonical text's now)
        if self._motion is not None and self._edited:
            self._motion.edited(self._edited)
        self._recompile()

    def _realise(self, instant: Instant, channels: dict) -> Realisation:
        """Make the realisation of `instant` the kernel's: replayed when it was realised from the same
        capture before, else patched or rebuilt. The kernel's own instant (`time`, `frame`) is not touched:
        controllers realise other instants through here while the kernel moves to its own."""
        traversal = self._traversal
        previous = self._realisation
        if previous is None:  # (after the caches were dropped: still what the last update showed)
            previous, self._superseded = self._superseded, None
        replay = traversal.frames.get(instant) if instant.key is not None else None
        if replay is not None:
            records, prims, world = replay
            patched = False
            traversal.live = None  # what is shown is no longer the live realisation: rebuild next
            traversal.stats = {"records_evaluated": 0, "records_rebuilt": 0, "subtrees_skipped": 0,
                               "instances": 0, "casts_performed": 0, "patched": 0, "statements_batched": 0,
                               "spliced": 0, "swapped": 0, "frames_replayed": 1}
        else:
            records, prims, world, patched = traversal.run(instant, channels)
            if instant.key is not None and instant.key[0] == "capture":
                traversal.remember(instant, records, prims, world)
        if patched:
            realisation = Realisation(records, prims, world, previous=previous, dirty=traversal.dirty,
                                      changes=traversal.spliced)
        elif previous is not None and replay is None and traversal.patch_failed:
            # a patch that failed part way wrote into the previous realisation's lists and world:
            # compared with it, changes would go unreported; every primitive is reported replaced
            realisation = Realisation(records, prims, world, changes=Changes(
                True, {}, tuple(range(len(prims))), tuple(range(len(previous.prims)))))
        else:
            if previous is not None and replay is None:
                # a rebuild may reuse arrays the previous one reads: keep what a diff against it needs
                # (after a replay nothing writes into them any more: the next update rebuilds)
                previous.attributes()
            realisation = Realisation(records, prims, world, previous=previous)
        self._updates += 1
        realisation.update = self._updates  # `changes` tells what changed since update - 1
        realisation.instant = instant
        self._realisation = realisation
        self.stats = dict(traversal.stats)
        self.stats["programs_compiled"], self.stats["statements_compiled"] = self._compiled
        self._compiled = [0, 0]
        program, seen = self._functions_seen
        compiles = self._program.ec.compiles
        self.stats["functions_compiled"] = compiles - (seen if program is self._program else 0)
        self._functions_seen = (self._program, compiles)
        return realisation

    def realisation_for(self, accepts) -> Realisation:
        """The current realisation with every primitive a renderer does not accept cast into one it
        does (cached; blobs are polygonised together, so they blend). A primitive beyond what renderers
        take (`charli.kernel.extent`) is an error at its statement."""
        if self._autocaster is None:
            from .autocast import AutoCaster

            self._autocaster = AutoCaster(self.registry, self.settings)
        import numpy as np

        realisation = self.realisation
        with np.errstate(over="ignore", invalid="ignore", divide="ignore"):  # (what overflows is refused:)
            before = self._autocaster.casts_performed
            r = self._autocaster.realisation_for(realisation, frozenset(accepts))
        self.stats["autocasts_performed"] = self._autocaster.casts_performed - before
        check_extent(r, self.description.source)  # (what renderers take: charli.kernel.extent)
        return r

    @property
    def realisation(self) -> Realisation:
        """The realisation of the current instant (traversed at time 0 if no update was asked for)."""
        if self._realisation is None:
            self._update()
        return self._realisation

    def compile(self) -> None:
        """Compile now (loading does it lazily): load-time errors of evaluation surface here."""
        self._recompile()

    def _recompile(self, program: Program | None = None) -> None:
        """Compile what the edits since the last update changed (everything, when nothing is compiled;
        `program` when one was compiled for the description already)."""
        if self._program is not None and self._edited:
            before = self._program.statements_compiled
            affected = self._program.recompile(self._edited, self._edited_items,
                                               self.__dict__.pop("_facts_kept", False),
                                               self.__dict__.pop("_edited_whole", set()))
            self._compiled[1] += self._program.statements_compiled - before
            if affected is None:
                self._invalidate()
            elif self._program.swaps is not None and self._traversal.live is not None:
                # statements swapped inside loops: written into the live realisation at the next update
                self._traversal.invalidate(affected, keep_live=True)
                add_swaps(self._traversal.swaps, self._program.swaps)
            else:
                self._traversal.invalidate(affected)
        self._edited.clear()
        self._edited_items.clear()
        self.__dict__.pop("_facts_kept", None)
        self.__dict__.pop("_edited_whole", None)
        if self._program is None:
            self._program = program or Program(self.description, self.registry, self.settings)
            self._compiled[0] += 1
            self._compiled[1] += self._program.statements_compiled
            self._traversal = Traversal(self._program, self.settings)
            self._registry_version = self.registry.version

    # -------------------------------------------------------------------- motion control
    def run(self, frames, on_frame=None) -> None:
        """Step through `frames` (a count from frame 0, or a range), realising each in turn.

        Controllers run through the event list as far as the frames need and
        capture every frame; frames captured before are replayed without waking
        them. `on_frame(realisation, frame)` is called after each frame.
        """
        frames = range(frames) if isinstance(frames, int) else frames
        for n in frames:
            r = self.goto_frame(n)
            if on_frame is not None:
                on_frame(r, n)

    @property
    def controllers(self) -> dict:
        """The script's controllers by name (their live state); empty when it declares none."""
        m = self._motion_control()
        return dict(m.controllers) if m is not None else {}

    @property
    def stale(self) -> dict[str, str]:
        """Controllers whose capture an edit has made stale, with the reason; empty when all are fresh."""
        m = self._motion_control()
        return dict(m.stale) if m is not None else {}

    def captured(self, name: str) -> dict[int, dict]:
        """The capture of one controller: frame -> channel -> value (a float, or a list per item)."""
        m = self._motion_control()
        if m is None or name not in m.controls:
            known = ", ".join(m.controls) if m is not None and m.controls else "none"
            raise CharliEvaluationError(f"no controller `{name}` (the script declares: {known})")
        return {n: c[name] for n, c in sorted(m.captures.items())}

    def rerun(self) -> Realisation:
        """Drop every capture and run the controllers again, up to the current frame."""
        m = self._motion_control()
        if m is not None:
            self._traversal = Traversal(self._program, self.settings)  # cached fragments held old values
            self._realisation = None
            m.reset()
        return self._update()

    def _motion_control(self) -> "MotionControl | None":
        if self.description.root.controls and self._motion is None:
            self.compile()
            self._motion = MotionControl(self, self.description.root.controls)
        return self._motion

    # -------------------------------------------------------------------- script
    def render(self, output, **options):
        """Render frames into a file (`charli.render.render`: a video, a GIF, PNG frames or one
        picture); the result shows the picture or video inline in a notebook."""
        from ..render import render  # the renderers sit above the kernel: imported when asked for

        return render(self, output, **options)

    def to_script(self) -> str:
        """The scene description written as canonical Charli source (`include`s kept as written)."""
        return write(self.description)

    def add_script(self, source_or_path) -> None:
        """Read a script in and add it to the scene description (thesis §3.5.1), one undoable edit.

        A path (a str ending in `.charli`, or an `os.PathLike`) is added as `include "path";` at
        the end of the script, so to_script() names the file; Charli source text is added as
        written: its variables, definitions and statements after the script's own."""
        self._planned("add script", plan_add_script, self.registry, source_or_path)


def loads(source: str, filename: str = "<string>", *, registry: Registry | None = None, include_dirs=(),
          files: dict[str, bytes] | None = None, **options) -> Kernel:
    """A kernel for Charli source text; `options` are the kernel settings (fps, max_records, ...).

    include_dirs: folders `include` looks in after the including file's and `CHARLI_PATH`'s;
    files: contents of files by absolute path, read instead of the disk (the farm's workers get
    the scene's included scripts and mesh files so)."""
    registry = registry if registry is not None else Registry.default()
    with paused_collector(kept=True):  # (millions of objects for a large script: charli.kernel.collector)
        description = read_description(source, filename, registry, include_dirs=include_dirs,
                                       assets=Assets(files))
        options.setdefault("base_dir", os.path.dirname(os.path.abspath(filename)) if filename != "<string>" else ".")
        k = Kernel(description, registry, **options)
        k.compile()
    return k


def load(path: str | os.PathLike, **options) -> Kernel:
    """A kernel for a Charli script file."""
    path = os.fspath(path)
    return loads(read_text(path), path, **options)


__all__ = ["Kernel", "load", "loads", "CharliError"]
