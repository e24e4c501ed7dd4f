"""Soft objects following change: the snapped lattice, and polygonisations updated where blobs moved
that are the very meshes polygonised from nothing."""

from __future__ import annotations

import math

import numpy as np
import pytest
import trimesh
from hypothesis import given, settings
from hypothesis import strategies as st

from charli.errors import CharliError
from charli.types import softobjects
from charli.types.softobjects import (
    GRADES, LEVEL, BlobSurfaces, LatticeField, lattice, polygonise_blobs, snapped_cell,
)


def as_trimesh(g) -> trimesh.Trimesh:
    return trimesh.Trimesh(np.asarray(g.vertices), np.asarray(g.triangles), process=False)


def assert_same_mesh(a, b) -> None:
    assert np.array_equal(a.vertices, b.vertices) and np.array_equal(a.triangles, b.triangles)


def creature(n: int = 12, seed: int = 5):
    rng = np.random.default_rng(seed)
    return rng.uniform(-2, 2, (n, 3)), rng.uniform(0.8, 1.6, n), np.ones(n)


# -- the lattice ----------------------------------------------------------------------------
@given(st.floats(1e-6, 1e6))
def test_the_cell_is_the_next_grade_up(nominal):
    cell = snapped_cell(nominal)
    m = round(GRADES * math.log2(cell))
    assert cell == pytest.approx(2.0 ** (m / GRADES), rel=1e-15)
    assert cell >= nominal > snapped_cell(nominal) * 2.0 ** (-1 / GRADES) * (1 - 1e-15)


@given(st.floats(0.1, 5.0), st.integers(2, 256))
def test_at_most_resolution_cells_along_the_longest_side(radius, resolution):
    centres, radii = np.array([[0.3, 0, 0], [2.0, 0.5, 0]]), np.array([radius, radius / 2])
    cell, lo, hi = lattice(centres, radii, [1.0, 1.0], resolution)
    low, high = (centres - radii[:, None]).min(axis=0), (centres + radii[:, None]).max(axis=0)
    longest = (high - low).max()  # the box of the blobs' reach
    assert resolution * 2.0 ** (-1 / GRADES) * (1 - 1e-12) <= longest / cell <= resolution * (1 + 1e-12)
    assert (lo * cell < low).all() and (hi * cell > high).all()  # a cell of margin, at least


def test_the_lattice_stays_put_while_a_blob_moves_a_little():
    c, r, s = creature()
    cells = {lattice(c + np.array([[0.01 * k, 0, 0]] + [[0, 0, 0]] * (len(c) - 1)), r, s)[0] for k in range(10)}
    assert len(cells) == 1


def test_the_field_is_summed_in_fixed_point_exactly():
    c, r, s = creature(6)
    cell, lo, hi = lattice(c, r, s)
    field = LatticeField(c, r, s, cell, 0.5)
    values = field(lo, hi)
    assert values.dtype == np.int64
    parts = sum(LatticeField(c[i:i + 1], r[i:i + 1], s[i:i + 1], cell, 0.5)(lo, hi) for i in range(6))
    assert np.array_equal(values, parts)  # integers: any order, the same sum
    point = (lo + hi) // 2
    exact = softobjects.wyvill_field(point[None] * cell, c, r, s)[0]
    assert values[tuple(point - lo)] / LEVEL * 0.5 == pytest.approx(exact, abs=1e-8)


def test_too_strong_blobs_are_an_error():
    with pytest.raises(CharliError, match="too strong"):
        polygonise_blobs([[0, 0, 0]], [1.0], [2.0 ** 40])


# -- following change -----------------------------------------------------------------------
def test_a_moving_blob_is_re_marched_only_around_it():
    c, r, s = creature()
    surfaces = BlobSurfaces()
    first = surfaces.polygonise(c, r, s)
    full = surfaces.marched
    assert not surfaces.followed and full > 0
    for k in range(1, 6):
        moved = c.copy()
        moved[0] += (0.05 * k, 0.0, 0.02 * k)
        g = surfaces.polygonise(moved, r, s)
        assert surfaces.followed and 0 < surfaces.marched < full / 5
        assert_same_mesh(g, polygonise_blobs(moved, r, s))
    assert first is not g


