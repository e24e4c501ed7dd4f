"""Casting in the kernel: the hill, chains of conversions, and caching counted."""

from pathlib import Path

import numpy as np
import pytest

import charli
from charli.errors import CharliError

HILL = Path(__file__).resolve().parents[2] / "examples" / "thesis" / "hill.charli"


def the_mesh(k):
    return [r for r in k.realisation if r.kind == "primitive"][0]


def test_the_hill():
    k = charli.load(HILL)
    m = the_mesh(k)
    assert m.name == "mesh" and m.vertices.shape == (41 * 41, 3) and len(m.faces) == 3200
    apex = m.vertices[np.argmax(m.vertices[:, 1])]
    assert tuple(apex) == (13.0, 3.0, 24.0)
    flat = charli.loads(HILL.read_text().replace("pull( 3 )", "pull( 0 )"), str(HILL))
    before = the_mesh(flat).vertices
    moved = np.linalg.norm(m.vertices - before, axis=1) > 0
    distance = np.linalg.norm(before - (13.0, 0.0, 24.0), axis=1)
    assert moved.any() and not moved[distance >= 5].any()


def test_only_operation_arguments_changing_reapplies_without_recasting():
    text = HILL.read_text().replace("pull( 3 )", "pull( { 0 at 0 sec linear 3 at 2 sec } )")
    k = charli.loads(text, str(HILL))
    k.goto_frame(0)
    assert k.stats["casts_performed"] == 1
    k.goto_frame(24)
    assert k.stats["casts_performed"] == 0
    apex = the_mesh(k).vertices[:, 1].max()
    assert apex == pytest.approx(1.5)
    k.goto_frame(24)
    assert k.stats["casts_performed"] == 0 and k.stats["records_rebuilt"] == 0


def test_a_cast_model_whose_realisation_changes_is_cast_again():
    k = charli.loads("def two\n  cube(1);\n  cube(1) translatex({ 0 at 0 sec linear 2 at 1 sec });\nend;\n"
                     "two cast to mesh;\n")
    k.goto_frame(0)
    assert the_mesh(k).vertices.shape == (8, 3)  # the cubes coincide: welded into one
    k.goto_frame(24)
    assert k.stats["casts_performed"] == 1
    assert the_mesh(k).vertices.shape == (16, 3)
    assert the_mesh(k).vertices[:, 0].max() == pytest.approx(2.5)


def test_chains_of_conversions_and_casting_back():
    k = charli.loads("cube(2) cast to mesh cast to polygon;\nline(<0,0,0>, <1,0,0>) cast to mesh;\n")
    prims = [r for r in k.realisation if r.kind == "primitive"]
    assert [r.name for r in prims[:-1]] == ["polygon"] * 6  # the cube's 6 squares, one polygon each
    assert prims[-1].name == "mesh" and len(prims[-1].faces) > 0


def test_operations_on_a_cast_sphere_with_transforms_after_the_cast():
    k = charli.loads("sphere(1) cast to mesh select(<0, 1, 0>) range(0.5) pull(1) translatex(5);")
    (rec, world, _), = k.realisation.primitives()
    assert rec.vertices[:, 1].max() == pytest.approx(2.0)
    assert world[0, 3] == 5.0


def test_a_cast_with_no_way_there_is_an_error_at_the_cast():
    with pytest.raises(CharliError) as info:
        charli.loads("camera(40) cast to mesh;").goto_frame(0)
    assert "cannot cast `camera` to `mesh`" in info.value.message


def test_pull_without_select_is_placed_at_the_operation():
    with pytest.raises(CharliError) as info:
        charli.loads("sphere(1) cast to mesh pull(1);").goto_frame(0)
    assert "select" in info.value.message and info.value.column == 24


CONSUMERS = """
def profile
    polyline(<0, 0, 0>, <1, 0.2, 0>, <0.6, 1, 0>, <0.8, 2, 0>, <0, 2.2, 0>);
end;
def box cube(1.5); end;
def ball sphere(1); end;
lathe(profile, 32);
morph(box, ball, { 0 at 0 sec linear 1 at 2 sec }) translatex(3);
"""


def test_models_consumed_by_lathe_and_morph():
    import trimesh

    k = charli.loads(CONSUMERS)
    k.goto_frame(0)
    vase, shape = [r for r in k.realisation if r.kind == "primitive"]
    assert vase.name == "lathe" and vase.vertices[:, 1].max() == pytest.approx(2.2)
    solid = trimesh.Trimesh(vase.vertices, vase.geometry.triangles, process=False)
    assert solid.is_watertight and solid.volume > 0
    assert np.abs(shape.vertices).max() == pytest.approx(0.75, abs=0.01)  # the box at t = 0
    k.goto_frame(48)
    shape = [r for r in k.realisation if r.kind == "primitive"][1]
    assert np.linalg.norm(shape.vertices, axis=1) == pytest.approx(1.0, abs=0.02)  # the ball at t = 1
    k.goto_frame(48)
    assert k.stats["records_rebuilt"] == 0  # nothing changed: neither rebuilt


