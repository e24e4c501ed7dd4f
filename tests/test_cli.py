"""The `charli` command: check and fmt."""

import os

from click.testing import CliRunner

from charli.cli import main
from helpers import SKETCH_PLUGIN, install_plugin

GOOD = "def H\n  line(<-0.5,0,0>, <0.5,0,0>);  // a line\n  H scalexyz( 0.7 );\n  limit 3;\nend;\nH;\n"
BAD = "cube(1)\nsphere(2);\nrotat(1);\n"


def run(*args):
    return CliRunner().invoke(main, list(args), catch_exceptions=False)


def test_check_passes_clean_files(tmp_path):
    f = tmp_path / "good.charli"
    f.write_text(GOOD)
    result = run("check", str(f))
    assert result.exit_code == 0
    assert "1 file ok" in result.output


def test_check_reports_every_diagnostic_and_exits_1(tmp_path):
    f = tmp_path / "bad.charli"
    f.write_text(BAD)
    result = run("check", str(f))
    assert result.exit_code == 1
    assert f"{f}:2:1: error: `sphere` is a primitive" in result.output
    assert f"{f}:3:1: error: unknown model or primitive `rotat`" in result.output
    assert "did you mean `rotate`?" in result.output
    assert "Traceback" not in result.output


def test_check_of_a_missing_file_is_a_diagnostic(tmp_path):
    result = run("check", str(tmp_path / "nope.charli"))
    assert result.exit_code == 1
    assert "cannot read" in result.output


def test_fmt_prints_canonical_form_with_comments(tmp_path):
    f = tmp_path / "a.charli"
    f.write_text(GOOD)
    result = run("fmt", str(f))
    assert result.exit_code == 0
    assert result.output == ("def H\n    line(<-0.5, 0, 0>, <0.5, 0, 0>);  // a line\n"
                             "    H scalexyz(0.7);\n    limit 3;\nend;\n\nH;\n")


def test_fmt_check_and_write(tmp_path):
    f = tmp_path / "a.charli"
    f.write_text(GOOD)
    assert run("fmt", "--check", str(f)).exit_code == 1
    result = run("fmt", "--write", str(f))
    assert result.exit_code == 0 and "reformatted" in result.output
    assert run("fmt", "--check", str(f)).exit_code == 0
    assert [p.name for p in tmp_path.iterdir()] == ["a.charli"]  # no temp file left behind


def test_fmt_write_never_touches_a_file_with_errors(tmp_path):
    f = tmp_path / "bad.charli"
    f.write_text(BAD)
    before = os.stat(f).st_mtime_ns
    result = run("fmt", "--write", str(f))
    assert result.exit_code == 1
    assert f.read_text() == BAD
    assert os.stat(f).st_mtime_ns == before


def test_realise_prints_the_listing_at_a_time(tmp_path):
    f = tmp_path / "a.charli"
    f.write_text("cube(1) translatex({ 0 at 0 sec linear 10 at 1 sec });\n")
    result = run("realise", str(f), "--time", "0.5")
    assert result.exit_code == 0
    assert result.output == "push\n  translatex( 5 )\n  cube( 1 )\npop\n"


def test_realise_json_has_records_world_matrices_cameras_and_stats(tmp_path):
    import json

    f = tmp_path / "a.charli"
    f.write_text("camera(50) translatez(5);\ncolour(1, 0, 0);\ncube(2) translatex(3);\n")
    result = run("realise", str(f), "--json", "--frame", "2")
    doc = json.loads(result.output)
    assert doc["frame"] == 2 and doc["time"] == 2 / 24
    cube = [r for r in doc["records"] if r.get("name") == "cube"][0]
    assert cube["world_matrix"][0][3] == 3.0 and cube["attributes"] == {"colour": [1.0, 0.0, 0.0]}
    assert doc["cameras"][0]["world_matrix"][2][3] == 5.0
    assert doc["stats"]["records_rebuilt"] == 5  # camera, translatez, colour, cube, translatex


def test_realise_reports_evaluation_errors_with_the_frame(tmp_path):
    f = tmp_path / "a.charli"
    f.write_text("cube(1 / (frame - 3));\n")
    result = run("realise", str(f), "--frame", "3")
    assert result.exit_code == 1
    assert "division by zero (at frame 3)" in result.output


def test_the_renderers_the_command_offers_are_the_renderer_table():
    from charli.cli.params import SHIPPED_RENDERERS
    from charli.render.base import RENDERERS

    assert list(SHIPPED_RENDERERS) == list(RENDERERS)


def test_render_takes_a_renderer_a_plugin_registered(tmp_path, monkeypatch):
    import numpy as np
    from PIL import Image

    scene = tmp_path / "a.charli"
    scene.write_text("cube(1) rotatey(30) rotatex(20);\n")
    unknown = run("render", str(scene), "-o", str(tmp_path / "x.png"), "--renderer", "sketch")
    assert unknown.exit_code == 2
    assert "Invalid value for '--renderer': 'sketch' is not one of 'gl', 'svg', 'pov', 'mitsuba'." in unknown.output
    site = tmp_path / "site"
    site.mkdir()
    install_plugin(site, "sketch", SKETCH_PLUGIN, "ENTRIES")
    monkeypatch.syspath_prepend(str(site))
    drawn = {}
    for name in ("sketch", "svg"):
        out = tmp_path / f"{name}.png"
        result = run("render", str(scene), "-o", str(out), "--renderer", name, "--size", "40x30")
        assert result.exit_code == 0, result.output
        drawn[name] = np.asarray(Image.open(out))
    assert drawn["sketch"].shape == (30, 40, 3) and drawn["sketch"].min() < 128   # the cube's lines
    assert np.array_equal(drawn["sketch"], drawn["svg"])
    still = run("render", str(scene), "-o", str(tmp_path / "x.png"), "--renderer", "vulkan")
    assert still.exit_code == 2
    assert "'vulkan' is not one of 'gl', 'svg', 'pov', 'mitsuba', 'sketch'." in still.output
