"""The mesh operations: the hill of thesis §3.3, extrude, subdivide, smooth, twist, errors."""

from __future__ import annotations

import math

import numpy as np
import pytest
import trimesh
from hypothesis import given, settings as hsettings
from hypothesis import strategies as st

from charli.errors import CharliEvaluationError
from charli.kernel.registry import Registry
from charli.types.base import REQUIRED, Geometry, Operation
from charli.types.conversions import polygons_to_mesh
from charli.types.operations import (
    MAX_SUBDIVIDE_ROUNDS, SHIPPED_OPERATIONS, MeshState, decay_weights, face_normals,
    unique_edges, vertex_normal,
)
from charli.types.polygons import next_corners, triangulate

OPS = {cls.name: cls() for cls in SHIPPED_OPERATIONS}


def run(state: MeshState, *ops: tuple) -> MeshState:
    """Apply (name, arg, ...) operations in order, as the kernel would."""
    for name, *args in ops:
        OPS[name].apply(state, tuple(args))
    return state


# -- meshes ---------------------------------------------------------------------------------
def translation(x: float, y: float, z: float) -> np.ndarray:
    m = np.eye(4)
    m[:3, 3] = (x, y, z)
    return m


def hill_polygons() -> list[tuple[Geometry, np.ndarray]]:
    """The thesis's grid as the traversal realises it: 3,200 separate polygons, each in its
    local coordinates with the matrix of the recursion (grid translatez(1), row translatex(1))."""
    first = Geometry(np.array([(0, 0, 0), (0, 0, 1), (1, 0, 0)], float), faces=((0, 1, 2),))
    second = Geometry(np.array([(0, 0, 1), (1, 0, 1), (1, 0, 0)], float), faces=((0, 1, 2),))
    step_x, step_z = translation(1, 0, 0), translation(0, 0, 1)
    items = []
    grid_m = np.eye(4)
    for _j in range(40):
        row_m = grid_m
        for _i in range(40):
            items += [(first, row_m), (second, row_m)]
            row_m = row_m @ step_x
        grid_m = grid_m @ step_z
    return items


@pytest.fixture(scope="module")
def hill_mesh() -> Geometry:
    return polygons_to_mesh(hill_polygons())


def hill_state(hill_mesh: Geometry) -> MeshState:
    return MeshState.from_geometry(hill_mesh)


def box_state() -> MeshState:
    box = trimesh.creation.box()  # 8 vertices, 12 outward triangles, unit cube at the origin
    return MeshState(np.asarray(box.vertices), np.asarray(box.faces, dtype=np.int64))


def sphere_state(subdivisions: int = 3) -> MeshState:
    s = trimesh.creation.icosphere(subdivisions=subdivisions)
    return MeshState(np.asarray(s.vertices), np.asarray(s.faces, dtype=np.int64))


def triangles(state: MeshState) -> np.ndarray:
    return triangulate(state.vertices, state.offsets, state.indices)[0]


def signed_volume(state: MeshState) -> float:
    v, f = state.vertices, triangles(state)
    return float(np.einsum("ij,ij->i", v[f[:, 0]], np.cross(v[f[:, 1]], v[f[:, 2]])).sum() / 6.0)


def closed(state: MeshState) -> bool:
    """Every edge used by exactly two faces, once in each direction (oriented, watertight)."""
    _, _, counts = unique_edges(state.offsets, state.indices, len(state.vertices))
    directed = np.stack([state.indices, state.indices[next_corners(state.offsets)]], axis=1)
    return bool(np.all(counts == 2)) and len(np.unique(directed, axis=0)) == len(directed)


def roughness(state: MeshState) -> float:
    """Mean distance of a vertex from the mean of its edge neighbours."""
    edges, _, _ = unique_edges(state.offsets, state.indices, len(state.vertices))
    n = len(state.vertices)
    to = np.concatenate([edges[:, 0], edges[:, 1]])
    frm = np.concatenate([edges[:, 1], edges[:, 0]])
    sums = np.stack([np.bincount(to, weights=state.vertices[frm, c], minlength=n) for c in range(3)], 1)
    mean = sums / np.bincount(to, minlength=n)[:, None]
    return float(np.linalg.norm(mean - state.vertices, axis=1).mean())


