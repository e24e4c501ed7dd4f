"""Running fuzz cases: Charli source in, an outcome out, each case in a child process with limits.

`run_case` is what one case does: load the script (with `MAX_RECORDS` and
`MAX_DEPTH` as the budgets), realise a few frames and come back to one (the incremental update must
equal the first realisation), write it with `to_script()` and load that again:
it must load, write the same text again, and realise the same frames alike.
Every `CharliError` on the way is an answer (formatted, which must not fail
either); anything else is a failure.

`Pool` runs cases in worker processes, each with an address-space limit
(`setrlimit`), its peak resident memory measured per case (`/proc/self/status`
VmHWM, reset before each case), and its CPU time per case. A worker left
holding more than `RETIRE_ABOVE` bytes after a case (an allocator keeps what a
large case freed) is replaced, so that the next case's peak is its own. A case that runs
longer than `KILL_AFTER` seconds of wall-clock time is stopped (its worker is
killed and replaced). Outcomes:

    loaded, rejected        fine: the script realised, or was refused with a CharliError
    exception               a Python exception other than CharliError escaped
    roundtrip               the written script did not load, or wrote or realised differently
    incremental             going back to a frame realised it differently than the first time
    slow                    over `TIME_LIMIT` seconds of CPU (or killed after KILL_AFTER)
    memory                  over `MEMORY_LIMIT` bytes resident at peak, or a MemoryError
    crash                   the worker died (a signal)
"""

from __future__ import annotations

import hashlib
import multiprocessing as mp
import os
import resource
import time
import traceback
from dataclasses import dataclass, field
from multiprocessing.connection import wait

MAX_RECORDS = 20_000             # a case's budgets: the fuzzer looks for what escapes them, not for
MAX_DEPTH = 1_000                # the kernel's speed on large realisations (that is bench/traverse.py's)
FRAMES = (0, 7, 30, 7)
TIME_LIMIT = 5.0                 # seconds of CPU a case may take
MEMORY_LIMIT = 1 << 30           # bytes resident at peak a case may reach
RETIRE_ABOVE = MEMORY_LIMIT // 4  # bytes resident after a case above which its worker is replaced
KILL_AFTER = 30.0                # seconds of wall-clock time before a case's worker is stopped
FAILURES = ("exception", "roundtrip", "incremental", "slow", "memory", "crash")


def _digest(text: str) -> str:
    return hashlib.sha1(text.encode("utf-8", "surrogatepass")).hexdigest()


def _realise(k) -> list:
    """The digest of the listing at each of FRAMES, or the message of the CharliError there."""
    import charli

    out = []
    for f in FRAMES:
        try:
            out.append(_digest(k.goto_frame(f).listing()))
        except charli.CharliError as err:
            err.format()
            out.append("error: " + err.message)
    return out


def run_case(text: str) -> dict:
    """One case in this process: the outcome and, for a failure, what went wrong."""
    import charli

    try:
        try:
            k = charli.loads(text, "fuzz.charli", max_records=MAX_RECORDS, max_depth=MAX_DEPTH)
        except charli.CharliError as err:
            err.format()
            return {"outcome": "rejected"}
        frames = _realise(k)
        if frames[1] != frames[3] and not frames[1].startswith("error: "):
            return {"outcome": "incremental", "detail": f"frame {FRAMES[1]} realised twice differently"}
        script = k.to_script()
        try:
            again = charli.loads(script, "fuzz.charli", max_records=MAX_RECORDS, max_depth=MAX_DEPTH)
        except charli.CharliError as err:
            return {"outcome": "roundtrip", "detail": "the written script does not load: "
                    + err.format().splitlines()[0], "script": script}
        if again.to_script() != script:
            return {"outcome": "roundtrip", "detail": "the written script writes differently", "script": script}
        frames_again = _realise(again)
        if frames_again != frames:
            bad = next(i for i, (a, b) in enumerate(zip(frames, frames_again)) if a != b)
            return {"outcome": "roundtrip", "detail": f"the written script realises frame {FRAMES[bad]} "
                    f"differently: {frames[bad][:120]} / {frames_again[bad][:120]}", "script": script}
        return {"outcome": "loaded"}
    except MemoryError:
        return {"outcome": "memory", "detail": "MemoryError"}
    except RecursionError:
        return {"outcome": "exception", "detail": "RecursionError\n" + _where()}
    except Exception as exc:  # noqa: BLE001 - exactly what the fuzzer looks for
        return {"outcome": "exception", "detail": f"{type(exc).__name__}: {exc}"[:300] + "\n" + _where()}