def test_nothing_changed_is_the_same_geometry_and_nothing_marched():
    c, r, s = creature()
    surfaces = BlobSurfaces()
    g = surfaces.polygonise(c, r, s)
    again = surfaces.polygonise(c.copy(), r.copy(), s.copy())
    assert again is g and surfaces.marched == 0


def test_two_sets_of_blobs_in_turn_are_each_followed():
    c, r, s = creature()
    other = c + 0.3
    surfaces = BlobSurfaces()
    surfaces.polygonise(c, r, s)
    surfaces.polygonise(other, r, s)
    for k in range(1, 4):
        for base in (c, other):
            moved = base.copy()
            moved[3, 1] += 0.04 * k
            assert_same_mesh(surfaces.polygonise(moved, r, s), polygonise_blobs(moved, r, s))
            assert surfaces.followed
    assert len(surfaces.kept) == 2


def test_memory_is_bounded():
    c, r, s = creature()
    surfaces = BlobSurfaces(capacity=3)
    for k in range(10):  # ten unrelated sets of blobs: the oldest are dropped
        surfaces.polygonise(c * (1 + k), r, s)
    assert len(surfaces.kept) == 3
    assert all(kept.field is None or kept.field.size <= softobjects.FIELD_KEPT for kept in surfaces.kept)
    nothing = BlobSurfaces(capacity=0)
    assert_same_mesh(nothing.polygonise(c, r, s), polygonise_blobs(c, r, s))
    assert nothing.kept == []


def test_without_a_kept_field_the_field_is_summed_afresh_to_the_same_mesh(monkeypatch):
    monkeypatch.setattr(softobjects, "FIELD_KEPT", 0)
    c, r, s = creature()
    surfaces = BlobSurfaces()
    surfaces.polygonise(c, r, s)
    assert surfaces.kept[0].field is None
    moved = c.copy()
    moved[2] -= 0.1
    assert_same_mesh(surfaces.polygonise(moved, r, s), polygonise_blobs(moved, r, s))
    assert surfaces.followed


def test_the_kept_field_grows_with_the_blobs_box_and_stays_exact():
    c, r, s = creature()
    surfaces = BlobSurfaces()
    surfaces.polygonise(c, r, s)
    moved, followed, grew = c.copy(), 0, 0
    for k in range(30):  # out of the box it started in, a little at a time
        moved[0, 0] += 0.04
        before = surfaces.kept[-1].field.shape
        g = surfaces.polygonise(moved, r, s)
        kept = surfaces.kept[-1]
        assert_same_mesh(g, polygonise_blobs(moved, r, s))
        if surfaces.followed:
            followed += 1
            grew += kept.field.shape != before
            fresh = LatticeField(moved, r, s, kept.cell, 0.5)(kept.flo, kept.flo + kept.field.shape - 1)
            assert np.array_equal(kept.field, fresh)
    assert followed >= 25 and grew >= 1  # (a few steps change the cell size: polygonised afresh)


blob = st.tuples(st.tuples(*[st.integers(-15, 15)] * 3), st.integers(0, 16), st.integers(-10, 25))
change = st.tuples(st.integers(0, 5), blob)


@settings(max_examples=40, deadline=None)
@given(st.lists(blob, min_size=1, max_size=6), st.lists(st.lists(change, min_size=1, max_size=3), max_size=6),
       st.integers(6, 40))
def test_following_change_equals_polygonising_afresh(blobs, steps, resolution):
    # coordinates on a coarse decimal lattice, so samples often fall exactly on the level
    def arrays(bs):
        return (np.array([c for c, _, _ in bs], dtype=float) / 10, np.array([r for _, r, _ in bs], dtype=float) / 10,
                np.array([t for _, _, t in bs], dtype=float) / 10)

    surfaces = BlobSurfaces()
    current = list(blobs)
    for step in [[]] + steps:
        for which, new in step:
            current[which % len(current)] = new
        c, r, s = arrays(current)
        g = surfaces.polygonise(c, r, s, resolution)
        assert_same_mesh(g, polygonise_blobs(c, r, s, resolution))
        if len(g.triangles):
            m = as_trimesh(g)
            assert m.is_watertight and m.is_winding_consistent and m.volume > 0
