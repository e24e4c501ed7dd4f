"""Marching cubes on a lattice: the cube table, closed and oriented surfaces, updates equal to builds."""

from __future__ import annotations

import numpy as np
import pytest
import trimesh
from hypothesis import given, settings
from hypothesis import strategies as st
from hypothesis.extra import numpy as hnp

from charli.types.polygonise import CASES, CORNERS, COUNTS, EDGES, T_MIN, LatticeSurface, march


def as_trimesh(g) -> trimesh.Trimesh:
    return trimesh.Trimesh(np.asarray(g.vertices), np.asarray(g.triangles), process=False)


def assert_closed_and_oriented(g) -> None:
    """Every edge of the mesh is in exactly two triangles, once each way (a closed, oriented surface)."""
    f = np.asarray(g.triangles)
    directed = np.concatenate([f[:, [0, 1]], f[:, [1, 2]], f[:, [2, 0]]])
    assert len(np.unique(directed, axis=0)) == len(directed), "a directed edge twice: orientation flips"
    forward = {tuple(e) for e in directed.tolist()}
    assert all((b, a) in forward for a, b in forward), "an edge with one triangle: a hole"
    assert np.all((f[:, 0] != f[:, 1]) & (f[:, 1] != f[:, 2]) & (f[:, 2] != f[:, 0]))
    assert np.array_equal(np.unique(f), np.arange(len(g.vertices))), "unused vertices"
    # a 2-manifold: around each vertex its triangles make one fan (their far edges one cycle)
    after: dict = {}
    for a, b, c in f.tolist():
        after.setdefault(a, {})[b] = c
        after.setdefault(b, {})[c] = a
        after.setdefault(c, {})[a] = b
    for ring in after.values():
        start = x = next(iter(ring))
        for n in range(1, len(ring) + 1):
            x = ring[x]
            if x == start:
                break
        assert n == len(ring), "triangles meet at a vertex without sharing edges"


def padded(inner: np.ndarray, below=-1.0) -> np.ndarray:
    """The values with a layer below the level all around, so the surface closes inside the box."""
    return np.pad(inner, 1, constant_values=below)


# -- the table ------------------------------------------------------------------------------
def test_the_table_has_triangles_only_where_the_surface_crosses():
    assert CASES.shape[0] == 256 and COUNTS[0] == COUNTS[255] == 0
    assert not CASES.flags.writeable and not COUNTS.flags.writeable
    for case in range(256):
        inside = [bool(case >> c & 1) for c in range(8)]
        crossing = {e for e, (a, b) in enumerate(EDGES) if inside[a] != inside[b]}
        used = set(CASES[case, :COUNTS[case]].reshape(-1).tolist())
        assert used == crossing
        assert (CASES[case, COUNTS[case]:] == -1).all()


def test_a_lone_corner_makes_one_triangle_facing_away_from_it():
    for corner in range(8):
        (tri,) = CASES[1 << corner, :COUNTS[1 << corner]]
        mid = (CORNERS[EDGES[tri, 0]] + CORNERS[EDGES[tri, 1]]) / 2.0
        normal = np.cross(mid[1] - mid[0], mid[2] - mid[0])
        assert np.dot(normal, mid.mean(axis=0) - CORNERS[corner]) > 0


# -- surfaces -------------------------------------------------------------------------------
@settings(max_examples=60, deadline=None)
@given(hnp.arrays(np.int64, hnp.array_shapes(min_dims=3, max_dims=3, min_side=1, max_side=6),
                  elements=st.integers(-3, 3)))
def test_any_field_marches_to_a_closed_oriented_surface(inner):
    # small integers around a level of 0: many samples exactly on the level, every ambiguous case
    values = padded(inner, below=-1)
    s = LatticeSurface(0.5, 0)
    s.build(values, (-1, -1, -1))
    g = s.geometry()
    if (inner > 0).any():
        assert len(g.triangles) > 0
        assert_closed_and_oriented(g)
        m = as_trimesh(g)
        assert m.is_watertight and m.is_winding_consistent and m.volume > 0
    else:
        assert g.vertices.shape == (0, 3) and g.triangles.shape == (0, 3)


def test_vertices_lie_on_lattice_edges_where_the_field_crosses():
    values = padded(np.array([[[3.0, -1.0]]]))     # one point inside, level 0
    values[1, 1, 2] = -1.0
    s = LatticeSurface(2.0, 0.0)
    s.build(values, (10, 0, 0))
    v = s.geometry().vertices
    assert len(v) == 6 and len(s.geometry().triangles) == 8  # an octahedron around the inside point
    centre = np.array([11.0, 1.0, 1.0]) * 2.0
    # on the edges towards the six neighbours, 3/4 of the way from +3 to −1 on an edge of length 2
    assert np.allclose(np.sort(np.linalg.norm(v - centre, axis=1)), 1.5)


