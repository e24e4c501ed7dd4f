"""`charli bake`: the baked script renders the frames the controllers made, with keys an animator can edit."""

from __future__ import annotations

from pathlib import Path

import numpy as np
from click.testing import CliRunner

import charli
from charli.cli import main

EXAMPLES = Path(__file__).parents[2] / "examples" / "motion"


def run(*args):
    return CliRunner().invoke(main, [str(a) for a in args], catch_exceptions=False)


def frames_of(k, frames):
    return [[m for _, m, _ in k.goto_frame(n).primitives()] for n in frames]


def test_bake_writes_a_script_without_controllers_that_renders_the_same_frames(tmp_path):
    out = tmp_path / "whip_baked.charli"
    result = run("bake", EXAMPLES / "whip.charli", "-o", out, "--frames", "0:24")
    assert result.exit_code == 0, result.output
    assert "baked whip over frames 0 to 24" in result.output and str(out) in result.output
    text = out.read_text()
    code = "\n".join(line for line in text.splitlines() if not line.lstrip().startswith("//"))
    assert "control" not in code and "whip." not in code and "choose(i + 1, " in code
    assert text.startswith("// The whip of the thesis")  # comments kept
    assert '// baked by `charli bake` (frames 0 to 24) from: control whip = springs("hand/grip", 16, 2.4);' in text
    original, baked = charli.load(EXAMPLES / "whip.charli"), charli.loads(text)
    assert baked.description.root.controls == []
    for a, b in zip(frames_of(original, range(0, 25, 3)), frames_of(baked, range(0, 25, 3))):
        assert len(a) == len(b)
        assert max(float(np.abs(x - y).max()) for x, y in zip(a, b)) <= 1e-4 * 4  # a line's two ends


def test_bake_of_a_script_without_controllers_copies_it(tmp_path):
    src = tmp_path / "still.charli"
    src.write_text("cube(1);\n")
    result = run("bake", src, "-o", tmp_path / "out.charli")
    assert result.exit_code == 0 and "declares no controller" in result.output
    assert (tmp_path / "out.charli").read_text() == "cube(1);\n"


def test_bake_reports_a_bad_script_and_writes_nothing(tmp_path):
    src = tmp_path / "bad.charli"
    src.write_text('control f = springs("nowhere");\ncube(1);\n')
    out = tmp_path / "out.charli"
    result = run("bake", src, "-o", out)
    assert result.exit_code == 1 and "no instance `nowhere`" in result.output
    assert not out.exists()
