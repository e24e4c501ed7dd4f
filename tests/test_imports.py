"""Cold start: a plain load imports no heavy dependency it does not use (checked in a fresh process)."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import pytest

H = Path(__file__).resolve().parents[1] / "examples" / "thesis" / "h.charli"
HEAVY = ("scipy", "dask", "distributed", "moderngl", "av", "pxr", "pygltflib", "starlette", "uvicorn",
         "watchfiles", "trimesh")


def modules_after(code: str) -> set[str]:
    """The modules a fresh interpreter holds after running `code`."""
    probe = code + "\nimport sys, json\nprint(json.dumps(sorted(sys.modules)))"
    done = subprocess.run([sys.executable, "-c", probe], capture_output=True, text=True, check=True)
    return set(json.loads(done.stdout.splitlines()[-1]))


def heavy(modules: set[str]) -> list[str]:
    return sorted(m for m in modules if m.split(".")[0] in HEAVY)


def test_a_plain_load_imports_no_heavy_dependency():
    mods = modules_after("import charli\nk = charli.loads('cube(1);')\nk.goto_frame(0)")
    assert heavy(mods) == []
    assert "charli.kernel.traverse" in mods  # (the probe did load and realise)


@pytest.mark.parametrize("script", [
    "control s = particles(\"\", 10, 10, 1); cube(1) translatex(s.x[1]);",  # a controller declared
    "cube(1) cast to mesh select(<0.5, 0.5, 0.5>) range(1) pull(0.1);",      # a cast and operations
    "blob(<0, 0, 0>, 1, 1) cast to mesh;",                                     # soft objects
])
def test_loading_declares_without_importing_what_only_running_needs(script):
    mods = modules_after(f"import charli\ncharli.loads({script!r})")
    assert heavy(mods) == []


def check_modules(*args: str) -> set:
    return modules_after(f"import sys\nsys.argv = ['charli', 'check', *{list(args)!r}, {str(H)!r}]\n"
                         "from charli.cli import main\ntry:\n    main()\nexcept SystemExit:\n    pass")


def test_check_shallow_imports_the_front_end_only():
    mods = check_modules("--shallow")
    assert heavy(mods) == []
    assert "charli.lang.resolve" in mods and "charli.kernel.program" not in mods


def test_check_compiles_and_realises_without_heavy_dependencies():
    mods = check_modules()
    assert heavy(mods) == []
    assert "charli.kernel.program" in mods
