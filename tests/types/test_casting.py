"""The shipped conversions and the cheapest-chain search."""

from __future__ import annotations

import math
from types import SimpleNamespace

import numpy as np
import pytest
import trimesh
from hypothesis import given, settings
from hypothesis import strategies as st

from charli.errors import CharliError
from charli.kernel.registry import Conversion, Registry
from charli.types.base import BuildSettings, Geometry
from charli.types.casting import (
    SHIPPED_CONVERSIONS, apply_chain, blob_data, blobs_to_mesh, find_chain, lines_to_mesh, mesh_to_polygon,
    surfaces_to_mesh,
)
from charli.types.consumers import Lathe, Morph
from charli.types.primitives import SHIPPED as PRIMITIVES
from charli.types.softobjects import Blob, iso_radius, polygonise_blobs

SETTINGS = BuildSettings()
I4 = np.eye(4)


def translate(x=0.0, y=0.0, z=0.0) -> np.ndarray:
    m = np.eye(4)
    m[:3, 3] = (x, y, z)
    return m


def scale(s: float) -> np.ndarray:
    return np.diag([s, s, s, 1.0])


def build(name: str, *args) -> Geometry:
    types = {t.name: t() for t in (*PRIMITIVES, Blob, Morph, Lathe)}
    stype = types[name]
    full = tuple(args) + tuple(p.default for p in stype.params[len(args):])
    return stype.build(full, SETTINGS)


def as_trimesh(g: Geometry) -> trimesh.Trimesh:
    return trimesh.Trimesh(np.asarray(g.vertices), np.asarray(g.triangles), process=False)


def assert_welded_mesh(g: Geometry) -> None:
    """The "mesh" invariant: triangle-backed, shared vertices, no repeated or unused vertex."""
    v, f = np.asarray(g.vertices), np.asarray(g.triangles)
    assert f.shape[1:] == (3,) and not v.flags.writeable
    assert len(np.unique(np.round(v / 1e-9), axis=0)) == len(v)
    assert np.all((f[:, 0] != f[:, 1]) & (f[:, 1] != f[:, 2]) & (f[:, 2] != f[:, 0]))
    assert np.array_equal(np.unique(f), np.arange(len(v)))


def conversion(source: str, target: str) -> Conversion:
    (c,) = [c for c in SHIPPED_CONVERSIONS if (c.source, c.target) == (source, target)]
    return c


# -- the shipped list -----------------------------------------------------------------------
def test_shipped_conversions_cover_the_issue():
    pairs = {(c.source, c.target) for c in SHIPPED_CONVERSIONS}
    required = {("polygon", "mesh"), ("mesh", "polygon"), ("line", "mesh"), ("polyline", "mesh"), ("blob", "mesh")}
    required |= {(t, "mesh") for t in ("cube", "sphere", "cylinder", "cone", "torus", "grid")}
    assert required <= pairs
    assert all(isinstance(c, Conversion) and c.cost > 0 for c in SHIPPED_CONVERSIONS)
    assert len(pairs) == len(SHIPPED_CONVERSIONS)


def test_shipped_conversions_register():
    reg = Registry()
    for c in SHIPPED_CONVERSIONS:
        reg.register(c)
    assert reg.conversions == SHIPPED_CONVERSIONS


@pytest.mark.parametrize("name, args", [("cube", (1.0,)), ("sphere", (1.0,)), ("cylinder", (1.0, 2.0)),
                                        ("cone", (1.0, 2.0)), ("torus", (1.0, 0.25))])
def test_solids_cast_to_closed_welded_meshes(name, args):
    g = build(name, *args)
    out = conversion(name, "mesh").convert([(g, I4)], SETTINGS)
    assert isinstance(out, Geometry)
    assert_welded_mesh(out)
    m = as_trimesh(out)
    assert m.is_watertight and m.is_winding_consistent and m.volume > 0
    assert len(out.vertices) == len(g.vertices)


def test_grid_of_triangles_becomes_the_hill_mesh():
    # the thesis's hill: a 40 x 40 grid of triangles, each its own polygon, placed by matrices
    tri_a = Geometry(np.array([(0, 0, 0), (0, 0, 1), (1, 0, 1)], float), faces=((0, 1, 2),))
    tri_b = Geometry(np.array([(0, 0, 0), (1, 0, 1), (1, 0, 0)], float), faces=((0, 1, 2),))
    pieces = [(t, translate(i, 0, k)) for i in range(40) for k in range(40) for t in (tri_a, tri_b)]
    out = conversion("polygon", "mesh").convert(pieces, SETTINGS)
    assert len(out.vertices) == 41 * 41 and len(out.triangles) == 3200
    assert_welded_mesh(out)
    assert np.allclose(as_trimesh(out).face_normals, (0, 1, 0))


