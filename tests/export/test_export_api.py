"""The export API, the `export` command, the animation's length, the hierarchy walk, atomic writes."""

from __future__ import annotations

import os
from pathlib import Path

import numpy as np
import pytest
from click.testing import CliRunner

import charli
from charli.errors import CharliError
from charli.export import EXPORTERS, export, exporter_for
from charli.cli.export import export_command
from charli.export.sampling import animation_frames, decompose, sample, split_shear, trs_matrix, walk

THESIS = Path(__file__).resolve().parents[2] / "examples" / "thesis"
EXAMPLES = ["body_fixed", "tree", "h", "two_lines", "colours", "h_animated"]


def thesis(name: str):
    return charli.load(THESIS / f"{name}.charli")


def test_the_table_of_exporters():
    assert set(EXPORTERS) == {".glb", ".gltf", ".usda", ".usdc", ".usd", ".obj", ".rib", ".pov"}
    assert exporter_for("a/B.GLB").__name__ == "charli.export.gltf"
    with pytest.raises(CharliError, match="suffix '.xyz'"):
        exporter_for("scene.xyz")


def test_the_animation_s_length():
    assert animation_frames(thesis("two_lines")) == range(0, 49)
    assert animation_frames(thesis("h_animated")) == range(0, 97)
    assert animation_frames(thesis("colours")) == range(0, 241)
    assert animation_frames(thesis("h")) == range(0, 1)
    assert animation_frames(charli.loads("cube({1 at frame 0 linear 2 at frame 30});")) == range(0, 31)
    assert animation_frames(charli.loads("cube({1 at 0 sec linear 2 at 1 sec});", fps=10)) == range(0, 11)


@pytest.mark.parametrize("name", EXAMPLES)
def test_the_walk_gives_instance_paths_and_world_matrices(name):
    k = thesis(name)
    frames = animation_frames(k)
    r = k.goto_frame(frames[-1])
    entries = walk(r)
    by_key = {e.key: e for e in entries}
    paths = r.instance_paths()
    prims = [e for e in entries if e.record is not None]
    assert len(prims) == len(r.prims)
    for e in prims:
        assert (e.parent and by_key[e.parent].path or "") == paths[e.index]
        m, p = e.local, e.parent
        while p is not None:
            m = by_key[p].local @ m
            p = by_key[p].parent
        np.testing.assert_allclose(m, r.world[e.index], atol=1e-12)


def test_sampling_merges_frames_and_marks_absences():
    k = charli.loads("if time > 0.5 cube(1); end; sphere(1) translatey(time);")
    s = sample(k, range(0, 25))
    sphere, cube = s.nodes.values()  # in order of first appearance
    assert sphere.always and sphere.moves
    assert cube.present == [f / 24 > 0.5 for f in range(25)]
    assert s.structure_changes


@pytest.mark.parametrize("src, expected", [
    ("cube(1) translatex({0 at 0 sec step 1 at 1 sec});", "STEP"),
    ("var x; x = {0 at 0 sec step 1 at 1 sec}; cube(1) translatex(x);", "STEP"),
    ("def a(p) cube(1) translatex(p); end; a({0 at 0 sec step 1 at 1 sec step 3 at 2 sec});", "STEP"),
    ("cube(1) translatex(frame);", "STEP"),
    ("cube(1) translatex({0 at 0 sec step 1 at 1 sec linear 2 at 2 sec});", "LINEAR"),
    ("cube(1) translatex({0 at 0 sec spline 1 at 1 sec spline 0 at 2 sec});", "LINEAR"),
    ("cube(1) translatex(time);", "LINEAR"),
])
def test_interpolation_follows_the_sources_of_time(src, expected):
    s = sample(charli.loads(src), range(0, 3))
    (node,) = [n for n in s.nodes.values() if n.kind == "surface"]
    assert s.interpolation(node.items) == expected


def test_decompositions():
    q = np.array([0.1, 0.2, 0.3, 0.9])
    q /= np.linalg.norm(q)
    m = trs_matrix([1, 2, 3], q, [2, 3, -4])
    t, q2, s = decompose(m)
    np.testing.assert_allclose(trs_matrix(t, q2, s), m, atol=1e-12)
    shear = np.eye(4)
    shear[0, 1] = 0.5
    assert decompose(shear) is None
    outer, inner = split_shear(shear)
    np.testing.assert_allclose(trs_matrix(*outer) @ trs_matrix(*inner), shear, atol=1e-12)


def test_the_export_command(tmp_path):
    runner = CliRunner()
    src = str(THESIS / "two_lines.charli")
    res = runner.invoke(export_command, [src, "-o", str(tmp_path / "t.glb")])
    assert res.exit_code == 0, res.output
    assert res.output.startswith("wrote ") and (tmp_path / "t.glb").exists()
    res = runner.invoke(export_command, [src, "-o", str(tmp_path / "t.obj"), "--frames", "10:12"])
    assert res.exit_code == 0, res.output
    assert sorted(os.listdir(tmp_path)) == ["t.glb", "t_0010.mtl", "t_0010.obj", "t_0011.mtl", "t_0011.obj",
                                            "t_0012.mtl", "t_0012.obj"]
    assert "6 files" in res.output
    res = runner.invoke(export_command, [src, "-o", str(tmp_path / "one.pov"), "--frames", "3", "--size", "64x32"])
    assert res.exit_code == 0 and (tmp_path / "one.pov").exists()
    res = runner.invoke(export_command, [src, "-o", str(tmp_path / "t.usda"), "--fps", "12"])
    assert res.exit_code == 0
    assert "timeCodesPerSecond = 12" in (tmp_path / "t.usda").read_text()
    for args, message in (([src, "-o", str(tmp_path / "t.xyz")], "the suffix"),
                          ([src, "-o", str(tmp_path / "t.rib"), "--frames", "5:2"], "is empty"),
                          ([src, "-o", str(tmp_path / "no" / "t.rib")], "does not exist"),
                          ([str(tmp_path / "missing.charli"), "-o", str(tmp_path / "t.rib")], "cannot read")):
        res = runner.invoke(export_command, args)
        assert res.exit_code == 1
        assert "error" in res.output and "Traceback" not in res.output


@pytest.mark.parametrize("suffix", sorted(EXPORTERS))
def test_writes_are_atomic(tmp_path, suffix, monkeypatch):
    k = thesis("body_fixed")
    out = tmp_path / f"scene{suffix}"
    files = export(k, out)
    assert [Path(f).name for f in files][0] == out.name
    assert sorted(os.listdir(tmp_path)) == sorted(Path(f).name for f in files)  # no temporary file left
    before = out.read_bytes()

    # a failure while writing leaves the previous file whole, and no temporary file behind
    import charli.fileio as fileio
    from charli.export import exporter_for as module_for

    module = module_for(out)

    def broken(path, data):
        raise KeyboardInterrupt

    monkeypatch.setattr(module, "write_atomic", broken, raising=False)
    if suffix in (".usda", ".usdc", ".usd"):
        monkeypatch.setattr(module.os, "replace", lambda a, b: (_ for _ in ()).throw(KeyboardInterrupt()))
    with pytest.raises(KeyboardInterrupt):
        export(k, out)
    assert out.read_bytes() == before
    assert sorted(os.listdir(tmp_path)) == sorted(Path(f).name for f in files)
    assert fileio.write_atomic is not broken