def _where() -> str:
    frames = traceback.extract_tb(__import__("sys").exc_info()[2])
    return "\n".join(f"  {os.path.relpath(f.filename)}:{f.lineno} in {f.name}" for f in frames[-6:])


# ---------------------------------------------------------------- the child processes
def _peak_reset() -> None:
    try:
        with open("/proc/self/clear_refs", "w") as f:
            f.write("5")
    except OSError:
        pass


def _peak(field: str = "VmHWM") -> int:
    """Bytes resident at peak since the last reset (VmHWM; VmRSS: now), or 0 when the system does not say."""
    try:
        with open("/proc/self/status") as f:
            for line in f:
                if line.startswith(field + ":"):
                    return int(line.split()[1]) * 1024
    except OSError:
        pass
    return 0


def _worker(conn, address_space: int) -> None:
    import warnings

    warnings.simplefilter("ignore")
    os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")
    import charli  # noqa: F401 - imported once, before the limit

    if address_space:
        with open("/proc/self/status") as f:
            size = next(int(line.split()[1]) * 1024 for line in f if line.startswith("VmSize:"))
        resource.setrlimit(resource.RLIMIT_AS, (size + address_space, resource.RLIM_INFINITY))
    while True:
        try:
            text = conn.recv()
        except EOFError:
            return
        _peak_reset()
        cpu = time.process_time()
        result = run_case(text)
        result["cpu"] = time.process_time() - cpu
        result["peak"] = _peak()
        if result["outcome"] not in FAILURES:
            if result["peak"] > MEMORY_LIMIT:
                result.update(outcome="memory", detail=f"{result['peak'] / 2**20:.0f} MB resident at peak")
            elif result["cpu"] > TIME_LIMIT:
                result.update(outcome="slow", detail=f"{result['cpu']:.1f} s of CPU")
        result["retire"] = _peak("VmRSS") > RETIRE_ABOVE
        conn.send(result)
        if result["retire"]:
            return


@dataclass
class _Slot:
    process: mp.Process
    conn: object
    case: tuple | None = None  # (index, text, started)


@dataclass
class Report:
    """What a campaign found: counts by outcome, the failures (index, text, result), the extremes."""

    counts: dict = field(default_factory=dict)
    failures: list = field(default_factory=list)
    slowest: float = 0.0
    largest: int = 0
    cases: int = 0
    slowest_case: str = ""
    largest_case: str = ""

    def add(self, index: int, text: str, result: dict) -> None:
        self.cases += 1
        self.counts[result["outcome"]] = self.counts.get(result["outcome"], 0) + 1
        if result.get("cpu", 0.0) > self.slowest:
            self.slowest, self.slowest_case = result["cpu"], text
        if result.get("peak", 0) > self.largest:
            self.largest, self.largest_case = result["peak"], text
        if result["outcome"] in FAILURES:
            self.failures.append((index, text, result))

    def summary(self) -> str:
        parts = ", ".join(f"{k} {v}" for k, v in sorted(self.counts.items()))
        return (f"{self.cases} cases: {parts}; slowest {self.slowest:.2f} s of CPU, largest "
                f"{self.largest / 2**20:.0f} MB resident at peak; {len(self.failures)} failures")