# -- the classes ----------------------------------------------------------------------------
def test_shipped_operations_are_documented_mesh_operations():
    names = [cls.name for cls in SHIPPED_OPERATIONS]
    assert names == ["select", "range", "decay", "pull", "extrude", "subdivide", "smooth", "twist"]
    for cls in SHIPPED_OPERATIONS:
        assert issubclass(cls, Operation) and cls.applies_to == "mesh" and cls.category == "operation"
        assert len(cls.doc()) > 80 and cls.name in cls.doc()
        assert all(p.kind in ("number", "point", "string") for p in cls.params)


def test_operations_register_on_a_registry():
    reg = Registry()
    for cls in SHIPPED_OPERATIONS:
        reg.register(cls)
    assert set(reg.operations) == {cls.name for cls in SHIPPED_OPERATIONS}
    assert reg.operations["decay"].params[0].choices == ("bell", "linear", "constant")


def test_signatures():
    assert [p.kind for p in OPS["select"].params] == ["point"]
    assert OPS["range"].params[0].low == 0.0
    assert [p.default is REQUIRED for p in OPS["extrude"].params] == [True, True]
    assert OPS["subdivide"].params[0].default == 1.0 and OPS["smooth"].params[0].default == 1.0


def test_state_round_trips_through_geometry():
    quads = Geometry(np.array([(0, 0, 0), (1, 0, 0), (1, 0, 1), (0, 0, 1)], float), faces=((0, 1, 2, 3),))
    quads.vertices.flags.writeable = False
    state = MeshState.from_geometry(quads)
    assert state.faces == ((0, 1, 2, 3),)  # the quad kept
    assert state.vertices.flags.writeable and state.selection is None
    assert (state.range, state.decay) == (1.0, "bell")
    run(state, ("twist", 10.0))  # the source geometry is never written to
    g = state.to_geometry()
    assert g.faces == ((0, 1, 2, 3),) and all(type(i) is int for i in g.faces[0])
    assert not g.vertices.flags.writeable
    assert MeshState.from_geometry(g).faces == state.faces


# -- the hill (thesis §3.3 "Casting") -------------------------------------------------------
def test_hill_grid_welds_to_1681_vertices_and_3200_triangles(hill_mesh):
    assert len(hill_mesh.vertices) == 41 * 41 == 1681
    assert len(hill_mesh.faces) == 3200
    assert {tuple(p) for p in hill_mesh.vertices.tolist()} == {
        (float(i), 0.0, float(j)) for i in range(41) for j in range(41)}


def test_hill_grid_faces_point_up(hill_mesh):
    """The thesis's winding (<i,0,j>, <i,0,j+1>, <i+1,0,j>) is counter-clockwise seen from +Y."""
    state = hill_state(hill_mesh)
    normals = face_normals(state.vertices, state.offsets, state.indices)
    assert np.allclose(normals, [0.0, 1.0, 0.0])  # each twice a half-unit triangle's area
    run(state, ("select", (13.4, 0.0, 23.87)))
    assert np.array_equal(vertex_normal(state.vertices, state.offsets, state.indices, state.selection),
                          [0.0, 1.0, 0.0])


def test_hill_pull(hill_mesh):
    state = hill_state(hill_mesh)
    before = state.vertices.copy()
    run(state, ("select", (13.4, 0.0, 23.87)), ("range", 5.0), ("decay", "bell"), ("pull", 3.0))
    apex = state.selection
    assert before[apex].tolist() == [13.0, 0.0, 24.0]
    assert state.vertices[apex].tolist() == [13.0, 3.0, 24.0]  # up by exactly 3
    moved = np.linalg.norm(state.vertices - before, axis=1)
    distance = np.linalg.norm(before - before[apex], axis=1)
    assert np.all(moved[distance >= 5.0] == 0.0)
    others = (distance > 0) & (distance < 5.0)
    assert np.all((moved[others] > 0.0) & (moved[others] < 3.0))
    assert np.array_equal(state.vertices[:, [0, 2]], before[:, [0, 2]])  # straight up only
    assert int((moved > 0).sum()) == 69  # the lattice points strictly inside a circle of radius 5
    # the bell: (1 - (d/r)^2)^2
    at = {tuple(p): y for p, y in zip(before.tolist(), state.vertices[:, 1].tolist())}
    assert at[(15.0, 0.0, 24.0)] == pytest.approx(3.0 * (1 - (2 / 5) ** 2) ** 2)
    assert at[(16.0, 0.0, 28.0)] == 0.0  # distance exactly 5
    assert len(state.vertices) == 1681 and len(state.faces) == 3200


