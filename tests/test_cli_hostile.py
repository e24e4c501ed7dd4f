"""The command line against hostile input (issue 15): every case is exit status 1 and a positioned
diagnostic, or it works; never a traceback. Numbers on the command line are checked by Click."""

import json
import os

import pytest
from click.testing import CliRunner

from charli.cli import main


def run(*args):
    return CliRunner().invoke(main, [str(a) for a in args], catch_exceptions=False)


def script(tmp_path, text: str, name: str = "s.charli"):
    f = tmp_path / name
    f.write_text(text, encoding="utf-8")
    return f


@pytest.mark.parametrize("text, where, message", [
    ('control s = particles("", 10, 10, 0);\ncube(s.x[1]);\n', "1:9",
     "particles: `lifetime` must be greater than 0, not 0"),
    ("control p = path(1, 0, <1e308, 0, 0>, <0, 0, 0>);\ncube(1) translatex(p.x);\n", "1:9",
     "path: `points`: each coordinate must be at most 1e+12 in size, not 1e+308"),
    ('control b = flock("", 2, 1e308);\ncube(1) translatex(b.x[1]);\n', "1:9",
     "flocking: `radius` must be at most 1e+12 in size, not 1e+308"),
    ("blob(<0, 0, 0>, 1e308, 1) cast to mesh;\n", "1:1",
     "blob: the centre and radius must be at most 1e+30 in size, not 1e+308"),
    ("for i = 1 to 3000 for j = 1 to 3000 cube(1); end; end;\n", "1:37",
     "the realisation would exceed max_records (5,000,000 records) here"),
    ("cube(1) translatex({ 0 at 0 sec bezier(2, 0, -1, 1) 1 at 1 sec });\n", "1:33",
     "bezier: x1 and x2 must be in [0, 1] (got 2 and -1)"),
    ("var b = 2;\ncube(1) translatex({ 0 at 0 sec bezier(b, 0, -1, 1) 1 at 1 sec });\n", "2:33",
     "bezier: x1 and x2 must be in [0, 1] (got 2 and -1)"),
    ("cube(1) translatex({ 0 at -1 sec tcb(1e308, 1e308, 1e308) 1 at 1 sec });\n", "1:20",
     "argument 1 of `translatex` (d) is not finite: nan"),
    ("cube(1) scalexyz(1e300) scalexyz(1e300);\n", "1:1",
     "the transforms here make a world matrix that is not finite: its numbers overflow"),
    ("cube(1) translatex(" + " + ".join(["1e308"] * 600) + ");\n", "1:20",
     "argument 1 of `translatex` (d) is not finite: inf"),
])
def test_each_case_is_a_positioned_error_of_check_and_realise(tmp_path, text, where, message):
    f = script(tmp_path, text)
    for args in (("check", f), ("realise", f, "--frame", 2), ("realise", f, "--json")):
        result = run(*args)
        assert result.exit_code == 1, (args, result.output)
        first = result.output.splitlines()[0]
        assert first.startswith(f"{f}:{where}: error: "), (args, first)
        assert message in first
        assert ("(at frame " in first) == ("bezier(2" not in text)  # (found compiling: no frame)
        assert "Traceback" not in result.output


def test_a_100000_term_sum_just_works(tmp_path):
    f = script(tmp_path, "cube(1) translatex(" + " + ".join(["frame"] * 100_000) + ");\n")
    assert run("check", f).exit_code == 0
    result = run("realise", f, "--frame", 2)
    assert result.exit_code == 0 and "translatex( 200000 )" in result.output


def test_a_line_of_junk_stops_after_100_errors(tmp_path):
    f = script(tmp_path, "@" * 100_000)
    result = run("check", f)
    assert result.exit_code == 1
    lines = [line for line in result.output.splitlines() if ": error: " in line]
    assert len(lines) == 100 and "too many errors; stopping" in result.output


def test_extreme_but_finite_values_realise_and_are_refused_clearly_by_exporters_and_renderers(tmp_path):
    f = script(tmp_path, "cube(1) scalexyz(1e200);\n")
    result = run("realise", f, "--json")
    assert result.exit_code == 0
    doc = json.loads(result.output)  # (strict JSON: no Infinity, no NaN)
    assert doc["records"][2]["world_matrix"][0][0] == 1e200
    for out in ("x.glb", "x.usda", "x.obj", "x.rib", "x.pov"):
        result = run("export", f, "-o", tmp_path / out)
        assert result.exit_code == 1
        assert result.output.startswith(f"{f}:1:1: error: `cube` reaches 2.5e+200 from the origin here: "
                                        "renderers and exporters take scenes within 1e+30")
        assert not (tmp_path / out).exists()
    result = run("render", f, "-o", tmp_path / "x.png", "--renderer", "svg")
    assert result.exit_code == 1 and "reaches 2.5e+200 from the origin" in result.output


