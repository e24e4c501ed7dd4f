"""Soft objects: the Wyvills' field, marching-cubes polygonisation, the blob primitive."""

from __future__ import annotations

import math
from types import SimpleNamespace

import numpy as np
import pytest
import trimesh
from hypothesis import given, settings
from hypothesis import strategies as st

from charli.errors import CharliError
from charli.types.base import BuildSettings
from charli.types.softobjects import (
    A, B, C, MAX_RESOLUTION, Blob, BlobGeometry, blob_settings, iso_radius, polygonise_blobs,
    sample_grid, wyvill_field,
)

ORIGIN = np.zeros((1, 3))


def closed_form(r: np.ndarray, radius: float, strength: float) -> np.ndarray:
    """The field as the Wyvills wrote it: a(r/R)^6 + b(r/R)^4 + c(r/R)^2 + 1 inside R."""
    u = np.asarray(r, dtype=np.float64) / radius
    return np.where(u < 1.0, strength * (A * u ** 6 + B * u ** 4 + C * u ** 2 + 1.0), 0.0)


def as_trimesh(g, process: bool = False) -> trimesh.Trimesh:
    return trimesh.Trimesh(np.asarray(g.vertices), np.asarray(g.triangles), process=process)


def assert_welded(g) -> None:
    v, f = np.asarray(g.vertices), np.asarray(g.triangles)
    assert len(np.unique(v, axis=0)) == len(v), "two vertices at one position"
    assert np.all((f[:, 0] != f[:, 1]) & (f[:, 1] != f[:, 2]) & (f[:, 2] != f[:, 0]))
    assert np.array_equal(np.unique(f), np.arange(len(v))), "unused vertices"
    assert not v.flags.writeable


# -- the field ------------------------------------------------------------------------------
def test_coefficients_are_the_wyvills():
    assert (A, B, C) == (-4 / 9, 17 / 9, -22 / 9)
    assert A + B + C + 1 == pytest.approx(0.0, abs=1e-15)  # C(R) = 0


@pytest.mark.parametrize("strength", [1.0, 2.5, -0.7])
def test_field_centre_edge_and_half_radius(strength):
    radius = 1.7
    centre = np.array([[0.3, -1.0, 2.0]])
    at = lambda *ps: wyvill_field(np.array(ps, dtype=float), centre, [radius], [strength])
    assert at(centre[0])[0] == pytest.approx(strength)
    assert at(centre[0] + (radius, 0, 0))[0] == 0.0
    assert at(centre[0] + (0, 0, 3 * radius), centre[0] + (0, radius * 1.0000001, 0)).tolist() == [0.0, 0.0]
    half = at(centre[0] + (0, radius / 2, 0))[0]
    assert half == pytest.approx(strength * (A / 64 + B / 16 + C / 4 + 1))
    assert half == pytest.approx(strength / 2)  # the Wyvills' design: half strength at half radius


@given(st.floats(0.0, 2.0), st.floats(0.1, 5.0), st.floats(-3.0, 3.0))
def test_field_matches_closed_form(r, radius, strength):
    p = np.array([[r, 0.0, 0.0]])
    assert wyvill_field(p, ORIGIN, [radius], [strength])[0] == pytest.approx(
        float(closed_form(r, radius, strength)), abs=1e-12)


def test_field_decreases_and_is_smooth_at_the_edge():
    r = np.linspace(0.0, 1.0, 1001)
    f = wyvill_field(np.stack([r, 0 * r, 0 * r], axis=1), ORIGIN, [1.0], [1.0])
    assert np.all(np.diff(f) < 0)
    slope_at_edge = (f[-1] - f[-2]) / (r[-1] - r[-2])
    # zero slope at R (the one-sided difference is O(step)): blends without a crease
    assert abs(slope_at_edge) < 5e-3 and abs(slope_at_edge) < abs(f[500] - f[501]) / 1e-3 / 100