class Pool:
    """`workers` child processes running cases; `submit` waits only while every worker is busy."""

    def __init__(self, workers: int = 2, address_space: int = 3 << 30) -> None:
        self.ctx = mp.get_context("fork")
        self.address_space = address_space
        self.slots = [self._start() for _ in range(workers)]
        self.report = Report()
        self.index = 0

    def _start(self) -> _Slot:
        parent, child = self.ctx.Pipe()
        p = self.ctx.Process(target=_worker, args=(child, self.address_space), daemon=True)
        p.start()
        child.close()
        return _Slot(p, parent)

    def submit(self, text: str) -> None:
        while not any(s.case is None for s in self.slots):
            self._collect(block=True)
        slot = next(s for s in self.slots if s.case is None)
        slot.case = (self.index, text, time.monotonic())
        self.index += 1
        try:
            slot.conn.send(text)
        except (BrokenPipeError, OSError):
            self._lost(slot, "crash", "the worker was gone")

    def _collect(self, block: bool) -> None:
        busy = [s for s in self.slots if s.case is not None]
        if not busy:
            return
        now = time.monotonic()
        timeout = max(0.0, min(s.case[2] + KILL_AFTER - now for s in busy)) if block else 0.0
        ready = wait([s.conn for s in busy] + [s.process.sentinel for s in busy], timeout)
        for s in busy:
            if s.conn in ready:
                try:
                    result = s.conn.recv()
                except (EOFError, OSError):
                    self._lost(s, "crash", f"the worker died (exit code {s.process.exitcode})")
                    continue
                self.report.add(s.case[0], s.case[1], result)
                s.case = None
                if result.get("retire"):
                    self._replace(s)
            elif s.process.sentinel in ready:
                s.process.join()
                self._lost(s, "crash", f"the worker died (exit code {s.process.exitcode})")
            elif time.monotonic() - s.case[2] > KILL_AFTER:
                self._lost(s, "slow", f"stopped after {KILL_AFTER:g} s")

    def _lost(self, slot: _Slot, outcome: str, detail: str) -> None:
        """Record the slot's case as failed, stop its worker and put a new one in its place."""
        index, text, started = slot.case
        self.report.add(index, text, {"outcome": outcome, "detail": detail, "cpu": time.monotonic() - started})
        slot.case = None
        self._replace(slot, kill=True)

    def _replace(self, slot: _Slot, kill: bool = False) -> None:
        """Stop the slot's worker (it has stopped itself, unless `kill`) and start a new one."""
        if kill and slot.process.is_alive():
            slot.process.kill()
        slot.process.join()
        slot.conn.close()
        fresh = self._start()
        slot.process, slot.conn, slot.case = fresh.process, fresh.conn, None

    def finish(self) -> Report:
        """Wait for the cases under way, stop the workers, and give the report."""
        while any(s.case is not None for s in self.slots):
            self._collect(block=True)
        for s in self.slots:
            s.conn.close()
            s.process.join(timeout=5)
            if s.process.is_alive():
                s.process.kill()
                s.process.join()
        return self.report


def signature(result: dict) -> str:
    """What identifies a failure for minimising: its outcome and the first line of what went wrong."""
    return result["outcome"] + ": " + result.get("detail", "").splitlines()[0][:80] if result.get("detail") else \
        result["outcome"]


def minimise(text: str, still_fails) -> str:
    """The smallest text (by removing lines, then tokens, then characters) for which
    `still_fails(text)` holds, starting from one for which it does (ddmin, Zeller 2002)."""
    from generate import tokens

    for split in (lambda t: t.splitlines(keepends=True), tokens, list):
        parts = split(text)
        n = 2
        while len(parts) >= 2:
            chunk = max(1, len(parts) // n)
            reduced = False
            for i in range(0, len(parts), chunk):
                candidate = parts[:i] + parts[i + chunk:]
                if candidate and still_fails("".join(candidate)):
                    parts, n, reduced = candidate, max(n - 1, 2), True
                    break
            if not reduced:
                if chunk == 1:
                    break
                n = min(len(parts), n * 2)
        text = "".join(parts)
    return text
