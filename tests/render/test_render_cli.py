"""`charli render FILE -o OUT`."""

import av
from click.testing import CliRunner
from PIL import Image

from charli.cli import main
from charli.render.pov import povray_path

MOVING = "cube(1) colour(1, 0.3, 0) translatex({-2 at 0 sec linear 2 at 0.5 sec});\n"


def run(*args):
    return CliRunner().invoke(main, list(args), catch_exceptions=False)


def script(tmp_path, text=MOVING, name="scene.charli"):
    f = tmp_path / name
    f.write_text(text)
    return str(f)


def count(path):
    with av.open(str(path)) as c:
        s = c.streams.video[0]
        return sum(1 for _ in c.decode(s)), (s.codec_context.width, s.codec_context.height)


def test_render_mp4_of_the_whole_animation(gl, tmp_path):
    out = tmp_path / "scene.mp4"
    result = run("render", script(tmp_path), "-o", str(out), "--size", "64x48")
    assert result.exit_code == 0, result.output
    assert f"wrote {out}: 13 frames" in result.output          # 0 to 0.5 s at 24 frames a second
    assert count(out) == (13, (64, 48))


def test_frames_fps_and_size(gl, tmp_path):
    out = tmp_path / "a.mp4"
    result = run("render", script(tmp_path), "-o", str(out), "--frames", "2:5", "--fps", "12", "--size", "32x24")
    assert result.exit_code == 0, result.output
    assert count(out) == (4, (32, 24))


def test_png_sequence_and_gif_and_poster(gl, tmp_path):
    s = script(tmp_path)
    assert run("render", s, "-o", str(tmp_path / "f" / "%03d.png"), "--frames", "0:2", "--size", "32x24").exit_code == 0
    assert sorted(p.name for p in (tmp_path / "f").iterdir()) == ["000.png", "001.png", "002.png"]
    assert run("render", s, "-o", str(tmp_path / "a.gif"), "--size", "32x24").exit_code == 0
    with Image.open(tmp_path / "a.gif") as im:
        assert im.n_frames == 13
    result = run("render", s, "-o", str(tmp_path / "p.png"), "--frames", "6", "--size", "32x24",
                 "--background", "#000000")
    assert result.exit_code == 0, result.output
    with Image.open(tmp_path / "p.png") as im:
        assert im.getpixel((0, 0)) == (0, 0, 0)


def test_svg_renderer(tmp_path):
    out = tmp_path / "h.svg"
    result = run("render", script(tmp_path, "line(<0,0,0>, <1,0,0>);"), "-o", str(out))
    assert result.exit_code == 0, result.output
    assert out.read_text().startswith("<svg")
    png = tmp_path / "h.png"
    result = run("render", script(tmp_path, "line(<0,0,0>, <1,0,0>);"), "-o", str(png), "--renderer", "svg",
                 "--size", "40x30")
    assert result.exit_code == 0, result.output
    with Image.open(png) as im:
        assert im.size == (40, 30)


def test_errors_are_diagnostics_with_exit_1(tmp_path):
    s = script(tmp_path)
    cases = [
        (["--size", "big"], "a size is written WxH"),
        (["--size", "63x48"], "even width and height"),
        (["--frames", "9:3"], "is empty"),
        (["--background", "purple"], "background"),
    ]
    for extra, message in cases:
        result = run("render", s, "-o", str(tmp_path / "x.mp4"), *extra)
        assert result.exit_code == 1, extra
        assert message in result.output and "Traceback" not in result.output
    result = run("render", s, "-o", str(tmp_path / "x.avi"))
    assert result.exit_code == 1 and "cannot tell what to write" in result.output
    result = run("render", str(tmp_path / "missing.charli"), "-o", str(tmp_path / "x.mp4"))
    assert result.exit_code == 1 and "cannot read" in result.output
    bad = script(tmp_path, "cube(1)\n", "bad.charli")
    result = run("render", bad, "-o", str(tmp_path / "x.mp4"))
    assert result.exit_code == 1 and "bad.charli:" in result.output
    assert not (tmp_path / "x.mp4").exists()


def test_pov_renderer_says_when_povray_is_missing(tmp_path):
    if povray_path() is not None:
        return
    result = run("render", script(tmp_path), "-o", str(tmp_path / "x.png"), "--renderer", "pov")
    assert result.exit_code == 1 and "povray" in result.output and "not installed" in result.output


def test_ctrl_c_is_reported_and_writes_nothing(tmp_path, monkeypatch):
    def interrupted(*a, **kw):
        raise KeyboardInterrupt

    monkeypatch.setattr("charli.render.loop.render", interrupted)
    result = run("render", script(tmp_path), "-o", str(tmp_path / "x.mp4"))
    assert result.exit_code == 130 and "interrupted" in result.output
    assert sorted(p.name for p in tmp_path.iterdir()) == ["scene.charli"]


def test_rendering_one_picture_imports_only_what_drawing_it_uses(gl, tmp_path):
    # a cold `charli render` of a PNG: no video encoder, no scipy, and no numpy.ma (which np.unique
    # imports, 10-40 ms of a process whose goal is a second)
    import json
    import subprocess
    import sys

    out = tmp_path / "a.png"
    code = ("import sys, json\nfrom charli.cli import main\n"
            f"sys.argv = ['charli', 'render', {script(tmp_path, 'cube(1);')!r}, '-o', {str(out)!r}, "
            "'--size', '64x48', '--no-progress']\n"
            "try:\n    main()\nexcept SystemExit:\n    pass\nprint(json.dumps(sorted(sys.modules)))")
    done = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    mods = set(json.loads(done.stdout.splitlines()[-1]))
    assert out.exists() and "moderngl" in mods  # (it did render, on the gl renderer)
    assert not {m.split(".")[0] for m in mods} & {"scipy", "av", "trimesh", "dask"}
    assert "numpy.ma" not in mods