def test_a_scene_within_the_bound_exports(tmp_path):
    f = script(tmp_path, "cube(1) scalexyz(1e29);\n")
    result = run("export", f, "-o", tmp_path / "x.glb")
    assert result.exit_code == 0, result.output


@pytest.mark.parametrize("args, message", [
    (("realise", "{f}", "--fps", "inf"), "Invalid value for '--fps': 'inf' is not a finite number"),
    (("realise", "{f}", "--fps", "0"), "Invalid value for '--fps': 0 must be greater than 0"),
    (("realise", "{f}", "--fps", "nan"), "Invalid value for '--fps': 'nan' is not a finite number"),
    (("realise", "{f}", "--time", "1e308"), "Invalid value for '--time': 1e308 must be at most 1e+12"),
    (("realise", "{f}", "--frame", "9" * 4000), "Invalid value for '--frame'"),
    (("render", "{f}", "-o", "x.png", "--fps", "-24"), "Invalid value for '--fps'"),
    (("export", "{f}", "-o", "x.glb", "--fps", "1e300"), "Invalid value for '--fps': 1e300 must be at most 1e+06"),
    (("bake", "{f}", "-o", "y.charli", "--tolerance", "nan"), "Invalid value for '--tolerance'"),
])
def test_command_line_numbers_are_checked(tmp_path, args, message):
    f = script(tmp_path, "cube(1);\n")
    result = run(*[a.format(f=f) for a in args])
    assert result.exit_code == 2 and message in result.output


@pytest.mark.parametrize("args, message", [
    (("render", "{f}", "-o", "x.png", "--size", "0x10"), "an image size must be between 1 and"),
    (("render", "{f}", "-o", "x.png", "--size", "99999999999999999999x10"), "an image size must be between"),
    (("render", "{f}", "-o", "x.png", "--frames", "1:x"), "frames are written A:B"),
    (("render", "{f}", "-o", "x.png", "--frames", "9" * 30), "is too far"),
    (("export", "{f}", "-o", "x.rib", "--size", "-3x2"), "a size is written WxH"),
])
def test_sizes_and_frame_ranges_are_checked(tmp_path, args, message):
    f = script(tmp_path, "cube(1);\n")
    os.chdir(tmp_path)
    result = run(*[a.format(f=f) for a in args])
    assert result.exit_code == 1 and message in result.output and "Traceback" not in result.output


# ---------------------------------------------------------------- files
def test_a_byte_order_mark_is_accepted_by_check_and_realise_and_kept_by_fmt(tmp_path):
    f = tmp_path / "bom.charli"
    f.write_bytes(b"\xef\xbb\xbfcube( 1 ) ;\n")
    assert run("check", f).exit_code == 0
    assert run("realise", f).output == "cube( 1 )\n"
    assert run("fmt", "--check", f).exit_code == 1
    assert run("fmt", "--write", f).exit_code == 0
    assert f.read_bytes() == b"\xef\xbb\xbfcube(1);\n"
    assert run("fmt", "--check", f).exit_code == 0


def test_fmt_write_through_a_symlink_formats_the_target_and_keeps_the_link(tmp_path):
    target = tmp_path / "real.charli"
    target.write_text("cube( 1 ) ;\n")
    link = tmp_path / "link.charli"
    link.symlink_to(target.name)
    assert run("fmt", "--write", link).exit_code == 0
    assert link.is_symlink() and os.readlink(link) == target.name
    assert target.read_text() == "cube(1);\n"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["link.charli", "real.charli"]


def test_a_missing_file_is_named_once(tmp_path):
    missing = tmp_path / "nope.charli"
    for args in (("check", missing), ("realise", missing), ("fmt", missing), ("export", missing, "-o", "x.glb")):
        result = run(*args)
        assert result.exit_code == 1
        first = result.output.splitlines()[0]
        assert first == f"{missing}: error: cannot read: No such file or directory"
        assert result.output.count(str(missing)) == 1


def test_a_file_that_is_not_utf8_is_an_error_at_its_line_and_column(tmp_path):
    f = tmp_path / "latin.charli"
    f.write_bytes(b"cube(1);\ncube(2); // caf\xe9\n")
    result = run("check", f)
    assert result.exit_code == 1
    assert result.output.startswith(f"{f}:2:16: error: cannot read: the file is not UTF-8 text (byte 0xe9)")