@pytest.mark.parametrize("decay, weight", [("linear", 1 - 2 / 5), ("constant", 1.0), ("bell", (1 - 0.16) ** 2)])
def test_pull_decays(hill_mesh, decay, weight):
    state = run(hill_state(hill_mesh), ("select", (13, 0, 24)), ("range", 5.0), ("decay", decay), ("pull", -2.0))
    y = {tuple(p): y for p, y in zip(hill_mesh.vertices.tolist(), state.vertices[:, 1].tolist())}
    assert y[(13.0, 0.0, 24.0)] == -2.0
    assert y[(13.0, 0.0, 26.0)] == pytest.approx(-2.0 * weight)
    assert y[(13.0, 0.0, 29.0)] == 0.0


def test_decay_weights_formula():
    d = np.array([0.0, 0.5, 1.0, 1.5, 2.0, 3.0])
    assert decay_weights(d, 2.0, "bell").tolist() == [1.0, (1 - 1 / 16) ** 2, 0.5625, (1 - 9 / 16) ** 2, 0.0, 0.0]
    assert decay_weights(d, 2.0, "linear").tolist() == [1.0, 0.75, 0.5, 0.25, 0.0, 0.0]
    assert decay_weights(d, 2.0, "constant").tolist() == [1.0, 1.0, 1.0, 1.0, 0.0, 0.0]
    assert decay_weights(d, 0.0, "bell").tolist() == [0.0] * 6


def test_range_zero_moves_the_selection_alone(hill_mesh):
    before = hill_mesh.vertices
    state = run(hill_state(hill_mesh), ("select", (5, 0, 5)), ("range", 0.0), ("pull", 1.5))
    moved = np.flatnonzero(np.any(state.vertices != before, axis=1))
    assert moved.tolist() == [state.selection] and state.vertices[state.selection, 1] == 1.5


def test_select_picks_the_nearest_and_stays_on_its_vertex():
    state = box_state()
    run(state, ("select", (0.4, 0.6, 0.45)))
    corner = state.selection
    assert state.vertices[corner].tolist() == [0.5, 0.5, 0.5]
    run(state, ("subdivide", 1), ("extrude", 3, 0.1))
    assert state.selection == corner  # subdivide keeps old vertices first; extrude appends


def test_pull_on_a_sphere_moves_outwards():
    state = sphere_state(2)
    run(state, ("select", (0, 0, 2)), ("range", 0.5), ("pull", 0.25))
    p = state.vertices[state.selection]
    assert np.linalg.norm(p) == pytest.approx(1.25)


# -- extrude --------------------------------------------------------------------------------
def test_extrude_counts_and_moves_the_face():
    state = box_state()
    v0, f0 = len(state.vertices), len(state.faces)
    corners = state.vertices[list(state.faces[0])].copy()
    normal = np.cross(corners[1] - corners[0], corners[2] - corners[0])
    normal /= np.linalg.norm(normal)
    volume = signed_volume(state)
    run(state, ("extrude", 1, 0.5))
    assert len(state.vertices) == v0 + 3 and len(state.faces) == f0 + 3  # a wall on each edge
    assert np.allclose(state.vertices[list(state.faces[0])], corners + 0.5 * normal)  # same face number
    assert closed(state)
    area = 0.5 * np.linalg.norm(np.cross(corners[1] - corners[0], corners[2] - corners[0]))
    assert signed_volume(state) == pytest.approx(volume + 0.5 * area)  # a prism added, sides outward


def test_extrude_inwards_makes_a_dent():
    state = box_state()
    volume = signed_volume(state)
    run(state, ("extrude", 12, -0.25))
    assert closed(state)
    assert signed_volume(state) == pytest.approx(volume - 0.25 * 0.5)


def test_extrude_thesis_fourth_face_of_the_hill(hill_mesh):
    state = run(hill_state(hill_mesh), ("extrude", 4, 1.0))
    assert (len(state.vertices), len(state.faces)) == (1684, 3203)  # a triangle: three walls
    assert np.all(state.vertices[-3:, 1] == 1.0)