def test_grid_primitive_casts_to_a_mesh():
    out = conversion("grid", "mesh").convert([(build("grid", 4.0, 3.0, 1.0), I4)], SETTINGS)
    assert len(out.vertices) == 20 and len(out.triangles) == 24
    assert_welded_mesh(out)


def test_surfaces_to_mesh_places_pieces_and_welds_between_them():
    cube = build("cube", 1.0)
    out = surfaces_to_mesh([(cube, I4), (cube, translate(1.0))], SETTINGS)
    assert len(out.vertices) == 12  # the shared face's 4 corners welded
    assert out.vertices[:, 0].max() == pytest.approx(1.5)
    assert surfaces_to_mesh([], SETTINGS).vertices.shape == (0, 3)
    assert surfaces_to_mesh([], SETTINGS).triangles.shape == (0, 3)


def test_mesh_to_polygons_one_per_face_placed():
    mesh = surfaces_to_mesh([(build("cube", 1.0), I4)], SETTINGS)
    polys = mesh_to_polygon([(mesh, translate(2.0))], SETTINGS)
    assert isinstance(polys, list) and len(polys) == 6  # the cube's six squares
    assert all(len(p.faces) == 1 and len(p.vertices) == 4 for p in polys)
    assert np.allclose(np.mean([p.vertices.mean(axis=0) for p in polys], axis=0), (2.0, 0, 0))
    # a mirroring matrix keeps each polygon's front outside
    mirrored = mesh_to_polygon([(mesh, np.diag([-1.0, 1.0, 1.0, 1.0]))], SETTINGS)
    rebuilt = surfaces_to_mesh([(p, I4) for p in mirrored], SETTINGS)
    assert as_trimesh(rebuilt).volume == pytest.approx(1.0)


def test_lines_cast_to_tubes():
    line = build("line", (0.0, 0.0, 0.0), (1.0, 0.0, 0.0))
    poly = build("polyline", (0.0, 0.0, 0.0), (1.0, 0.0, 0.0), (1.0, 1.0, 0.0))
    for name, g in (("line", line), ("polyline", poly)):
        out = conversion(name, "mesh").convert([(g, I4)], SETTINGS)
        assert_welded_mesh(out)
        m = as_trimesh(out)
        assert m.is_watertight and m.volume > 0
    # radius and segments from the settings when given; 24 // 3 = 8 around by default
    out = lines_to_mesh([(line, I4)], SETTINGS)
    assert len(out.vertices) == 2 * 8 + 2
    assert np.abs(out.vertices[:, 1:]).max() == pytest.approx(0.05)
    wide = lines_to_mesh([(line, translate(z=3))], SimpleNamespace(resolution=24, tube_radius=0.5, tube_segments=5))
    assert len(wide.vertices) == 12
    assert np.hypot(wide.vertices[:10, 1], wide.vertices[:10, 2] - 3).tolist() == pytest.approx([0.5] * 10)
    with pytest.raises(CharliError):
        lines_to_mesh([(line, I4)], SimpleNamespace(resolution=24, tube_radius=0.0))


def test_blobs_of_a_model_blend_when_cast_together():
    blob = build("blob", (0.0, 0.0, 0.0), 1.0, 1.0)
    pieces = [(blob, translate(0.0)), (blob, translate(1.1))]
    out = conversion("blob", "mesh").convert(pieces, SETTINGS)
    assert_welded_mesh(out)
    m = as_trimesh(out)
    assert m.is_watertight and m.is_winding_consistent
    assert len(m.split(only_watertight=False)) == 1
    same = polygonise_blobs([[0, 0, 0], [1.1, 0, 0]], [1.0, 1.0], [1.0, 1.0])
    assert np.array_equal(out.vertices, same.vertices)
    assert not blob.polygonised  # casting read the blob, never polygonised it alone


def test_blob_matrices_move_centres_and_scale_radii():
    blob = build("blob", (1.0, 0.0, 0.0), 1.0, 2.0)
    centres, radii, strengths = blob_data([(blob, translate(0, 5, 0) @ scale(2.0))])
    assert centres.tolist() == [[2.0, 5.0, 0.0]] and radii.tolist() == [pytest.approx(2.0)]
    assert strengths.tolist() == [2.0]
    out = blobs_to_mesh([(blob, scale(2.0))], SETTINGS)
    assert as_trimesh(out).volume == pytest.approx(4 / 3 * math.pi * iso_radius(2.0, 2.0) ** 3, rel=0.01)
    with pytest.raises(CharliError):
        blobs_to_mesh([(build("cube", 1.0), I4)], SETTINGS)
    assert blobs_to_mesh([], SETTINGS).vertices.shape == (0, 3)