def test_fields_add_and_zero_radius_contributes_nothing():
    rng = np.random.default_rng(3)
    points = rng.uniform(-2, 2, (500, 3))
    centres = rng.uniform(-1, 1, (4, 3))
    radii, strengths = np.array([1.0, 1.5, 0.0, 2.0]), np.array([1.0, -0.5, 9.0, 2.0])
    total = wyvill_field(points, centres, radii, strengths)
    parts = sum(wyvill_field(points, centres[i:i + 1], radii[i:i + 1], strengths[i:i + 1]) for i in range(4))
    assert np.allclose(total, parts)
    assert np.array_equal(wyvill_field(points, centres[2:3], [0.0], [9.0]), np.zeros(500))


def test_field_rejects_bad_blobs():
    with pytest.raises(CharliError):
        wyvill_field(ORIGIN, ORIGIN, [-1.0], [1.0])
    with pytest.raises(CharliError):
        wyvill_field(ORIGIN, ORIGIN, [1.0], [math.nan])


@given(st.floats(0.1, 10.0), st.floats(0.51, 20.0))
def test_iso_radius_solves_the_field(radius, strength):
    r = iso_radius(radius, strength, 0.5)
    assert 0.0 < r < radius
    assert wyvill_field(np.array([[r, 0, 0]]), ORIGIN, [radius], [strength])[0] == pytest.approx(0.5, rel=1e-9)


def test_iso_radius_of_weak_blobs_is_zero():
    assert iso_radius(1.0, 1.0, 0.5) == pytest.approx(0.5)
    assert iso_radius(1.0, 0.5, 0.5) == 0.0
    assert iso_radius(1.0, -2.0, 0.5) == 0.0


# -- polygonisation -------------------------------------------------------------------------
def sphere_volume(r: float) -> float:
    return 4.0 / 3.0 * math.pi * r ** 3


@pytest.mark.parametrize("radius, strength", [(1.0, 1.0), (2.0, 3.0), (0.5, 0.8)])
def test_single_blob_is_a_closed_outward_sphere(radius, strength):
    centre = np.array([1.0, -2.0, 0.5])
    g = polygonise_blobs(centre[None], [radius], [strength])
    m = as_trimesh(g)
    assert m.is_watertight and m.is_winding_consistent
    assert m.euler_number == 2
    r_iso = iso_radius(radius, strength)
    assert m.volume > 0
    assert m.volume == pytest.approx(sphere_volume(r_iso), rel=0.01)
    cell = 2 * radius / 64
    distance = np.linalg.norm(g.vertices - centre, axis=1)
    assert np.all(np.abs(distance - r_iso) < cell)
    # every face's normal points away from the centre (counter-clockwise seen from outside)
    outward = ((m.triangles_center - centre) * m.face_normals).sum(axis=1)
    assert np.all(outward > 0)
    assert_welded(g)


def test_single_blob_survives_merging_by_position():
    # the default blob puts grid points exactly on the surface (R/2 = 16 cells from a grid
    # point): no two vertices may coincide, so merging vertices by position keeps it closed
    g = polygonise_blobs(ORIGIN, [1.0], [1.0])
    merged = as_trimesh(g, process=True)
    assert len(merged.vertices) == len(g.vertices)
    assert merged.is_watertight and merged.is_winding_consistent


@settings(max_examples=25, deadline=None)
@given(st.tuples(*[st.floats(-5, 5)] * 3), st.floats(0.2, 4.0), st.floats(0.6, 5.0), st.integers(8, 40))
def test_any_single_blob_polygonises_to_a_closed_sphere(centre, radius, strength, resolution):
    g = polygonise_blobs(np.array([centre]), [radius], [strength], resolution=resolution)
    m = as_trimesh(g)
    assert m.is_watertight and m.is_winding_consistent and m.euler_number == 2
    assert m.volume > 0
    cell = 2 * radius / resolution
    distance = np.linalg.norm(g.vertices - np.array(centre), axis=1)
    assert np.all(np.abs(distance - iso_radius(radius, strength)) < cell)


