"""Model-consuming primitives: metamorphosis (morph) and lathe."""

from __future__ import annotations

import math

import numpy as np
import pytest
import trimesh
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy.spatial import cKDTree

from charli.errors import CharliError
from charli.types import consumers
from charli.types.base import BuildSettings, Geometry
from charli.types.consumers import (
    Lathe, Morph, lathe, merge_surfaces, morph, radial_samples, sphere_directions, surface_centroid,
)
from charli.types.primitives import Cube, Grid, Sphere, Torus
from charli.types.softobjects import polygonise_blobs


def mesh(g: Geometry) -> Geometry:
    return Geometry.from_triangles(np.asarray(g.vertices), g.triangles)


def cube(size: float = 1.0) -> Geometry:
    return mesh(Cube().build((size,), BuildSettings()))


def sphere(r: float = 1.0, resolution: int = 32) -> Geometry:
    return mesh(Sphere().build((r,), BuildSettings(resolution=resolution)))


def box(centre, half) -> Geometry:
    g = cube(2.0)
    return Geometry.from_triangles(np.asarray(g.vertices) * np.asarray(half) + np.asarray(centre), g.triangles)


def as_trimesh(g: Geometry) -> trimesh.Trimesh:
    return trimesh.Trimesh(np.asarray(g.vertices), np.asarray(g.triangles), process=False)


def surface_points(g: Geometry, n: int = 40000) -> np.ndarray:
    points, _ = trimesh.sample.sample_surface(as_trimesh(g), n, seed=1)
    return np.concatenate([points, np.asarray(g.vertices)])


def hausdorff(p: Geometry, q: Geometry) -> float:
    """Symmetric Hausdorff distance between dense samples of two surfaces."""
    a, b = surface_points(p), surface_points(q)
    return max(cKDTree(b).query(a)[0].max(), cKDTree(a).query(b)[0].max())


def polyline(*points) -> Geometry:
    v = np.array([(x, y, 0.0) for x, y in points], dtype=float)
    return Geometry(v, lines=(tuple(range(len(points))),))


def closed(g: Geometry) -> bool:
    m = as_trimesh(g)
    return m.is_watertight and m.is_winding_consistent


# -- morph ----------------------------------------------------------------------------------
def test_sphere_of_directions():
    d, f = sphere_directions(2562)
    assert d.shape == (2562, 3) and np.allclose(np.linalg.norm(d, axis=1), 1.0)
    assert closed(Geometry.from_triangles(d, f)) and as_trimesh(Geometry.from_triangles(d, f)).volume > 0
    assert len(sphere_directions(100)[0]) == 162 and len(sphere_directions(12)[0]) == 12
    assert sphere_directions(2562)[0] is d  # shared
    with pytest.raises(CharliError):
        sphere_directions(10 ** 6)


def test_morph_endpoints_are_the_two_shapes():
    a, b = cube(1.0), sphere(0.8)
    start, end = morph(a, b, 0.0), morph(a, b, 1.0)
    # the cube's corners are bevelled at about the spacing of the directions (4 degrees)
    assert hausdorff(start, a) < 0.06
    assert hausdorff(end, b) < 0.04
    assert hausdorff(start, b) > 0.25  # and they are different shapes
    assert hausdorff(morph(a, b, 0.0, samples=10242), a) < hausdorff(start, a)
    # every sample of t = 0 lies on the cube's surface
    assert np.allclose(np.abs(start.vertices).max(axis=1), 0.5)


def test_morph_midway_lies_between():
    a, b = cube(1.0), sphere(1.2)
    start, half, end = morph(a, b, 0.0), morph(a, b, 0.5), morph(a, b, 1.0)
    ra, rh, rb = (np.linalg.norm(g.vertices, axis=1) for g in (start, half, end))
    assert np.allclose(rh, (ra + rb) / 2)
    assert np.all((np.minimum(ra, rb) - 1e-12 <= rh) & (rh <= np.maximum(ra, rb) + 1e-12))
    va, vh, vb = (as_trimesh(g).volume for g in (start, half, end))
    assert va < vh < vb


def test_morph_keeps_one_topology_and_moves_between_places():
    a, b = box((0, 0, 0), (1, 1, 1)), box((4, 2, 0), (0.5, 2, 0.5))
    shapes = [morph(a, b, t) for t in (0.0, 0.25, 0.5, 1.0)]
    assert all(np.array_equal(s.triangles, shapes[0].triangles) for s in shapes)
    assert all(closed(s) and as_trimesh(s).volume > 0 for s in shapes)
    ca = surface_centroid(a.vertices, a.triangles)
    cb = surface_centroid(b.vertices, b.triangles)
    centre_half = morph(a, b, 0.5).vertices.mean(axis=0)
    assert np.allclose(surface_centroid(a.vertices, a.triangles), (0, 0, 0))
    assert np.linalg.norm(centre_half - (ca + cb) / 2) < 0.1


