"""Running a script's controllers against its kernel: the event list, captures, replay, staleness.

The kernel owns one `MotionControl` when its script declares controllers.
Controllers start at time 0 and only go forward (the event list refuses the
past), so the channels of frame n are known once the event list has passed
frame n's notice; each frame notice *captures* every channel (thesis §4.2: one
value per frame). Showing a frame again replays its capture without waking a
controller. Between frames, and before the first, a controller track holds
the capture of the frame under way (as `step` would).

What each controller reads of the realisation is recorded (the instance
paths it asked for, or everything when it read the realisation as a whole).
An edit to a definition those paths pass through, or anything for a
controller that read everything, makes its capture *stale*: the kernel keeps
showing the capture, says so (`stale`, and a `CaptureStale` warning), and
`rerun()` drops the captures so the controllers run again.
"""

from __future__ import annotations

import math
import warnings
from typing import Any, Callable

import numpy as np

from ..errors import CharliBudgetError, CharliError, CharliEvaluationError, did_you_mean
from ..motion.controller import Controller, check_arguments, snapshot
from ..motion.events import CONTROLLER, FRAME, EventList
from ..scene import description as D
from .codegen import ExprCompiler
from .runtime import Runtime
from .records import expr_span, unplaced_span
from .fragments import Instant


class CaptureStale(UserWarning):
    """A controller's capture was made from inputs that an edit has since changed."""


class _Context:
    """The `ControlContext` one controller sees."""

    def __init__(self, motion: "MotionControl", name: str, args_fn: Callable) -> None:
        self.motion = motion
        self.name = name
        self._args_fn = args_fn
        self.fps = motion.kernel.fps
        self.frame_dt = 1.0 / self.fps

    @property
    def time(self) -> float:
        return self.motion.events.now

    def args(self) -> tuple:
        """The declaration's arguments evaluated now, with the defaults of those left out."""
        t = self.time
        c = self.motion.controls[self.name]
        source = self.motion.kernel.description.source
        try:
            given = self._args_fn(None, _ArgsContext(t, math.floor(t * self.fps + 1e-9)))
        except CharliError as err:
            raise err.placed(source, *unplaced_span(c, (c.start, c.end))) from None
        params = c.kind.params
        if len(given) < len(params) and not params[-1].variadic:
            given += tuple(float(p.default) if isinstance(p.default, (int, float)) else p.default
                           for p in params[len(given):])
        return self.within_budget(c, source, check_arguments(c.kind, given))

    def within_budget(self, c, source, args: tuple) -> tuple:
        """The arguments of declaration `c`, refused (at the argument) when they ask for more items
        than `max_records`: the items' channels are captured at every frame, so this is checked
        before any is made."""
        kind = c.kind
        if kind.count is None:
            return args
        i = next(i for i, p in enumerate(kind.params) if p.name == kind.count)
        limit = self.motion.kernel.settings.max_records
        if i < len(args) and type(args[i]) is float and args[i] > limit:
            at = expr_span(c.args[i], (c.start, c.end)) if i < len(c.args) else (c.start, c.end)
            raise CharliBudgetError(f"argument {i + 1} of `{kind.name}` ({kind.count}) asks for "
                                    f"{args[i]:,.0f} {kind.item_noun}s, more than max_records ({limit:,})",
                                    source, *at)
        return args

    def schedule(self, time: float, action: Callable[[], Any], priority: int = CONTROLLER,
                 label: str = "") -> None:
        self.motion.events.schedule(time, self.motion.waking(self.name, action), priority,
                                    owner=self.name, label=label or self.name)

    def every(self, interval: float, action: Callable[[], Any], label: str = "") -> None:
        """Run `action` at now + k·interval for k = 1, 2, ... (exact multiples: no drift over a long run)."""
        if not (interval > 0 and math.isfinite(interval)):
            raise CharliEvaluationError(f"a controller's step must be a positive time, not {interval!r}")
        start = self.time
        fps = self.fps
        k = [0]

        def at(j: int) -> float:
            t = start + j * interval
            f = round(t * fps)
            return f / fps if abs(t * fps - f) < 1e-6 else t  # on a frame's time exactly, when it is one

        def tick():
            action()
            k[0] += 1
            self.schedule(at(k[0] + 1), tick, label=label)

        self.schedule(at(1), tick, label=label)

    @property
    def realisation(self):
        self.motion.reads.setdefault(self.name, set()).add("*")
        return self.motion.realisation_now()

    def world_matrix(self, path: str, at: float | None = None) -> np.ndarray:
        """The world matrix of the instance at `path` (`body/upper_body/arm#2`), now or at time `at`.

        Reading another instant realises the scene then with the controllers'
        current values: right for inputs that do not depend on the controllers
        (a keyframed hand), which is what a controller stepping between frames
        may read ahead instead of realising the scene at every sub-step.
        """
        m, nodes = self.motion.instance(path, self.time if at is None else float(at))
        self.motion.reads.setdefault(self.name, set()).update(nodes)
        return m

    def position(self, path: str, at: float | None = None) -> np.ndarray:
        """Where the origin of the instance at `path` is, in world coordinates (now, or at time `at`)."""
        return self.world_matrix(path, at)[:3, 3].copy()


