"""Renderers at scale, counted: layouts worked out once a combination, cameras fitted on extreme points.

The million-record field of bench/scale.py is what these protect; here the
scenes are small and the checks are counts and equalities, not timings.
"""

import numpy as np
import pytest

import charli
from charli.render import camera as camera_module
from charli.render import scene as scene_module
from charli.render.camera import frame
from charli.render.scene import FILL, LINE, WIRE, GeometryCache, layout

SCENE = """
def row(y)
    cube(1) translate(0, y, 0);
    cube(1) colour(1, 0, 0) translate(1, y, 0);
    cube(1) opacity(0.5) translate(2, y, 0);
    sphere(0.5) shininess(20) translate(3, y, 0);
    cube(1) wireframe(1) colour(0, 1, 0) translate(4, y, 0);
    line(<0, 0, 0>, <1, 0, 0>) translate(5, y, 0);
    line(<0, 0, 0>, <1, 1, 0>) colour(0, 0, 1) opacity(2) translate(6, y, 0);
    cube(2) translate(7, y, 0);
end;
camera(40) translatez(30);
colour(0.5, 0.5, 0.5);
pointlight(1) translate(3, 5, 2);
row(0);
row(2);
cube(1) translatez({0 at 0 sec linear 3 at 1 sec});
"""


def reference_layout(prims, attrs, surface=(0.8, 0.8, 0.8), line=(0.08, 0.08, 0.08)):
    """The layout by its definition, primitive by primitive."""
    colours = np.zeros((len(prims), 4), dtype=np.float32)
    shine = np.full(len(prims), -1.0, dtype=np.float32)
    groups: dict = {}
    for i, (rec, a) in enumerate(zip(prims, attrs)):
        if rec.role not in ("surface", "line") or rec.geometry is None:
            continue
        op = min(max(float(a.get("opacity", 1.0)), 0.0), 1.0)
        c = a.get("colour")
        if rec.role == "line":
            kind = LINE
        else:
            kind = WIRE if a.get("wireframe", False) else FILL
        rgb = c if c is not None else (surface if kind == FILL else line)
        colours[i] = (*rgb, op)
        s = a.get("shininess")
        shine[i] = -1.0 if s is None else max(0.0, float(s))
        groups.setdefault((id(rec.geometry), kind, op < 1.0), []).append(i)
    return groups, colours, shine


def test_the_layout_is_the_one_its_definition_gives():
    k = charli.loads(SCENE)
    for f in (0, 12):
        r = k.goto_frame(f)
        lay = layout(r.prims, r.attributes(), GeometryCache())
        groups, colours, shine = reference_layout(r.prims, r.attributes())
        got = {(id(b.info.geometry), b.kind, b.transparent): b.indices.tolist() for b in lay.batches}
        assert got == groups
        assert list(got) == list(groups)   # batches in order of their first instance
        assert np.array_equal(lay.colours, colours) and np.array_equal(lay.shininess, shine)


def test_a_field_is_laid_out_from_one_look(monkeypatch):
    looks = []
    original = scene_module._look

    def counted(*args):
        looks.append(args[0])
        return original(*args)

    monkeypatch.setattr(scene_module, "_look", counted)
    cubes = "\n".join(f"    cube(0.8) translate({i % 50}, 0, {i // 50});" for i in range(2500))
    r = charli.loads(f"def field\n{cubes}\nend;\nfield;\n").goto_frame(0)
    lay = layout(r.prims, r.attributes(), GeometryCache())
    assert len(looks) == 1                       # 2,500 cubes: one geometry, one look, one run
    assert len(lay.batches) == 1 and len(lay.batches[0].indices) == 2500


def test_cameras_and_lights_are_found_without_walking_the_attributes():
    k = charli.loads(SCENE)
    r = k.goto_frame(0)
    assert [p.name for p in r.cameras] == ["camera"] and [p.name for p in r.lights] == ["pointlight"]
    assert r.lights[0].attributes["colour"] == (0.5, 0.5, 0.5)
    field = charli.loads("def f\n" + "\n".join(f"    cube(1) translate({i}, 0, 0);" for i in range(100))
                         + "\nend;\nf;\n").goto_frame(0)
    assert field.cameras == [] and field.lights == [] and field._attrs is None