def test_blob_cast_reads_blob_settings():
    blob = build("blob")
    coarse = blobs_to_mesh([(blob, I4)], SimpleNamespace(resolution=24, blob_resolution=16))
    fine = blobs_to_mesh([(blob, I4)], SETTINGS)
    assert coarse.face_count < fine.face_count


# -- chains ---------------------------------------------------------------------------------
def steps(chain) -> list[tuple[str, str]]:
    return [(c.source, c.target) for c in chain]


def test_chains_through_the_shipped_conversions():
    conv = SHIPPED_CONVERSIONS
    assert steps(find_chain(conv, "cube", {"mesh"})) == [("cube", "mesh")]
    assert steps(find_chain(conv, "cube", {"polygon"})) == [("cube", "mesh"), ("mesh", "polygon")]
    assert steps(find_chain(conv, "polyline", {"polygon"})) == [("polyline", "mesh"), ("mesh", "polygon")]
    assert steps(find_chain(conv, "blob", {"polygon", "line"})) == [("blob", "mesh"), ("mesh", "polygon")]
    assert find_chain(conv, "polygon", {"polygon", "mesh"}) == []
    assert steps(find_chain(conv, "mesh", {"polygon"})) == [("mesh", "polygon")]
    assert find_chain(conv, "polygon", {"line"}) is None
    assert find_chain(conv, "camera", {"mesh"}) is None
    assert find_chain(conv, "cube", set()) is None


def test_chain_applies_end_to_end():
    cube = build("cube", 1.0)
    polys = apply_chain(find_chain(SHIPPED_CONVERSIONS, "cube", {"polygon"}), [(cube, translate(3.0))], SETTINGS)
    assert len(polys) == 6 and all(isinstance(p, Geometry) for p in polys)
    back = apply_chain(find_chain(SHIPPED_CONVERSIONS, "polygon", {"mesh"}), [(p, I4) for p in polys], SETTINGS)
    assert len(back) == 1 and len(back[0].vertices) == 8
    assert as_trimesh(back[0]).volume == pytest.approx(1.0)
    assert apply_chain([], [(cube, I4)], SETTINGS) == [cube]


def fake(source, target, cost=1.0):
    return Conversion(source, target, lambda pieces, settings: pieces, cost)


def test_cheapest_chain_is_not_the_shortest():
    conv = [fake("a", "d", 10.0), fake("a", "b", 1.0), fake("b", "c", 1.0), fake("c", "d", 1.0)]
    assert steps(find_chain(conv, "a", {"d"})) == [("a", "b"), ("b", "c"), ("c", "d")]
    conv.append(fake("b", "d", 0.5))
    assert steps(find_chain(conv, "a", {"d"})) == [("a", "b"), ("b", "d")]


def test_chain_ties_prefer_fewer_steps_then_registration_order():
    conv = [fake("a", "b", 1.0), fake("b", "c", 1.0), fake("a", "c", 2.0), fake("a", "x", 1.0),
            fake("x", "c", 1.0)]
    assert steps(find_chain(conv, "a", {"c"})) == [("a", "c")]
    conv = [fake("a", "x", 1.0), fake("x", "c", 1.0), fake("a", "b", 1.0), fake("b", "c", 1.0)]
    assert steps(find_chain(conv, "a", {"c"})) == [("a", "x"), ("x", "c")]


def test_chain_with_cycles_and_bad_costs():
    conv = [fake("a", "b"), fake("b", "a"), fake("b", "c")]
    assert steps(find_chain(conv, "a", {"c"})) == [("a", "b"), ("b", "c")]
    assert find_chain(conv, "c", {"a"}) is None
    with pytest.raises(ValueError):
        find_chain([fake("a", "b", -1.0)], "a", {"b"})


TYPES = "abcdef"


@settings(max_examples=200, deadline=None)
@given(st.lists(st.tuples(st.sampled_from(TYPES), st.sampled_from(TYPES), st.integers(0, 5)), max_size=15),
       st.sampled_from(TYPES), st.sets(st.sampled_from(TYPES), max_size=3))
def test_chain_is_valid_and_cheapest(edges, source, targets):
    conv = [fake(s, t, float(c)) for s, t, c in edges]
    chain = find_chain(conv, source, targets)
    # brute force: cheapest cost to reach each type (Bellman-Ford)
    best = {source: 0.0}
    for _ in TYPES:
        for c in conv:
            if c.source in best and best[c.source] + c.cost < best.get(c.target, math.inf):
                best[c.target] = best[c.source] + c.cost
    reachable = [best[t] for t in targets if t in best]
    if not reachable:
        assert chain is None
        return
    assert chain is not None
    assert sum(c.cost for c in chain) == min(reachable)
    here = source
    for c in chain:
        assert c in conv and c.source == here
        here = c.target
    assert here in targets
    assert all(c.target not in targets for c in chain[:-1])
    assert len({c.source for c in chain}) == len(chain)  # no type visited twice