@pytest.mark.parametrize("face", [0, 13, -1, 2.5, math.inf])
def test_extrude_refuses_missing_faces(face):
    with pytest.raises(CharliEvaluationError) as info:
        run(box_state(), ("extrude", face, 1.0))
    if face in (0, 13, -1):
        assert "faces 1 to 12" in info.value.message


def test_extrude_refuses_a_face_without_area():
    state = MeshState(np.array([(0, 0, 0), (1, 0, 0), (2, 0, 0)], float), np.array([[0, 1, 2]]))
    with pytest.raises(CharliEvaluationError, match="no area"):
        run(state, ("extrude", 1, 1.0))


def cube_state() -> MeshState:
    """The shipped cube (six squares, +X, −X, +Y, −Y, +Z, −Z) cast to a mesh."""
    from charli.types.base import BuildSettings
    from charli.types.primitives import Cube

    return MeshState.from_geometry(polygons_to_mesh([(Cube().build((1.0,), BuildSettings()), np.eye(4))]))


def test_extrude_pushes_out_a_whole_square():
    state = cube_state()
    assert state.face_count == 6 and all(len(f) == 4 for f in state.faces)
    top = state.vertices[list(state.faces[2])].copy()
    assert np.all(top[:, 1] == 0.5)  # face 3 is +Y
    run(state, ("extrude", 3, 0.75))
    assert (len(state.vertices), state.face_count) == (8 + 4, 6 + 4)
    assert all(len(f) == 4 for f in state.faces)  # four square-sided walls
    assert np.allclose(state.vertices[list(state.faces[2])], top + (0, 0.75, 0))  # all four corners
    assert closed(state)
    assert signed_volume(state) == pytest.approx(1.0 + 0.75)


def test_extrude_a_pentagon_and_a_warped_quad():
    ring = np.array([(np.cos(a), 0.0, -np.sin(a)) for a in np.arange(5) * 2 * np.pi / 5])
    state = run(MeshState(ring, [tuple(range(5))]), ("extrude", 1, 2.0))
    assert state.face_count == 6 and state.faces[0] == (5, 6, 7, 8, 9)
    assert np.allclose(state.vertices[5:], ring + (0, 2, 0))
    warped = np.array([(0, 0, 0), (1, 0, 0), (1, 0.1, 1), (0, 0, 1)], float)
    state = run(MeshState(warped, [(0, 3, 2, 1)]), ("extrude", 1, 1.0))
    moved = state.vertices[4:] - warped[[0, 3, 2, 1]]
    assert np.allclose(moved, moved[0]) and np.linalg.norm(moved[0]) == pytest.approx(1.0)


def test_catmull_clark_on_the_cube():
    state = run(cube_state(), ("select", (0.5, 0.5, 0.5)))
    corner = state.selection
    run(state, ("subdivide", 1))
    # V + E + F = 8 + 12 + 6 vertices, a quad at each of the 24 corners
    assert (len(state.vertices), state.face_count) == (26, 24)
    assert all(len(f) == 4 for f in state.faces) and closed(state)
    # a cube corner (valence 3): (Q + 2R + 0·P)/3, Q = (1/6, 1/6, 1/6) the mean of the three face
    # centres around it, R = (1/3, 1/3, 1/3) the mean of its three edges' midpoints
    assert state.selection == corner
    assert np.allclose(state.vertices[corner], [5 / 18, 5 / 18, 5 / 18])
    assert signed_volume(state) > 0
    run(state, ("subdivide", 2))
    assert state.face_count == 24 * 16 and closed(state)
    r = np.linalg.norm(state.vertices, axis=1)
    assert r.std() / r.mean() < 0.05  # the limit of a cube is nearly round


def test_catmull_clark_on_a_mixed_mesh_and_a_flat_patch(hill_mesh):
    pyramid = np.array([(0, 0, 0), (1, 0, 0), (1, 0, 1), (0, 0, 1), (0.5, 1, 0.5)], float)
    faces = [(0, 1, 2, 3), (1, 0, 4), (2, 1, 4), (3, 2, 4), (0, 3, 4)]
    state = run(MeshState(pyramid, faces), ("subdivide", 1))
    assert (len(state.vertices), state.face_count) == (5 + 8 + 5, 4 + 4 * 3) and closed(state)
    grid = MeshState(*_grid(4))
    run(grid, ("subdivide", 1))
    assert np.all(grid.vertices[:, 1] == 0.0)  # a flat patch stays flat
    assert grid.vertices[:, [0, 2]].min() == 0.0 and grid.vertices[:, [0, 2]].max() == 4.0