def test_morph_clamps_t_and_rejects_nonfinite():
    a, b = cube(), sphere()
    assert np.array_equal(morph(a, b, -3).vertices, morph(a, b, 0).vertices)
    assert np.array_equal(morph(a, b, 7).vertices, morph(a, b, 1).vertices)
    with pytest.raises(CharliError):
        morph(a, b, math.nan)


def test_morph_of_unlike_topologies_stays_closed():
    ring = mesh(Torus().build((1.0, 0.3), BuildSettings(resolution=32)))
    rng = np.random.default_rng(2)
    blobs = polygonise_blobs(rng.uniform(-1, 1, (8, 3)), np.full(8, 1.2), np.ones(8), resolution=32)
    for t in (0.0, 0.3, 1.0):
        g = morph(ring, blobs, t)
        assert np.isfinite(g.vertices).all() and closed(g)
    # the ring's outer envelope is kept (its hole is filled over)
    radial = np.linalg.norm(morph(ring, blobs, 0.0).vertices[:, [0, 2]], axis=1)
    assert radial.max() == pytest.approx(1.3, abs=0.02)


def test_morph_of_an_empty_shape_shrinks_to_a_point():
    empty = Geometry.from_triangles(np.zeros((0, 3)), np.zeros((0, 3), dtype=np.int64))
    g = morph(empty, cube(), 0.0)
    assert np.allclose(g.vertices, 0.0)
    assert hausdorff(morph(empty, cube(), 1.0), cube()) < 0.06


def test_radial_resampling_is_cached(monkeypatch):
    calls = []
    real = consumers.radial_samples
    monkeypatch.setattr(consumers, "radial_samples", lambda *a, **k: calls.append(1) or real(*a, **k))
    a, b = cube(3.0), sphere(2.0)
    for t in np.linspace(0, 1, 10):
        morph(a, b, t)
    assert len(calls) == 2
    # a model given as placed pieces is remembered by its pieces and matrices
    pieces = [(cube(), np.eye(4)), (cube(), np.diag([1.0, 2.0, 1.0, 1.0]))]
    for t in (0.1, 0.2, 0.3):
        Morph().build_from([list(pieces), b], ("A", "B", t), BuildSettings())
    assert len(calls) == 3
    moved = [pieces[0], (pieces[1][0], np.diag([1.0, 3.0, 1.0, 1.0]))]
    Morph().build_from([moved, b], ("A", "B", 0.3), BuildSettings())
    assert len(calls) == 4


def test_morph_of_a_flat_open_surface_does_not_fail():
    grid = mesh(Grid().build((20.0, 20.0, 0.1), BuildSettings()))
    g = morph(grid, cube(), 0.0)  # seen edge-on from its own centre: a point
    assert np.allclose(g.vertices, 0.0)
    lifted = Geometry.from_triangles(np.asarray(grid.vertices) + (0, 0.5, 0), grid.triangles)
    g = morph(merge_surfaces([lifted, cube(0.1)]), cube(), 0.0)
    assert np.isfinite(g.vertices).all() and closed(g)


def test_radial_samples_of_a_sphere_are_its_radius():
    d, f = sphere_directions(642)
    centre, radii = radial_samples(sphere(2.0, resolution=64), d, f)
    assert np.allclose(centre, 0, atol=1e-9)
    assert np.all((radii <= 2.0 + 1e-9) & (radii > 2.0 * math.cos(math.pi / 32) - 1e-9))


@settings(max_examples=30, deadline=None)
@given(st.tuples(*[st.floats(-3, 3)] * 3), st.tuples(*[st.floats(0.2, 2)] * 3),
       st.tuples(*[st.floats(-3, 3)] * 3), st.tuples(*[st.floats(0.2, 2)] * 3), st.floats(0, 1))
def test_morph_between_any_two_boxes(ca, ha, cb, hb, t):
    a, b = box(ca, ha), box(cb, hb)
    start, mid, end = morph(a, b, 0.0, samples=642), morph(a, b, t, samples=642), morph(a, b, 1.0, samples=642)
    on_box = lambda g, c, h: np.abs(np.abs((g.vertices - c) / h).max(axis=1) - 1.0).max()
    assert on_box(start, np.array(ca), np.array(ha)) < 1e-9
    assert on_box(end, np.array(cb), np.array(hb)) < 1e-9
    assert np.allclose(mid.vertices, (1 - t) * start.vertices + t * end.vertices)
    assert closed(mid)


