"""Every example's exports checked by the tools made for them: the Khronos glTF-Validator (0 errors,
0 warnings), usd-core's UsdUtils.ComplianceChecker (0 errors, 0 failed checks) and POV-Ray (renders,
no warning). A tool that is missing skips its test, naming it; `.ci/run` installs them all."""

from __future__ import annotations

import json
import os
import re
import shutil
import subprocess
from pathlib import Path

import pytest

import charli
from charli.export import export
from charli.export.sampling import animation_frames

ROOT = Path(__file__).resolve().parents[2]
EXAMPLES = sorted((ROOT / "examples").glob("*/*.charli"))
HERE = Path(__file__).resolve().parent
FRAMES = 25  # at most the first second of each animation: the tools see every kind of channel

VALIDATOR_DIR = Path(os.environ.get("GLTF_VALIDATOR_DIR", ROOT / ".tools" / "node_modules"))
NODE = shutil.which("node")
POVRAY = shutil.which("povray")


def frames_of(k) -> range:
    frames = animation_frames(k)
    return range(frames[0], min(frames[-1] + 1, frames[0] + FRAMES))


def exported(tmp_path_factory, suffix: str) -> list[Path]:
    out = tmp_path_factory.mktemp(suffix.strip("."))
    files = []
    for path in EXAMPLES:
        k = charli.load(path)
        name = f"{path.parent.name}_{path.stem}{suffix}"
        files += [Path(f) for f in export(k, out / name, frames=frames_of(k) if suffix != ".pov" else range(0, 1),
                                          **({"size": (96, 54)} if suffix == ".pov" else {}))]
    return files


@pytest.mark.skipif(NODE is None or not (VALIDATOR_DIR / "gltf-validator").is_dir(),
                    reason="the Khronos glTF-Validator is not installed: node (apt-get install nodejs npm) and "
                           "npm install --prefix .tools gltf-validator (.ci/run does both)")
@pytest.mark.parametrize("suffix", [".glb", ".gltf"])
def test_gltf_validator_finds_no_error_and_no_warning(tmp_path_factory, suffix):
    files = exported(tmp_path_factory, suffix)
    done = subprocess.run([NODE, str(HERE / "validate_gltf.js"), str(VALIDATOR_DIR), *map(str, files)],
                          capture_output=True, text=True, timeout=600)
    assert done.returncode == 0, done.stderr[-2000:]
    reports = [json.loads(line) for line in done.stdout.splitlines()]
    assert len(reports) == len(files) == len(EXAMPLES)
    bad = [r for r in reports if r["errors"] or r["warnings"]]
    assert bad == []


def test_usd_validation_finds_no_error(tmp_path_factory):
    """usd-core's validators (UsdValidation: every registered validator, the successor of
    UsdUtils.ComplianceChecker, whose Python module usd-core 25 and later no longer ship)."""
    validation = pytest.importorskip("pxr.UsdValidation", reason="usd-core's UsdValidation is not installed")
    from pxr import Usd

    validators = validation.ValidationRegistry().GetOrLoadAllValidators()
    assert len(validators) >= 20
    context = validation.ValidationContext(validators)
    bad = []
    files = exported(tmp_path_factory, ".usda") + exported(tmp_path_factory, ".usdc")
    assert len(files) == 2 * len(EXAMPLES)
    for path in files:
        errors = [e for e in context.Validate(Usd.Stage.Open(str(path)))
                  if e.GetType() == validation.ValidationErrorType.Error]
        if errors:
            bad.append((path.name, [e.GetMessage()[:200] for e in errors[:3]]))
    assert bad == []


@pytest.mark.skipif(POVRAY is None, reason="POV-Ray is not installed (apt-get install povray)")
def test_povray_renders_every_example_without_a_warning(tmp_path_factory):
    bad = []
    files = exported(tmp_path_factory, ".pov")
    assert len(files) == len(EXAMPLES)
    for path in files:
        done = subprocess.run([POVRAY, f"+I{path.name}", f"+O{path.stem}.png", "+W96", "+H54", "-D", "+FN",
                               "File_Gamma=sRGB"], cwd=path.parent, capture_output=True, text=True, timeout=300)
        text = done.stdout + done.stderr
        warnings = [ln for ln in text.splitlines() if re.search(r"warning\s*:", ln, re.I)]  # (not the
        # "Warning Stream to console" of its settings list)
        if done.returncode != 0 or warnings or not (path.parent / f"{path.stem}.png").exists():
            lines = warnings + [ln for ln in text.splitlines() if "error" in ln.lower()]
            bad.append((path.name, done.returncode, lines[:3]))
    assert bad == []