def components(g) -> int:
    return len(as_trimesh(g).split(only_watertight=False))


def test_nearby_blobs_merge_and_far_ones_stay_apart():
    near = polygonise_blobs([[0, 0, 0], [1.1, 0, 0]], [1.0, 1.0], [1.0, 1.0])
    far = polygonise_blobs([[0, 0, 0], [3.0, 0, 0]], [1.0, 1.0], [1.0, 1.0])
    assert components(near) == 1 and as_trimesh(near).is_watertight
    assert components(far) == 2 and as_trimesh(far).is_watertight
    # blending adds volume: two touching iso-spheres alone would have 2 × (4/3)π(1/2)³
    assert as_trimesh(near).volume > 2 * sphere_volume(0.5)
    assert as_trimesh(far).volume == pytest.approx(2 * sphere_volume(0.5), rel=0.02)


def test_negative_blob_cuts_an_inward_facing_cavity():
    g = polygonise_blobs([[0, 0, 0], [0, 0, 0]], [2.0, 1.0], [2.0, -2.0])
    m = as_trimesh(g)
    assert m.is_watertight and m.is_winding_consistent
    assert components(g) == 2  # the outer surface and the cavity's
    outer = iso_radius(2.0, 2.0)
    assert m.volume > 0 and m.volume < sphere_volume(outer)


def test_nothing_to_polygonise_gives_an_empty_mesh():
    for centres, radii, strengths in [([[0, 0, 0]], [1.0], [0.5]), ([[0, 0, 0]], [1.0], [-1.0]),
                                      ([[0, 0, 0]], [0.0], [1.0]), (np.zeros((0, 3)), [], [])]:
        g = polygonise_blobs(centres, radii, strengths)
        assert g.vertices.shape == (0, 3) and g.triangles.shape == (0, 3)


def test_resolution_counts_cells_along_the_longest_side():
    values, origin, cell = sample_grid(ORIGIN, [1.0], [1.0], resolution=64)
    assert values.shape == (67, 67, 67) and values.dtype == np.float64
    assert cell == 2.0 / 64                     # 2^-5: a grade of the snapped sizes, kept as it is
    assert np.allclose(origin, -(1.0 + cell))   # one cell of margin beyond the box
    values, origin, cell = sample_grid([[0, 0, 0], [3, 0, 0]], [1.0, 1.0], [1.0, 1.0], resolution=40)
    assert cell == 5.0 / 40
    assert values.shape == (43, 19, 19)         # 16 cells cover 2 units, plus margin and ends
    assert values[0].max() == values[-1].max() == values[:, 0].max() == 0.0
    points = origin + np.argwhere(values >= 0)[:50] * cell
    assert np.allclose(values.reshape(-1)[:50], wyvill_field(points, [[0, 0, 0], [3, 0, 0]], [1, 1], [1, 1]),
                       atol=1e-9)


def test_finer_resolution_is_closer_to_the_sphere():
    errors = []
    for res in (16, 32, 64):
        m = as_trimesh(polygonise_blobs(ORIGIN, [1.0], [1.0], resolution=res))
        errors.append(abs(m.volume / sphere_volume(0.5) - 1))
    assert errors[0] > errors[1] > errors[2]


@pytest.mark.parametrize("res", [1, MAX_RESOLUTION + 1, math.nan])
def test_bad_resolution_is_an_error(res):
    with pytest.raises(CharliError):
        polygonise_blobs(ORIGIN, [1.0], [1.0], resolution=res)


def test_bad_threshold_is_an_error():
    with pytest.raises(CharliError):
        polygonise_blobs(ORIGIN, [1.0], [1.0], threshold=0.0)