class _ArgsContext:
    """The context a controller's arguments are evaluated in, as compiled code reads it: a time and a frame."""

    __slots__ = ("time", "frame", "channels")

    def __init__(self, time: float, frame: int) -> None:
        self.time = time
        self.frame = float(frame)
        self.channels = {}


class MotionControl:
    """The controllers of one kernel, their event list and their captures."""

    def __init__(self, kernel, controls: list[D.Control]) -> None:
        self.kernel = kernel
        self.controls = {c.name: c for c in controls}
        ec = ExprCompiler(None, Runtime(kernel.description.source), kernel.registry, kernel.fps, {})
        self._arg_fns = {c.name: ec.function(c.args, kernel.description.root) for c in controls}
        self.captures: dict[int, dict[str, dict]] = {}
        self.reads: dict[str, set] = {}
        self.stale: dict[str, str] = {}
        self.wakes = 0            # controller actions run (a replayed frame wakes none)
        self.generation = 0       # bumped when captures are dropped
        self.running = False      # inside the event list: tracks read the controllers' live values
        self._live_gen = 0
        self.events = EventList(0.0)
        self.controllers: dict[str, Controller] = {}
        self.contexts: dict[str, _Context] = {}
        self.next_frame = 0
        self.started = False      # `reset()` starts the controllers (the kernel calls it once it holds us)

    # -------------------------------------------------------------------- lifecycle
    def reset(self) -> None:
        """Forget the captures and start every controller again at time 0."""
        self.captures.clear()
        self.reads.clear()
        self.stale.clear()
        self.generation += 1
        self.events = EventList(0.0)
        self.controllers: dict[str, Controller] = {}
        self.contexts: dict[str, _Context] = {}
        self.next_frame = 0
        self.running = True
        self.started = True
        try:
            for name, c in self.controls.items():
                ctl = c.kind(name)
                ctx = _Context(self, name, self._arg_fns[name])
                self.controllers[name] = ctl
                self.contexts[name] = ctx
                try:
                    ctl.prepare(ctx.args())
                except (CharliError, ArithmeticError) as err:
                    raise self._placed(err, c) from None
            for name, c in self.controls.items():
                try:
                    self.controllers[name].start(self.contexts[name])
                except (CharliError, ArithmeticError) as err:
                    raise self._placed(err, c) from None
        except BaseException:
            self.started = False  # (half started: the next update starts them again, and fails alike)
            raise
        finally:
            self.running = False

    def _placed(self, err: BaseException, c: D.Control) -> CharliError:
        if isinstance(err, ArithmeticError):  # (numbers a simulation cannot take: an error of the script)
            err = CharliEvaluationError(f"`{c.kind_name}` cannot go on with these numbers "
                                        f"({type(err).__name__}: {err})")
        if err.frame is None:  # (the instant the event list had reached)
            err.frame = math.floor(self.events.now * self.kernel.fps + 1e-9)
        return err.placed(self.kernel.description.source, c.start, c.end)

    def waking(self, name: str, action: Callable[[], Any]) -> Callable[[], Any]:
        def run():
            self.wakes += 1
            self._live_gen += 1
            try:
                action()
            except (CharliError, ArithmeticError) as err:
                raise self._placed(err, self.controls[name]) from None
        return run

    # -------------------------------------------------------------------- values
    def live(self) -> dict[str, dict]:
        """Every controller's channels as they are now (the event list's current time)."""
        out = {}
        for name, ctl in self.controllers.items():
            try:
                out[name] = snapshot(ctl.values())
            except (CharliError, ArithmeticError) as err:
                raise self._placed(err, self.controls[name]) from None
        return out

    def channels_for(self, frame: int) -> tuple[dict, Any]:
        """(channels, generation key) to realise `frame` with: its capture, running the event list to it."""
        if not self.started:
            self.reset()
        if self.running:
            return self.live(), ("live", self.generation, self._live_gen)
        if frame < 0:
            frame = 0  # before the start, tracks hold the first frame's values
        if frame not in self.captures:
            self.advance(frame)
        return self.captures[frame], ("capture", self.generation, frame)

    def advance(self, frame: int) -> None:
        """Step the event list up to and including frame `frame`'s notice, capturing each frame on the way."""
        fps = self.kernel.fps
        self.running = True
        try:
            while self.next_frame <= frame:
                n = self.next_frame
                self.events.schedule(n / fps, lambda n=n: self._capture(n), FRAME, label=f"frame {n}")
                self.next_frame += 1
                self.events.run_until(n / fps, FRAME)
        except BaseException:
            self.started = False  # (a controller failed mid-step: the next update starts them again)
            raise
        finally:
            self.running = False

    def _capture(self, n: int) -> None:
        self.captures[n] = self.live()

    # -------------------------------------------------------------------- reading the scene
    def realisation_now(self, t: float | None = None):
        """The realisation at the event list's current time (or at `t`), with the controllers' live values.

        It is realised for its own instant, passed to the kernel: the kernel's
        instant (`time`, `frame`) is the one asked for, and stays so.
        """
        k = self.kernel
        t = self.events.now if t is None else t
        instant = Instant.at_time(t, k.fps, ("live", self.generation, self._live_gen))
        r = k._realisation
        if r is None or r.instant != instant:
            k._prepare()
            r = k._realise(instant, self.live())
        return r

    def instance(self, path: str, t: float) -> tuple[np.ndarray, set]:
        """(world matrix, definitions its placement depends on) of the instance at `path` at time t."""
        r = self.realisation_now(t)
        found = r.instance_frame(path)
        if found is None:
            paths = sorted(set(r.instance_paths()))
            raise CharliEvaluationError(f"no instance `{path}` in the realisation at {t:g} s",
                                        hint=did_you_mean(path, paths) or (
                                            "instance paths look like " + ", ".join(paths[:4])
                                            if paths else "the realisation has no instances"))
        matrix, items = found
        nodes = {self.kernel.description.root}
        for item in items[:-1]:
            if type(getattr(item, "model", None)) is D.Node:
                nodes.add(item.model)
        return matrix, nodes

    # -------------------------------------------------------------------- edits
    def edited(self, nodes: set) -> None:
        """An edit changed the bodies of `nodes`: mark the captures that read through them stale."""
        for name, read in self.reads.items():
            if name in self.stale:
                continue
            if "*" in read:
                self.stale[name] = "it read the whole realisation, and the description was edited"
            else:
                hit = [n for n in nodes if n in read]
                if hit:
                    where = hit[0].path or "the script"
                    self.stale[name] = f"an edit to {where} changed what it read"
            if name in self.stale:
                warnings.warn(f"the capture of controller `{name}` is stale: {self.stale[name]}; "
                              "run again with `rerun()` (or `charli bake`)", CaptureStale, stacklevel=3)

