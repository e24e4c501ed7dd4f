"""OBJ export: world-space meshes that trimesh reloads, groups by instance path, a file per frame."""

from __future__ import annotations

import os
from pathlib import Path

import numpy as np
import pytest

trimesh = pytest.importorskip("trimesh")

import charli  # noqa: E402
from charli.export import export  # noqa: E402

THESIS = Path(__file__).resolve().parents[2] / "examples" / "thesis"


def thesis(name: str):
    return charli.load(THESIS / f"{name}.charli")


def kernel_points(r) -> np.ndarray:
    pts = [np.asarray(rec.vertices) @ w[:3, :3].T + w[:3, 3] for rec, w, _ in r.primitives(("surface",))]
    return np.concatenate(pts)


@pytest.mark.parametrize("name", ["body_fixed", "tree", "colours"])
def test_reloads_with_trimesh_with_the_kernel_s_vertices(tmp_path, name):
    k = thesis(name)
    out = tmp_path / f"{name}.obj"
    files = export(k, out, frames=range(0, 1))
    assert files == [str(out), str(tmp_path / f"{name}.mtl")]
    r = k.goto_frame(0)
    expected = kernel_points(r)
    mesh = trimesh.load(str(out), force="mesh", process=False)
    assert len(mesh.vertices) == len(expected)
    np.testing.assert_allclose(mesh.bounds, [expected.min(axis=0), expected.max(axis=0)], atol=1e-6)
    if name != "tree":  # (288,752 vertices: once is enough)
        scene = trimesh.load(str(out), force="scene", process=False)
        assert sum(len(g.vertices) for g in scene.geometry.values()) == len(expected)


def test_groups_materials_and_lines(tmp_path):
    export(thesis("body_fixed"), tmp_path / "body.obj")
    text = (tmp_path / "body.obj").read_text()
    assert "mtllib body.mtl" in text
    assert "g body/upper_body/arm_2/lower_arm/cube_2" in text  # `#` is a comment in OBJ
    assert text.count("\nf ") == 15 * 6
    mtl = (tmp_path / "body.mtl").read_text()
    assert "newmtl charli_1" in mtl and "Kd 0.8 0.8 0.8" in mtl
    export(thesis("h"), tmp_path / "h.obj")
    h = (tmp_path / "h.obj").read_text()
    assert h.count("\nl ") == 31
    assert "Kd 0.08 0.08 0.08" in (tmp_path / "h.mtl").read_text()


def test_a_file_per_frame_named_by_frame_number(tmp_path):
    k = thesis("colours")
    files = export(k, tmp_path / "c.obj", frames=range(0, 3))
    names = sorted(os.listdir(tmp_path))
    assert names == ["c_0000.mtl", "c_0000.obj", "c_0001.mtl", "c_0001.obj", "c_0002.mtl", "c_0002.obj"]
    assert files[0] == str(tmp_path / "c_0000.obj")
    for f in range(3):
        r = k.goto_frame(f)
        colours = [a["colour"] for _, _, a in r.primitives()]
        mtl = (tmp_path / f"c_{f:04d}.mtl").read_text()
        assert f"mtllib c_{f:04d}.mtl" in (tmp_path / f"c_{f:04d}.obj").read_text()
        for c in colours:
            assert "Kd " + " ".join(f"{x:.9g}" for x in c) in mtl
    # the whole animation by default: frames 0 to 240
    (tmp_path / "all").mkdir()
    files = export(k, tmp_path / "all" / "c.obj")
    assert len(files) == 2 * 241 and files[-2].endswith("c_0240.obj")


def test_mirrored_primitives_still_face_out(tmp_path):
    k = charli.loads("cube(1) scale(-1, 1, 1) translatex(2); cube(1);")
    export(k, tmp_path / "m.obj")
    scene = trimesh.load(str(tmp_path / "m.obj"), force="scene", process=False, group_material=False,
                         split_object=True)
    assert len(scene.geometry) == 2
    for g in scene.geometry.values():
        assert g.volume == pytest.approx(1.0)


def test_shininess_and_opacity_in_the_mtl(tmp_path):
    export(charli.loads("cube(1) colour(1, 0, 0) opacity(0.25) shininess(40);"), tmp_path / "s.obj")
    mtl = (tmp_path / "s.mtl").read_text()
    assert "Kd 1 0 0" in mtl and "d 0.25" in mtl and "Ns 40" in mtl and "Ks 0.5 0.5 0.5" in mtl


def test_blobs_are_blended(tmp_path):
    from charli.export.sampling import realise

    k = charli.loads("blob(<0, 0, 0>, 1, 1) translatex(0.5); blob(<1, 0, 0>, 1, 1);")
    export(k, tmp_path / "b.obj")
    mesh = trimesh.load(str(tmp_path / "b.obj"), force="mesh", process=False)
    expected = kernel_points(realise(k, 0))
    assert len(mesh.vertices) == len(expected)
    np.testing.assert_allclose(mesh.vertices, expected, atol=1e-8)