def test_morph_type_and_build_from():
    m = Morph()
    assert m.name == "morph" and m.role == "surface" and m.consumes_models
    assert [(p.name, p.kind) for p in m.params] == [("a", "model"), ("b", "model"), ("t", "number")]
    assert "morph(model_a, model_b, t)" in m.doc()
    with pytest.raises(CharliError, match="models"):
        m.build((None, None, 0.5), BuildSettings())
    a, b = cube(), sphere()
    g = m.build_from([a, b], ("A", "B", 0.25), BuildSettings())
    assert np.array_equal(g.vertices, morph(a, b, 0.25).vertices)
    # a model given as placed pieces: two unit cubes side by side
    shift = np.eye(4)
    shift[0, 3] = 1.0
    pieces = [(cube(), np.eye(4)), (cube(), shift)]
    g = m.build_from([pieces, b], ("A", "B", 0.0), BuildSettings())
    assert np.allclose(g.vertices.mean(axis=0), (0.5, 0, 0), atol=0.05)
    assert g.vertices[:, 0].max() == pytest.approx(1.5) and g.vertices[:, 0].min() == pytest.approx(-0.5)
    with pytest.raises(CharliError):
        m.build_from([a], ("A", "B", 0.0), BuildSettings())


def test_merge_surfaces_keeps_mirrored_faces_outward():
    mirror = np.diag([-1.0, 1.0, 1.0, 1.0])
    g = merge_surfaces([(cube(), mirror)])
    assert as_trimesh(g).volume == pytest.approx(1.0)


# -- lathe ----------------------------------------------------------------------------------
def radial_normals(g: Geometry) -> np.ndarray:
    m = as_trimesh(g)
    centres = m.triangles_center * (1, 0, 1)
    return (m.face_normals * centres).sum(axis=1) / np.linalg.norm(centres, axis=1)


@pytest.mark.parametrize("segments", [3, 8, 24, 100])
def test_lathe_of_a_vertical_segment_is_a_cylinder_side(segments):
    for profile in (polyline((1, 0), (1, 1)), polyline((1, 1), (1, 0))):
        g = lathe(profile, segments)
        m = as_trimesh(g)
        assert len(g.vertices) == 2 * segments and len(g.triangles) == 2 * segments
        assert m.area == pytest.approx(segments * 2 * math.sin(math.pi / segments))
        assert np.all(radial_normals(g) > 0.5)   # facing away from the axis, either way drawn
        assert not m.is_watertight and m.is_winding_consistent
    assert lathe(polyline((1, 0), (1, 1)), 256).vertices.shape == (512, 3)
    assert as_trimesh(lathe(polyline((1, 0), (1, 1)), 4096)).area == pytest.approx(2 * math.pi, rel=1e-6)


def test_lathe_rings_start_on_x_and_turn_counter_clockwise_from_above():
    g = lathe(polyline((1, 0), (1, 1)), 4)
    assert np.allclose(g.vertices[:4], [(1, 0, 0), (0, 0, -1), (-1, 0, 0), (0, 0, 1)], atol=1e-12)


@pytest.mark.parametrize("points", [[(0, 0), (1, 0), (1, 1), (0, 1)], [(0, 1), (1, 1), (1, 0), (0, 0)]])
def test_lathe_touching_the_axis_makes_a_closed_solid(points):
    segments = 32
    g = lathe(polyline(*points), segments)
    m = as_trimesh(g)
    assert m.is_watertight and m.is_winding_consistent and m.euler_number == 2
    assert m.volume == pytest.approx(segments / 2 * math.sin(2 * math.pi / segments))  # a prism
    assert len(g.vertices) == 2 * segments + 2  # one vertex where the profile meets the axis


def test_lathe_of_a_half_circle_is_a_sphere():
    angles = np.linspace(-math.pi / 2, math.pi / 2, 33)
    g = lathe(polyline(*[(math.cos(a), math.sin(a)) for a in angles]), 64)
    m = as_trimesh(g)
    assert m.is_watertight and m.volume == pytest.approx(4 / 3 * math.pi, rel=0.01)


def test_lathe_of_a_closed_outline_is_a_ring():
    angles = np.linspace(0, 2 * math.pi, 25)[:-1]
    circle = np.array([(2 + 0.5 * math.cos(a), 0.5 * math.sin(a), 0) for a in angles])
    for g in (lathe(Geometry(circle, faces=(tuple(range(24)),)), 48),
              lathe(Geometry(circle, faces=(tuple(range(23, -1, -1)),)), 48),
              lathe(polyline(*[tuple(p[:2]) for p in circle] + [tuple(circle[0, :2])]), 48)):
        m = as_trimesh(g)
        assert m.is_watertight and m.is_winding_consistent and m.euler_number == 0
        assert m.volume == pytest.approx(2 * math.pi ** 2 * 2 * 0.25, rel=0.02)