def test_a_patched_realisation_keeps_the_attributes_it_cannot_have_changed():
    k = charli.loads(SCENE)
    r0 = k.goto_frame(0)
    attrs, roles = r0.attributes(), r0.roles()
    r1 = k.goto_frame(5)                         # only a translatez moved: shapes and looks as they were
    assert k.stats["patched"] == 1
    assert r1.attributes() is attrs and r1.roles() is roles
    k2 = charli.loads("cube(1) colour(time, 0, 0);\nsphere(1);\n")
    a0 = k2.goto_frame(0).attributes()
    r = k2.goto_frame(6)                         # a colour changed: the attributes are read again
    assert r.attributes() is not a0 and r.attributes()[0]["colour"] == (0.25, 0.0, 0.0)
    k3 = charli.loads("sphere({ 1 at 0 sec linear 2 at 1 sec });\npointlight(1);\n")
    roles = k3.goto_frame(0).roles()
    assert k3.goto_frame(6).roles() is not roles  # a shape changed: which are lights is read again


@pytest.mark.parametrize("kind", ["box", "flat", "line", "few"])
def test_the_default_camera_fitted_on_extreme_points_is_the_one_fitted_on_all(kind, monkeypatch):
    monkeypatch.setattr(camera_module, "HULL_FROM", 64)  # (the hull of these few points, as of millions)
    rng = np.random.default_rng(7)
    pts = {"box": rng.random((20_000, 3)) * [40, 3, 20],
           "flat": np.c_[rng.random((5000, 1)) * 9, np.zeros((5000, 1)), rng.random((5000, 1)) * 4],
           "line": np.c_[np.arange(500.0), np.zeros(500), np.zeros(500)],
           "few": rng.random((10, 3))}[kind]
    reduced = frame(pts, 16 / 9).matrix
    monkeypatch.setattr(camera_module, "_extreme_points", lambda p, *axes: np.arange(len(p)))
    assert np.array_equal(reduced, frame(pts, 16 / 9).matrix)


def test_a_field_of_boxes_is_fitted_on_a_few_dozen_points(monkeypatch):
    monkeypatch.setattr(camera_module, "HULL_FROM", 64)
    g = np.stack(np.meshgrid(np.arange(100.0), [0.0, 0.8], np.arange(100.0)), -1).reshape(-1, 3)
    pts = np.concatenate([g, g + [0.8, 0, 0], g + [0, 0, 0.8], g + [0.8, 0, 0.8]])
    cam = frame(pts, 16 / 9)
    right, up, back = cam.basis()
    assert len(camera_module._extreme_points(pts, right, up, back)) <= 64 < len(pts)


def test_holding_the_camera_of_a_still_scene_reads_its_boxes_once(monkeypatch):
    from charli.render import loop

    monkeypatch.setattr(camera_module, "HULL_FROM", 64)

    text = "def f\n" + "\n".join(f"    cube(1) translate({i}, 0, {i % 7});" for i in range(40)) + "\nend;\nf;\n"
    calls = []
    original = scene_module.world_points
    monkeypatch.setattr(scene_module, "world_points", lambda *a: calls.append(1) or original(*a))
    held = loop.hold_camera(charli.loads(text), range(0, 49), (320, 240))
    assert len(calls) == 1                        # every frame is the same picture (see test_framing.py)
    for script in (text, "def H\n    line(<-0.5, 0, 0>, <0.5, 0, 0>);\n    H scalexyz(0.7) rotatey(90) "
                         "translatex(-0.5);\n    H scalexyz(0.7) rotatey(-90) translatex(0.5);\n    limit 7;\nend;\nH;\n"):
        r = charli.loads(script).goto_frame(0)
        boxes = original(layout(r.prims, r.attributes(), GeometryCache()).batches, r.world)
        held = loop.hold_camera(charli.loads(script), range(0, 49), (320, 240))
        assert np.array_equal(held.matrix, frame(boxes, 320 / 240).matrix)  # from the hull's vertices
        assert len(camera_module.hull_points(boxes)) < len(boxes) / 10


def test_below_a_million_points_the_default_camera_reads_them_all():
    """(the hull's vertices are found with scipy, whose import costs more than fitting such a scene)"""
    pts = np.random.default_rng(3).random((5000, 3))
    assert len(camera_module.hull_points(pts)) == len(pts)
    assert len(camera_module._extreme_points(pts, *frame(pts, 1.0).basis())) == len(pts)
