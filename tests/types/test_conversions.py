"""The conversions behind casts: weld, polygons and surfaces to meshes, meshes to polygons, tubes."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from charli.types.base import Geometry
from charli.types.conversions import (
    lines_to_tube, mesh_to_polygons, polygons_to_mesh, surface_to_mesh, weld,
)
from charli.types.operations import face_normals, unique_edges
from charli.types.polygons import next_corners

# the unit cube as 6 quads over 8 corners (corner i has x, y, z = bits 0, 1, 2 of i)
CORNERS = ((np.arange(8)[:, None] >> np.arange(3)) & 1) - 0.5
QUADS = ((5, 1, 3, 7), (0, 4, 6, 2), (6, 7, 3, 2), (0, 1, 5, 4), (4, 5, 7, 6), (1, 0, 2, 3))


def cube() -> Geometry:
    return Geometry(CORNERS.astype(float), faces=QUADS)


def cube_soup() -> tuple[np.ndarray, np.ndarray]:
    """24 vertices (each face its own four) and 12 triangles."""
    vertices = np.concatenate([CORNERS[list(q)] for q in QUADS]).astype(float)
    faces = np.array([(4 * k, 4 * k + 1, 4 * k + 2) for k in range(6)]
                     + [(4 * k, 4 * k + 2, 4 * k + 3) for k in range(6)])
    return vertices, faces


def volume(vertices: np.ndarray, faces: np.ndarray) -> float:
    v, f = np.asarray(vertices), np.asarray(faces)
    return float(np.einsum("ij,ij->i", v[f[:, 0]], np.cross(v[f[:, 1]], v[f[:, 2]])).sum() / 6.0)


def watertight(g: Geometry) -> bool:
    """Every edge used by two faces, each direction of it once (so the faces agree on a front)."""
    offsets, indices = g.face_offsets, g.face_indices
    _, _, counts = unique_edges(offsets, indices, len(g.vertices))
    directed = np.stack([indices, indices[next_corners(offsets)]], axis=1)
    return bool(np.all(counts == 2)) and len(np.unique(directed, axis=0)) == len(directed)


# -- weld -----------------------------------------------------------------------------------
def test_weld_cube_soup_to_8_vertices():
    vertices, faces = cube_soup()
    assert vertices.shape == (24, 3)
    welded_v, welded_f = weld(vertices, faces)
    assert welded_v.shape == (8, 3) and welded_f.shape == (12, 3)
    assert {tuple(p) for p in welded_v.tolist()} == {tuple(p) for p in CORNERS.tolist()}
    assert np.array_equal(welded_v[welded_f], vertices[faces])  # every face keeps its corners
    assert volume(welded_v, welded_f) == pytest.approx(1.0)


def test_weld_semantics():
    vertices = np.array([(0, 0, 0), (1, 0, 0), (1e-10, 0, 0), (1 + 1e-7, 0, 0), (0, 1, 0), (1, 0, -1e-12)])
    faces = np.array([[0, 1, 4], [2, 3, 4], [0, 2, 4], [1, 5, 4]])
    v, f = weld(vertices, faces)
    # 0 and 2 merge (1e-10 apart), 1 and 5 merge; 3 is 1e-7 from 1: kept apart at 1e-9
    assert v.tolist() == [[0, 0, 0], [1, 0, 0], [1 + 1e-7, 0, 0], [0, 1, 0]]  # first-occurrence order
    assert f.tolist() == [[0, 1, 3], [0, 2, 3]]  # faces that collapsed are dropped
    v, f = weld(vertices, faces, tolerance=1e-6)
    assert len(v) == 3 and f.tolist() == [[0, 1, 2], [0, 1, 2]]  # a duplicate face is kept
    v, f = weld(vertices, faces, tolerance=0.0)  # exact equality only
    assert len(v) == 6 and len(f) == 4


def test_weld_keeps_collinear_faces_and_unused_vertices_unless_asked():
    vertices = np.array([(0, 0, 0), (1, 0, 0), (2, 0, 0), (9, 9, 9)], float)
    faces = np.array([[0, 1, 2]])
    v, f = weld(vertices, faces)
    assert len(v) == 4 and f.tolist() == [[0, 1, 2]]
    v, f = weld(vertices, faces, drop_unused=True)
    assert len(v) == 3


def test_weld_empty():
    v, f = weld(np.zeros((0, 3)), np.zeros((0, 3), dtype=int))
    assert v.shape == (0, 3) and f.shape == (0, 3)


soups = st.integers(1, 30).flatmap(lambda n: st.tuples(
    st.lists(st.tuples(*[st.integers(-2, 2).map(float)] * 3), min_size=n, max_size=n),
    st.lists(st.tuples(*[st.integers(0, n - 1)] * 3), max_size=40),
    st.lists(st.floats(-3e-10, 3e-10), min_size=3 * n, max_size=3 * n),
))


@given(soups)
def test_weld_is_idempotent(soup):
    points, faces, noise = soup
    vertices = np.array(points) + np.array(noise).reshape(-1, 3)
    faces = np.array(faces, dtype=np.int64).reshape(-1, 3)
    once = weld(vertices, faces)
    twice = weld(*once)
    assert np.array_equal(once[0], twice[0]) and np.array_equal(once[1], twice[1])
    # no two remaining vertices share a cell of the grid
    assert len(np.unique(np.round(once[0] / 1e-9), axis=0)) == len(once[0])


@given(soups)
def test_weld_moves_no_corner_further_than_the_tolerance(soup):
    points, faces, noise = soup
    vertices = np.array(points) + np.array(noise).reshape(-1, 3)
    faces = np.array(faces, dtype=np.int64).reshape(-1, 3)
    v, f = weld(vertices, faces)
    keep = (faces[:, 0] != faces[:, 1]) & (faces[:, 1] != faces[:, 2]) & (faces[:, 2] != faces[:, 0])
    merged = np.round(vertices / 1e-9)
    rows = merged[faces]
    survives = keep & ~((rows[:, 0] == rows[:, 1]).all(1) | (rows[:, 1] == rows[:, 2]).all(1)
                        | (rows[:, 2] == rows[:, 0]).all(1))
    assert len(f) == int(survives.sum())
    assert np.all(np.abs(v[f] - vertices[faces[survives]]) < 1e-9 * math.sqrt(3))


# -- polygons and surfaces to meshes --------------------------------------------------------
def test_polygons_to_mesh_transforms_and_welds():
    square = Geometry(np.array([(0, 0, 0), (1, 0, 0), (1, 1, 0), (0, 1, 0)], float), faces=((0, 1, 2, 3),))
    right = np.eye(4)
    right[0, 3] = 1.0
    line = Geometry(np.array([(0, 0, 0), (5, 5, 5)], float), lines=((0, 1),))
    mesh = polygons_to_mesh([(square, np.eye(4)), (square, right), (line, np.eye(4))])
    assert len(mesh.vertices) == 6 and mesh.faces == ((0, 1, 2, 3), (1, 4, 5, 2))  # two quads, an edge shared
    assert mesh.vertices[:, 0].max() == 2.0
    assert not mesh.vertices.flags.writeable
    assert mesh.triangles.tolist() == [[0, 1, 2], [0, 2, 3], [1, 4, 5], [1, 5, 2]]  # for the renderers


def test_polygons_to_mesh_keeps_the_front_of_a_mirrored_polygon():
    tri = Geometry(np.array([(0, 0, 0), (0, 0, 1), (1, 0, 0)], float), faces=((0, 1, 2),))  # faces +Y
    mirror = np.diag([-1.0, 1.0, 1.0, 1.0])
    mesh = polygons_to_mesh([(tri, mirror)])
    n = face_normals(mesh.vertices, mesh.face_offsets, mesh.face_indices)
    assert n[0, 1] > 0


def test_polygons_to_mesh_of_nothing():
    mesh = polygons_to_mesh([])
    assert mesh.vertices.shape == (0, 3) and mesh.faces == ()


def test_surface_to_mesh_of_a_cube():
    mesh = surface_to_mesh(cube())
    assert len(mesh.vertices) == 8 and mesh.faces == QUADS  # the squares kept
    assert watertight(mesh)
    assert volume(mesh.vertices, mesh.triangles) == pytest.approx(1.0)  # outward


def test_welding_drops_collapsed_corners_and_faces():
    # a quad whose last two corners coincide becomes a triangle; a sliver with two corners goes
    v = np.array([(0, 0, 0), (1, 0, 0), (1, 1, 0), (1, 1, 1e-12), (5, 5, 5), (5, 5, 5 + 1e-12)], float)
    mesh = surface_to_mesh(Geometry(v, faces=((0, 1, 2, 3), (4, 5, 4))))
    assert mesh.faces == ((0, 1, 2),) and len(mesh.vertices) == 3


def test_surface_to_mesh_welds_a_soup():
    vertices, faces = cube_soup()
    mesh = surface_to_mesh(Geometry(vertices, faces=tuple(map(tuple, faces.tolist()))))
    assert len(mesh.vertices) == 8 and watertight(mesh)


def test_mesh_to_polygons_and_back():
    polygons = mesh_to_polygons(cube())
    assert len(polygons) == 6
    for poly, quad in zip(polygons, QUADS):
        assert poly.faces == ((0, 1, 2, 3),)
        assert np.array_equal(poly.vertices, CORNERS[list(quad)])
    again = polygons_to_mesh([(p, np.eye(4)) for p in polygons])
    assert len(again.vertices) == 8 and len(again.faces) == 6 and watertight(again)
    assert all(len(f) == 4 for f in again.faces)


# -- tubes ----------------------------------------------------------------------------------
def test_tube_around_a_line():
    line = Geometry(np.array([(-1, 0, 0), (1, 0, 0)], float), lines=((0, 1),))
    tube = lines_to_tube(line, radius=0.1, segments=8)
    assert len(tube.vertices) == 2 * 8 + 2 and len(tube.faces) == 2 * 8 + 2 * 8
    ring = tube.vertices[:16]
    assert np.allclose(np.linalg.norm(ring[:, 1:], axis=1), 0.1)
    assert set(np.round(ring[:, 0], 12)) == {-1.0, 1.0}
    assert watertight(tube)
    octagon = 0.5 * 8 * 0.1 ** 2 * math.sin(2 * math.pi / 8)
    assert volume(tube.vertices, tube.triangles) == pytest.approx(octagon * 2.0)


def test_tube_around_a_bent_polyline_is_closed_and_outward():
    points = np.array([(0, 0, 0), (1, 0, 0), (1, 1, 0), (1, 1, 1), (2, 1, 1)], float)
    tube = lines_to_tube(Geometry(points, lines=((0, 1, 2, 3, 4),)), radius=0.05, segments=12)
    assert len(tube.vertices) == 5 * 12 + 2
    assert watertight(tube)
    assert np.all(np.isfinite(tube.vertices))
    # four straight unit pieces of a 12-gon tube; the mitres add and remove equal wedges
    area = 0.5 * 12 * 0.05 ** 2 * math.sin(2 * math.pi / 12)
    assert volume(tube.vertices, tube.triangles) == pytest.approx(4 * area, rel=1e-6)


def test_tube_around_a_closed_polyline_is_a_ring():
    square = np.array([(0, 0, 0), (1, 0, 0), (1, 0, 1), (0, 0, 1), (0, 0, 0)], float)
    tube = lines_to_tube(Geometry(square, lines=((0, 1, 2, 3, 4),)), radius=0.1, segments=6)
    assert len(tube.vertices) == 4 * 6 and len(tube.faces) == 2 * 4 * 6  # no caps
    assert watertight(tube)
    v, e, f = len(tube.vertices), 3 * len(tube.faces) // 2, len(tube.faces)
    assert v - e + f == 0  # a torus
    assert volume(tube.vertices, tube.triangles) > 0


def test_tube_skips_collapsed_lines_and_checks_its_arguments():
    g = Geometry(np.array([(0, 0, 0), (0, 0, 0), (1, 1, 1)], float), lines=((0, 1), (0, 1, 2)))
    tube = lines_to_tube(g, segments=4)
    assert len(tube.vertices) == 2 * 4 + 2
    assert lines_to_tube(Geometry(np.zeros((0, 3)))).vertices.shape == (0, 3)
    with pytest.raises(ValueError):
        lines_to_tube(g, radius=0.0)
    with pytest.raises(ValueError):
        lines_to_tube(g, segments=2)