def test_lathe_joins_lines_that_meet():
    points = [(0, 0), (1, 0), (1.2, 1), (0.5, 2), (0, 2.5)]
    whole = lathe(polyline(*points), 16)
    # the same profile as separate lines, some drawn backwards, in a shuffled order
    pieces = [polyline(points[2], points[1]), polyline(points[3], points[4]), polyline(points[0], points[1]),
              polyline(points[3], points[2])]
    parts = lathe(pieces, 16)
    assert closed(parts) and as_trimesh(parts).volume == pytest.approx(as_trimesh(whole).volume)
    assert len(parts.vertices) == len(whole.vertices)


def test_lathe_open_surfaces_face_outwards():
    vase = lathe(polyline((0, 0), (1, 0.2), (1.2, 1), (0.6, 2), (0.8, 2.5)), 24)
    dome = lathe(polyline((0, 1), (0.7, 0.7), (1, 0)), 24)
    for g in (vase, dome):
        m = as_trimesh(g)
        assert m.is_winding_consistent and not m.is_watertight
    assert (radial_normals(vase) * as_trimesh(vase).area_faces).sum() > 0
    top = as_trimesh(dome).face_normals[np.argmax(as_trimesh(dome).triangles_center[:, 1])]
    assert top[1] > 0.9  # the dome's cap faces up, away from the rest of it
    disc = lathe(polyline((0, 0), (1, 0)), 12)
    assert np.all(as_trimesh(disc).face_normals[:, 1] > 0.99)
    assert len(disc.vertices) == 13


def test_lathe_places_pieces_and_ignores_z():
    shift = np.eye(4)
    shift[:3, 3] = (1.0, 2.0, 5.0)
    g = lathe([(polyline((0, 0), (0, 1)), shift)], 8)  # a segment at x = 1 from y = 2 to 3
    assert np.allclose(np.hypot(g.vertices[:, 0], g.vertices[:, 2]), 1.0)
    assert g.vertices[:, 1].min() == pytest.approx(2) and g.vertices[:, 1].max() == pytest.approx(3)


def test_lathe_segments_on_the_axis_add_nothing():
    g = lathe(polyline((0, -1), (0, 0), (1, 0), (1, 1), (0, 1), (0, 2)), 16)
    assert closed(g) and as_trimesh(g).volume == pytest.approx(8 * math.sin(2 * math.pi / 16))


def test_lathe_errors():
    with pytest.raises(CharliError, match="x >= 0"):
        lathe(polyline((-0.5, 0), (1, 1)), 8)
    for bad in (2, 5000, math.nan):
        with pytest.raises(CharliError):
            lathe(polyline((1, 0), (1, 1)), bad)


def test_lathe_size_is_bounded():
    many = polyline(*[(1.0, y) for y in np.linspace(0, 1, 2000)])
    with pytest.raises(CharliError, match="allowed"):
        lathe(many, 4096)


def test_lathe_of_nothing_is_empty():
    g = lathe(Geometry(np.zeros((1, 3)), lines=((0, 0),)), 8)
    assert g.vertices.shape == (0, 3) and g.face_count == 0


@settings(max_examples=40, deadline=None)
@given(st.lists(st.tuples(st.floats(0.1, 3.0), st.floats(0.05, 1.0)), min_size=1, max_size=12),
       st.integers(3, 40), st.booleans())
def test_lathe_of_any_axis_to_axis_profile_is_a_closed_solid(steps, segments, backwards):
    y = np.cumsum([0.0] + [dy for _, dy in steps] + [0.5])
    points = [(0.0, y[0])] + [(x, yy) for (x, _), yy in zip(steps, y[1:-1])] + [(0.0, y[-1])]
    if backwards:
        points = points[::-1]
    g = lathe(polyline(*points), segments)
    m = as_trimesh(g)
    assert m.is_watertight and m.is_winding_consistent and m.euler_number == 2
    assert m.volume > 0
    assert len(g.vertices) == len(steps) * segments + 2


def test_lathe_type_and_build_from():
    lt = Lathe()
    assert lt.name == "lathe" and lt.role == "surface" and lt.consumes_models
    assert [(p.name, p.kind, p.default) for p in lt.params] == [("profile", "model", lt.params[0].default),
                                                               ("segments", "number", 24.0)]
    with pytest.raises(CharliError, match="models"):
        lt.build((None, 24.0), BuildSettings())
    profile = polyline((0, 0), (1, 0), (1, 1), (0, 1))
    g = lt.build_from([profile], ("P", 12.0), BuildSettings())
    assert np.array_equal(g.vertices, lathe(profile, 12).vertices)
    g = lt.build_from([[(profile, np.eye(4))]], ("P", 12.0), BuildSettings())
    assert closed(g)