def _grid(n: int):
    i, j = np.meshgrid(np.arange(n + 1.0), np.arange(n + 1.0), indexing="ij")
    vertices = np.stack([i.ravel(), np.zeros(i.size), j.ravel()], axis=1)
    a = (np.arange(n)[:, None] * (n + 1) + np.arange(n)[None, :]).ravel()
    return vertices, np.stack([a, a + 1, a + n + 2, a + n + 1], 1)


# -- subdivide ------------------------------------------------------------------------------
def test_subdivide_counts_closed():
    state = sphere_state(0)  # icosahedron: V 12, E 30, F 20
    run(state, ("subdivide", 1))
    assert (len(state.vertices), len(state.faces)) == (12 + 30, 80)
    run(state, ("subdivide", 2))
    assert (len(state.vertices), len(state.faces)) == (642, 1280)
    assert closed(state)
    r = np.linalg.norm(state.vertices, axis=1)
    assert r.std() / r.mean() < 0.01  # Loop's limit of an icosahedron is nearly round


def test_subdivide_counts_open_and_keeps_a_flat_patch_flat(hill_mesh):
    state = hill_state(hill_mesh)
    _, _, counts = unique_edges(state.offsets, state.indices, len(state.vertices))
    v, e, f = 1681, len(counts), 3200
    assert e == 4880
    run(state, ("subdivide", 1))
    assert (len(state.vertices), len(state.faces)) == (v + e, 4 * f) == (81 * 81, 12800)
    assert np.all(state.vertices[:, 1] == 0.0)
    assert state.vertices[:, [0, 2]].min() == 0.0 and state.vertices[:, [0, 2]].max() == 40.0
    assert np.allclose(face_normals(state.vertices, state.offsets, state.indices)[:, 1] > 0, True)


def test_subdivide_rounds_rounding_and_limits():
    state = run(box_state(), ("subdivide", 0))
    assert len(state.faces) == 12
    state = run(box_state(), ("subdivide", 1.6))  # nearest whole number: 2
    assert len(state.faces) == 12 * 16
    for n in (-1, MAX_SUBDIVIDE_ROUNDS + 1, math.nan):
        with pytest.raises(CharliEvaluationError):
            run(box_state(), ("subdivide", n))
    big = sphere_state(5)  # 20,480 faces * 4^6 is far over the face budget
    with pytest.raises(CharliEvaluationError, match="more than"):
        run(big, ("subdivide", 6))


# -- smooth ---------------------------------------------------------------------------------
def test_smooth_reduces_roughness_and_keeps_the_mesh():
    state = sphere_state(3)
    rng = np.random.default_rng(7)
    state.vertices = state.vertices + rng.normal(0, 0.02, state.vertices.shape)
    faces = state.faces
    before = roughness(state)
    run(state, ("smooth", 5))
    assert len(state.vertices) == 642 and state.faces == faces
    assert roughness(state) < 0.5 * before


def test_smooth_barely_shrinks():
    state = sphere_state(3)
    volume = signed_volume(state)
    run(state, ("smooth", 10))
    assert signed_volume(state) == pytest.approx(volume, rel=0.02)


def test_smooth_holds_the_outline_and_flattens_the_hill(hill_mesh):
    state = run(hill_state(hill_mesh), ("select", (20, 0, 20)), ("range", 4), ("decay", "linear"), ("pull", 2))
    rim = (hill_mesh.vertices[:, [0, 2]] % 40 == 0).any(axis=1)
    before = roughness(state)
    run(state, ("smooth", 3))
    assert np.array_equal(state.vertices[rim], hill_mesh.vertices[rim])
    assert state.vertices[:, 1].max() < 2.0  # the cone's point is rounded off
    assert roughness(state) < before
    flat = run(hill_state(hill_mesh), ("smooth", 4))  # a regular flat grid is already smooth
    assert np.allclose(flat.vertices, hill_mesh.vertices)