def test_a_sample_on_the_level_puts_no_vertex_on_the_lattice_point():
    values = padded(np.array([[[1.0, 0.0, 1.0]]]))  # the middle sample is exactly the level
    s = LatticeSurface(1.0, 0.0)
    s.build(values, (0, 0, 0))
    g = s.geometry()
    points = np.array([[x, y, z] for x in range(5) for y in range(3) for z in range(3)], dtype=float)
    nearest = np.min(np.linalg.norm(g.vertices[:, None, :] - points[None, :, :], axis=2), axis=1)
    assert nearest.min() >= T_MIN - 1e-12
    assert len(np.unique(g.vertices, axis=0)) == len(g.vertices)
    assert as_trimesh(g).is_watertight


def test_the_geometry_is_read_only_and_shared_until_a_change():
    values = padded(np.ones((2, 2, 2)))
    s = LatticeSurface(1.0, 0.5)
    s.build(values, (0, 0, 0))
    g = s.geometry()
    assert s.geometry() is g and not g.vertices.flags.writeable and not g.triangles.flags.writeable


# -- updates --------------------------------------------------------------------------------
class Field:
    """A field held in an array over points lo.., below the level (−1) everywhere else."""

    def __init__(self, values: np.ndarray, lo) -> None:
        self.values, self.lo = values, np.asarray(lo)

    def __call__(self, lo, hi) -> np.ndarray:
        out = np.full(tuple(np.asarray(hi) - lo + 1), -1.0)
        top = self.lo + self.values.shape - 1
        f, l = np.maximum(lo, self.lo), np.minimum(hi, top)
        if (l >= f).all():
            a, z, c, d = f - lo, l - lo + 1, f - self.lo, l - self.lo + 1
            out[a[0]:z[0], a[1]:z[1], a[2]:z[2]] = self.values[c[0]:d[0], c[1]:d[1], c[2]:d[2]]
        return out


box = st.tuples(*[st.integers(0, 9)] * 3).flatmap(
    lambda a: st.tuples(st.just(np.array(a)), st.tuples(*[st.integers(x, min(x + 4, 9)) for x in a]).map(np.array)))


@settings(max_examples=40, deadline=None)
@given(st.integers(0, 2 ** 31), st.lists(box, min_size=1, max_size=5))
def test_updating_box_by_box_gives_the_mesh_built_from_nothing(seed, boxes):
    rng = np.random.default_rng(seed)
    values = np.round(rng.uniform(-1, 1, (10, 10, 10)), 1)  # decimals: samples on the level too
    values[[0, -1]] = values[:, [0, -1]] = values[:, :, [0, -1]] = -1.0
    lo = np.array([-3, 5, 100])
    field = Field(values, lo)
    s = LatticeSurface(0.25, 0.3)
    s.build(values, lo)
    for a, b in boxes:
        b = np.minimum(b, 8)
        a = np.maximum(np.minimum(a, b), 1)
        region = values[a[0]:b[0] + 1, a[1]:b[1] + 1, a[2]:b[2] + 1]
        region[...] = np.round(rng.uniform(-1, 1, region.shape), 1)
        assert s.update(field, a + lo, b + lo)
        fresh = LatticeSurface(0.25, 0.3)
        fresh.build(values, lo)
        assert np.array_equal(s.geometry().vertices, fresh.geometry().vertices)
        assert np.array_equal(s.geometry().triangles, fresh.geometry().triangles)
        assert s.marched == np.prod(b - a + 2)
        if len(fresh.geometry().triangles):
            assert_closed_and_oriented(s.geometry())


def test_an_update_beyond_the_span_of_keys_is_refused():
    values = padded(np.ones((2, 2, 2)))
    s = LatticeSurface(1.0, 0.5)
    s.build(values, (0, 0, 0))
    g = s.geometry()
    far = np.array([1 << 21, 0, 0])
    assert not s.update(lambda lo, hi: np.zeros(tuple(hi - lo + 1)), far, far + 1)
    assert s.geometry() is g


def test_march_reports_every_crossing_edge_once():
    values = padded(np.array([[[1.0, 1.0], [1.0, -1.0]]]))
    m = march(values, 0.0, (0, 0, 0), 1.0)
    assert np.all(np.diff(m.crossing) > 0)
    assert np.all(np.diff(np.ravel_multi_index(m.cubes.T, np.array(values.shape) - 1)) >= 0)
    assert np.array_equal(np.ravel_multi_index(np.column_stack([m.points, m.axes]).T, values.shape + (3,)),
                          m.crossing)
    assert set(np.unique(m.edges).tolist()) == set(m.crossing.tolist())
    assert m.positions.shape == (len(m.crossing), 3)


@pytest.mark.parametrize("level", [0.0, 0.5])
def test_all_inside_the_box_is_closed_by_its_border(level):
    s = LatticeSurface(1.0, level)
    s.build(padded(np.ones((3, 4, 5))), (0, 0, 0))
    m = as_trimesh(s.geometry())
    assert m.is_watertight and m.is_winding_consistent and m.volume > 0