def test_a_consumer_needs_models():
    with pytest.raises(CharliError):
        charli.loads("lathe(3, 32);")


@pytest.mark.parametrize("path", sorted((Path(__file__).resolve().parents[2] / "examples" / "modelling").glob("*.charli")),
                         ids=lambda p: p.stem)
def test_modelling_examples_realise_over_their_animation(path):
    k = charli.load(path)
    for f in (0, 24, 48, 72):
        r = k.goto_frame(f)
        shapes = list(r.primitives())
        assert shapes and all(len(rec.geometry.triangles) > 0 for rec, _, _ in shapes)
    assert len(k.realisation.cameras) == 1


def test_automatic_casting_for_a_renderer_that_draws_only_meshes():
    k = charli.loads("def c cube(1); end;\nc translatex(2);\nc translatex(-2);\nline(<0,0,0>, <1,0,0>);\n")
    r = k.realisation_for({"mesh"})
    assert [p.name for p in r.prims] == ["mesh", "mesh", "mesh"]
    assert r.world[0][0, 3] == 2.0 and r.world[1][0, 3] == -2.0
    assert r.prims[0] is r.prims[1]  # the same cube record is cast once
    assert k.stats["autocasts_performed"] == 2
    k.goto_frame(1)
    k.realisation_for({"mesh"})
    assert k.stats["autocasts_performed"] == 0  # cached across frames


def test_blobs_left_for_automatic_casting_blend_and_follow_their_motion():
    import trimesh

    text = "blob(<0, 0, 0>, 2, 1);\nblob(<{ 1 at 0 sec linear 6 at 1 sec }, 0, 0>, 2, 1);\n"
    k = charli.loads(text)
    near = k.realisation_for({"mesh"})
    assert [p.name for p in near.prims] == ["mesh"]
    merged = trimesh.Trimesh(near.prims[0].vertices, near.prims[0].geometry.triangles, process=False)
    assert len(merged.split(only_watertight=False)) == 1  # close blobs blend into one surface
    k.goto_frame(24)
    far = k.realisation_for({"mesh"})
    apart = trimesh.Trimesh(far.prims[0].vertices, far.prims[0].geometry.triangles, process=False)
    assert len(apart.split(only_watertight=False)) == 2
    assert far.prims[0].vertices[:, 0].max() > 6.5


def test_a_cast_that_makes_several_primitives_marks_them_as_one_group():
    k = charli.loads("cube(2) cast to mesh cast to polygon;")
    prims = [r for r in k.realisation if r.kind == "primitive"]
    assert prims[0].group == 6 and all(p.group == 1 for p in prims[1:])


def test_the_log_of_operations_appends_to_the_cast_and_to_the_script():
    k = charli.loads("sphere(1) cast to mesh select(<0, 1, 0>) range(0.5);")
    item = k.node().items[0]
    k.goto_frame(0)
    k.append_operation(item, "pull(1)")
    k.goto_frame(0)
    assert next(k.realisation.primitives())[0].vertices[:, 1].max() == pytest.approx(2.0)
    assert k.to_script() == "sphere(1) cast to mesh select(<0, 1, 0>) range(0.5) pull(1);\n"
    with pytest.raises(CharliError):
        k.append_operation(item, "translatex(1)")


def test_a_frame_in_which_nothing_feeding_a_cast_changed_does_not_walk_its_input(monkeypatch):
    # a cast model's primitives are grouped by type only when its realisation is new to the cast:
    # the frame that finds the same realisation again reuses the cast without reading them
    import charli.kernel.instances as instances

    grouped = []
    real = instances.cast_pieces
    monkeypatch.setattr(instances, "cast_pieces", lambda frag: grouped.append(frag) or real(frag))
    k = charli.loads("def two\n  cube(1);\n  cube(1) translatex({ 0 at 0 sec linear 2 at 1 sec });\nend;\n"
                     "two cast to mesh;\n")
    k.goto_frame(0)
    assert len(grouped) == 1
    k.goto_frame(0)
    assert len(grouped) == 1 and k.stats["casts_performed"] == 0
    k.goto_frame(12)
    assert len(grouped) == 2 and k.stats["casts_performed"] == 1
