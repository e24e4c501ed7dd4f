"""Cold start (issue 14, point 5): whole processes, as a user runs them, beside `python -c pass`.

Each command runs as a fresh process; the runs of all commands are interleaved
round by round (so that other load on the machine falls on all of them alike),
and each prints its median wall time over `--runs` rounds, its minimum, and its
ratio to `python -c pass` measured in the same rounds; then its median CPU time
(user + system, the process and its children: what other sessions' load
inflates least) and that ratio.

  pass      python -c pass (the interpreter alone: the baseline)
  import    python -c "import charli; charli.loads('cube(1);')"
  check     charli check FILE (a seven-line script, the H fractal)      goal <= 0.3 s
  realise   charli realise examples/thesis/h.charli                      goal <= 0.4 s
  render    charli render W2.charli -o W2.png --size 640x480             goal <= 1.0 s
            (W2: the 10,000-cube field of bench/update.py, one frame, gl renderer)

It also prints which heavy modules a plain load imports (none of those listed
in the issue should be).

    python bench/startup.py [--runs 7] [--only pass,check,...] [--out out/startup]
"""

from __future__ import annotations

import argparse
import os
import resource
import statistics
import subprocess
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "bench"))

from update import grid_script  # noqa: E402  (the W2 field)

HEAVY = ("scipy", "dask", "distributed", "moderngl", "av", "pxr", "pygltflib", "starlette", "uvicorn",
         "watchfiles", "trimesh")
GOALS = {"check": 0.3, "realise": 0.4, "render": 1.0}


def charli_command() -> list[str]:
    """The `charli` console script beside this interpreter, else `python -m charli.cli`."""
    script = Path(sys.executable).with_name("charli")
    return [str(script)] if script.exists() else [sys.executable, "-m", "charli.cli"]


def commands(out: Path) -> dict[str, list[str]]:
    out.mkdir(parents=True, exist_ok=True)
    w2 = out / "W2.charli"
    w2.write_text(grid_script())
    h = ROOT / "examples" / "thesis" / "h.charli"
    charli = charli_command()
    return {
        "pass": [sys.executable, "-c", "pass"],
        "import": [sys.executable, "-c", "import charli; charli.loads('cube(1);')"],
        "check": [*charli, "check", str(h)],
        "realise": [*charli, "realise", str(h)],
        "render": [*charli, "render", str(w2), "-o", str(out / "W2.png"), "--size", "640x480", "--no-progress"],
    }


def heavy_modules(env: dict) -> list[str]:
    probe = ("import sys, charli; charli.loads('cube(1);'); "
             f"print(' '.join(m for m in {HEAVY!r} if m in sys.modules))")
    done = subprocess.run([sys.executable, "-c", probe], capture_output=True, text=True, check=True, env=env)
    return done.stdout.split()


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--runs", type=int, default=7)
    ap.add_argument("--only", default=None, help="comma-separated names (pass is always run)")
    ap.add_argument("--out", default="out/startup")
    args = ap.parse_args()
    cmds = commands(Path(args.out))
    if args.only:
        keep = {"pass", *args.only.split(",")}
        cmds = {k: v for k, v in cmds.items() if k in keep}
    # bytecode compiled once and kept, as an installed package has it (into a folder of the bench's own,
    # so that the tree measured stays clean): the first, untimed run of each command writes it
    env = {k: v for k, v in os.environ.items() if k != "PYTHONDONTWRITEBYTECODE"}
    env["PYTHONPYCACHEPREFIX"] = str(Path(args.out).resolve() / "pycache")
    for cmd in cmds.values():  # once untimed: bytecode compiled, files in the page cache
        subprocess.run(cmd, env=env, capture_output=True, check=True)
    times: dict[str, list[float]] = {k: [] for k in cmds}
    cpu: dict[str, list[float]] = {k: [] for k in cmds}
    for _ in range(args.runs):
        for name, cmd in cmds.items():
            before = resource.getrusage(resource.RUSAGE_CHILDREN)
            t = time.perf_counter()
            subprocess.run(cmd, env=env, capture_output=True, check=True)
            times[name].append(time.perf_counter() - t)
            after = resource.getrusage(resource.RUSAGE_CHILDREN)
            cpu[name].append(after.ru_utime + after.ru_stime - before.ru_utime - before.ru_stime)
    base, cpu_base = statistics.median(times["pass"]), statistics.median(cpu["pass"])
    print(f"{'command':8s} {'median':>8s} {'min':>8s} {'/ pass':>7s} {'cpu':>8s} {'/ pass':>7s}   goal (wall)")
    for name, ts in times.items():
        med, c = statistics.median(ts), statistics.median(cpu[name])
        goal = GOALS.get(name)
        mark = "" if goal is None else f"<= {goal:.1f} s  {'ok' if med <= goal else 'MISSED'}"
        print(f"{name:8s} {med:7.3f}s {min(ts):7.3f}s {med / base:6.1f}x {c:7.3f}s {c / cpu_base:6.1f}x   {mark}")
    print(f"load average {os.getloadavg()[0]:.2f}; {args.runs} interleaved rounds")
    heavy = heavy_modules(env)
    print("heavy modules imported by `import charli; charli.loads('cube(1);')`: " + (", ".join(heavy) or "none"))


if __name__ == "__main__":
    main()