def test_twenty_blobs_polygonise_into_one_welded_closed_mesh():
    rng = np.random.default_rng(7)
    g = polygonise_blobs(rng.uniform(-2, 2, (20, 3)), rng.uniform(0.8, 1.5, 20), np.ones(20))
    m = as_trimesh(g)
    assert m.is_watertight and m.is_winding_consistent and m.volume > 0
    assert_welded(g)


# -- the primitive --------------------------------------------------------------------------
def test_blob_type_declaration():
    blob = Blob()
    assert blob.name == "blob" and blob.role == "surface" and blob.volatile is False
    assert [(p.name, p.kind, p.default) for p in blob.params] == [
        ("c", "point", (0.0, 0.0, 0.0)), ("radius", "number", 1.0), ("strength", "number", 1.0)]
    assert "Wyvill" in blob.doc() and "blob(<c>, radius, strength)" in blob.doc()


def test_lone_blob_builds_lazily_and_is_drawable():
    g = Blob().build(((1.0, 2.0, 3.0), 2.0, 1.0), BuildSettings())
    assert isinstance(g, BlobGeometry) and not g.polygonised
    assert g.centre.tolist() == [1.0, 2.0, 3.0] and (g.radius, g.strength) == (2.0, 1.0)
    assert "not yet" in repr(g) and g.lines == ()
    assert g.face_count > 0 and g.polygonised
    assert len(g.faces) == g.face_count and len(g.faces[0]) == 3
    m = as_trimesh(g)
    assert m.is_watertight and m.volume == pytest.approx(sphere_volume(1.0), rel=0.01)
    same = polygonise_blobs([[1.0, 2.0, 3.0]], [2.0], [1.0])
    assert np.array_equal(g.vertices, same.vertices) and np.array_equal(g.triangles, same.triangles)


def test_blob_reads_optional_settings():
    assert blob_settings(BuildSettings()) == (64, 0.5)
    assert blob_settings(SimpleNamespace(blob_resolution=20, blob_threshold=0.3)) == (20, 0.3)
    g = Blob().build(((0.0, 0.0, 0.0), 1.0, 1.0), SimpleNamespace(blob_resolution=16))
    assert g.resolution == 16 and g.face_count < polygonise_blobs(ORIGIN, [1.0], [1.0]).face_count


def test_blob_rejects_bad_arguments():
    with pytest.raises(CharliError):
        Blob().build(((0.0, 0.0, 0.0), -1.0, 1.0), BuildSettings())
    with pytest.raises(CharliError):
        Blob().build(((0.0, math.inf, 0.0), 1.0, 1.0), BuildSettings())


def test_weak_lone_blob_is_empty_but_valid():
    g = Blob().build(((0.0, 0.0, 0.0), 1.0, 0.3), BuildSettings())
    assert g.face_count == 0 and g.vertices.shape == (0, 3) and g.faces == ()


@settings(max_examples=40, deadline=None)
@given(st.lists(st.tuples(st.tuples(*[st.integers(-20, 20)] * 3), st.integers(3, 20), st.integers(-15, 30)),
                min_size=1, max_size=6), st.integers(4, 40))
def test_any_blobs_polygonise_to_closed_oriented_meshes(blobs, resolution):
    # coordinates on a coarse decimal lattice, so samples often fall exactly on the level
    centres = np.array([c for c, _, _ in blobs], dtype=float) / 10
    radii = np.array([r for _, r, _ in blobs], dtype=float) / 10
    strengths = np.array([s for _, _, s in blobs], dtype=float) / 10
    g = polygonise_blobs(centres, radii, strengths, resolution=resolution)
    if len(g.vertices) == 0:
        grid = sample_grid(centres, radii, strengths, resolution)  # nothing exceeds the level
        assert grid is None or grid[0].max() <= 0.5
        return
    m = as_trimesh(g)
    assert m.is_watertight and m.is_winding_consistent and m.volume > 0
    assert as_trimesh(g, process=True).is_watertight
    assert_welded(g)