# -- twist ----------------------------------------------------------------------------------
def test_twist_turns_by_rate_times_height():
    state = MeshState(np.array([(1, 0, 0), (1, 2, 0), (0, 3, 1), (2, 1, 2)], float), np.zeros((0, 3)))
    run(state, ("twist", 45.0))
    assert np.allclose(state.vertices[0], (1, 0, 0))
    assert np.allclose(state.vertices[1], (0, 2, -1))  # 90 degrees: +X to -Z, as rotatey(90)
    assert np.allclose(state.vertices[2], (math.sqrt(0.5), 3, -math.sqrt(0.5)))  # 135 degrees
    assert np.allclose(np.linalg.norm(state.vertices[:, [0, 2]], axis=1), [1, 1, 1, math.sqrt(8)])


def test_twist_agrees_with_rotatey():
    transforms = pytest.importorskip("charli.types.transforms")
    point = np.array([0.3, 1.5, -0.7])
    state = run(MeshState(point[None, :], np.zeros((0, 3))), ("twist", 20.0))
    expected = transforms.RotateY().matrix((30.0,)) @ np.append(point, 1.0)
    assert np.allclose(state.vertices[0], expected[:3])


# -- errors ---------------------------------------------------------------------------------
def test_pull_needs_a_selection(hill_mesh):
    with pytest.raises(CharliEvaluationError) as info:
        run(hill_state(hill_mesh), ("pull", 3.0))
    assert info.value.message == "pull needs a selected vertex: put select(<x,y,z>) before it"


@pytest.mark.parametrize("ops", [
    [("range", -1.0)],
    [("range", math.inf)],
    [("decay", "gauss")],
    [("select", (math.nan, 0, 0))],
    [("pull", math.nan)],
    [("twist", math.inf)],
    [("smooth", 1e9)],
    [("smooth", -2)],
])
def test_bad_arguments_raise_evaluation_errors(ops):
    with pytest.raises(CharliEvaluationError):
        run(box_state(), *ops)


def test_operations_on_an_empty_mesh():
    empty = MeshState(np.zeros((0, 3)), np.zeros((0, 3)))
    with pytest.raises(CharliEvaluationError, match="no vertices"):
        run(empty, ("select", (0, 0, 0)))
    with pytest.raises(CharliEvaluationError, match="no faces"):
        run(empty, ("extrude", 1, 1.0))
    run(empty, ("subdivide", 2), ("smooth", 2), ("twist", 5))
    assert empty.vertices.shape == (0, 3) and empty.face_count == 0 and empty.faces == ()


def test_pull_at_a_vertex_on_no_face():
    state = MeshState(np.array([(0, 0, 0), (1, 0, 0), (0, 1, 0), (5, 5, 5)], float), np.array([[0, 1, 2]]))
    with pytest.raises(CharliEvaluationError, match="no normal"):
        run(state, ("select", (5, 5, 5)), ("pull", 1.0))


# -- properties -----------------------------------------------------------------------------
finite = st.floats(-50, 50, allow_nan=False)
op_strategy = st.one_of(
    st.tuples(st.just("select"), st.tuples(finite, finite, finite)),
    st.tuples(st.just("range"), st.floats(0, 5)),
    st.tuples(st.just("decay"), st.sampled_from(["bell", "linear", "constant"])),
    st.tuples(st.just("pull"), finite),
    st.tuples(st.just("extrude"), st.integers(1, 12), finite),
    st.tuples(st.just("subdivide"), st.integers(0, 1)),
    st.tuples(st.just("smooth"), st.integers(0, 3)),
    st.tuples(st.just("twist"), st.floats(-360, 360)),
)


@hsettings(max_examples=60)
@given(st.lists(op_strategy, max_size=6))
def test_results_of_operation_chains_are_finite_and_valid(ops):
    state = box_state()
    run(state, ("select", (0.5, 0.5, 0.5)))
    for op in ops:
        try:
            run(state, op)
        except CharliEvaluationError:
            pass  # e.g. a degenerate face to extrude after a pull flattened it
        assert np.all(np.isfinite(state.vertices))
        assert state.indices.min() >= 0 and state.indices.max() < len(state.vertices)
        assert state.offsets[0] == 0 and state.offsets[-1] == len(state.indices)
        assert state.selection is not None and state.selection < len(state.vertices)
