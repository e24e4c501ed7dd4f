"""The shipped primitives, transforms and attributes: signatures, closed forms, geometry."""

from __future__ import annotations

import colorsys
import math
import subprocess
import sys

import numpy as np
import pytest
import trimesh
from hypothesis import assume, given, settings as hsettings
from hypothesis import strategies as st

from charli.errors import CharliEvaluationError, CharliFileError
from charli.kernel.registry import Registry
from charli.types import SHIPPED
from charli.types.base import (REQUIRED, Attribute, BuildSettings, Geometry, Operation, Primitive,
                               SceneType, Transform)
from charli.types.operations import MeshState

# -- fixtures and helpers -------------------------------------------------------------------
REG = Registry()
for _entry in SHIPPED:
    REG.register(_entry)
TYPES = REG.all_types()
SETTINGS = BuildSettings()

# arguments for the required parameters of every shipped type (the rest take defaults)
SAMPLES: dict[str, tuple] = {
    "line": ((-0.5, 0.0, 0.0), (0.5, 0.0, 0.0)),
    "polyline": ((0.0, 0.0, 0.0), (1.0, 0.0, 0.0), (1.0, 1.0, 0.0)),
    "polygon": ((0.0, 0.0, 0.0), (1.0, 0.0, 0.0), (1.0, 1.0, 0.0), (0.0, 1.0, 0.0)),
    "cube": (), "sphere": (), "cylinder": (), "cone": (), "torus": (), "grid": (),
    "mesh": None,  # needs a file: tested on its own below
    "blob": (),
    "morph": None, "lathe": None,  # built from models: tested in the kernel
    "camera": (), "pointlight": (), "dirlight": (), "ambient": (),
    "translate": (1.0, 2.0, 3.0), "translatex": (1.0,), "translatey": (1.0,), "translatez": (1.0,),
    "rotatex": (30.0,), "rotatey": (30.0,), "rotatez": (30.0,), "rotate": (30.0, (1.0, 1.0, 0.0)),
    "scale": (1.0, 2.0, 3.0), "scalexyz": (2.0,),
    "lookat": ((0.0, 2.0, 5.0), (0.0, 0.0, 0.0)),
    "colour": (1.0, 0.5, 0.0), "hsv": (120.0, 1.0, 1.0), "opacity": (0.5,), "shininess": (32.0,),
    "texture": ("wood.png",), "wireframe": (), "linewidth": (3.0,),
    "select": ((0.5, 0.5, 0.5),), "range": (0.5,), "decay": ("linear",), "pull": (0.2,),
    "extrude": (1.0, 0.3), "subdivide": (1.0,), "smooth": (1.0,), "twist": (10.0,),
}


def full(t: SceneType, given_args: tuple) -> tuple:
    """The arguments the kernel passes: given ones, then the defaults of the rest."""
    if t.params and t.params[-1].variadic:
        return tuple(given_args)
    return tuple(given_args) + tuple(p.default for p in t.params[len(given_args):])


def mat(name: str, *args) -> np.ndarray:
    return REG.transforms[name].matrix(tuple(args))


def build(name: str, *given_args, resolution: int = 24, base_dir: str = ".") -> Geometry:
    t = REG.primitives[name]
    return t.build(full(t, given_args), BuildSettings(resolution=resolution, base_dir=base_dir))


def apply(m: np.ndarray, p) -> np.ndarray:
    return (m @ np.array([*p, 1.0]))[:3]


def as_trimesh(g: Geometry) -> trimesh.Trimesh:
    return trimesh.Trimesh(vertices=g.vertices, faces=g.triangles, process=False)


def face_normals(g: Geometry) -> np.ndarray:
    """Newell normals of every face (robust for polygons), unnormalised."""
    out = []
    for f in g.faces:
        p = g.vertices[list(f)]
        q = np.roll(p, -1, axis=0)
        out.append(np.cross(p, q).sum(axis=0) / 2.0)
    return np.array(out)


def centroids(g: Geometry) -> np.ndarray:
    return np.array([g.vertices[list(f)].mean(axis=0) for f in g.faces])


def assert_closed_outward(g: Geometry, volume: float, rel: float) -> None:
    tm = as_trimesh(g)
    assert tm.is_watertight
    assert tm.is_winding_consistent
    assert tm.volume == pytest.approx(volume, rel=rel)  # positive: the faces point outwards


# -- every type: documentation, signature, evaluation ---------------------------------------
def test_shipped_is_every_type_once_and_registers_cleanly():
    assert len(set(SHIPPED)) == len(SHIPPED)
    assert all(isinstance(c, type) and issubclass(c, SceneType) for c in SHIPPED)
    assert len(TYPES) == len(SHIPPED)
    assert set(SAMPLES) == {t.name for t in TYPES}
    assert REG.attributes["color"] is REG.attributes["colour"]


@pytest.mark.parametrize("module", ["charli.types", "charli.types.builtins", "charli.kernel.registry",
                                    "charli.motion.interpolation", "charli.types.operations"])
def test_each_module_imports_first_without_a_cycle(module):
    code = f"import {module}; import charli; print(len(charli.Registry.default().all_types()))"
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True)
    assert out.returncode == 0, out.stderr
    assert int(out.stdout) == len(TYPES)


@pytest.mark.parametrize("t", TYPES, ids=lambda t: t.name)
def test_documented_and_valid_signature(t: SceneType):
    assert t.doc() and len(t.doc().splitlines()) >= 2, "the docstring is the user documentation"
    assert t.name.isidentifier() and t.name.islower()
    assert all(a.isidentifier() for a in t.aliases)
    seen_optional = False
    for i, p in enumerate(t.params):
        assert p.kind in ("number", "point", "string", "model"), p
        if p.variadic:
            assert i == len(t.params) - 1 and p.minimum >= 1 and p.default is REQUIRED
        if p.default is REQUIRED:
            assert not seen_optional, "required parameters come first"
        else:
            seen_optional = True
            if p.kind == "number":
                assert isinstance(p.default, float)
                assert p.low is None or p.low <= p.default
                assert p.high is None or p.default <= p.high
        if p.low is not None and p.high is not None:
            assert p.low < p.high
        assert p.choices is None or p.kind == "string"
    assert len({p.name for p in t.params}) == len(t.params)
    if isinstance(t, Primitive):
        assert t.role in ("surface", "line", "camera", "light")
        assert not t.volatile
    if isinstance(t, Attribute):
        assert t.key in ("colour", "opacity", "shininess", "texture", "wireframe", "linewidth")


@pytest.mark.parametrize("t", [t for t in TYPES if SAMPLES[t.name] is not None], ids=lambda t: t.name)
def test_evaluates_with_sample_arguments(t: SceneType):
    args = full(t, SAMPLES[t.name])
    if isinstance(t, Transform):
        m1, m2 = t.matrix(args), t.matrix(args)
        assert m1.shape == (4, 4) and m1.dtype == np.float64 and np.isfinite(m1).all()
        assert np.array_equal(m1[3], [0, 0, 0, 1])
        m1[0, 0] = 99.0  # fresh arrays: changing one changes no other
        assert m2[0, 0] != 99.0 and t.matrix(args)[0, 0] != 99.0
    elif isinstance(t, Attribute):
        value = t.value(args)
        assert value is not None and not isinstance(value, np.ndarray)
    elif isinstance(t, Operation):
        state = MeshState.from_geometry(build("cube"))
        state.selection = 0
        t.apply(state, args)
        assert np.isfinite(state.vertices).all() and len(state.faces) >= 6
    else:
        g = t.build(args, SETTINGS)
        if t.role in ("camera", "light"):
            assert g is None
            return
        assert isinstance(g, Geometry)
        assert g.vertices.dtype == np.float64 and g.vertices.ndim == 2 and g.vertices.shape[1] == 3
        assert not g.vertices.flags.writeable
        polys = g.faces if t.role == "surface" else g.lines
        assert polys and not (g.lines if t.role == "surface" else g.faces)
        used = {i for poly in polys for i in poly}
        assert used == set(range(len(g.vertices))), "every vertex is used, every index is valid"
        assert all(type(i) is int for poly in polys for i in poly)


# -- transforms -----------------------------------------------------------------------------
def test_axis_rotations_follow_the_right_hand_rule():
    assert np.allclose(apply(mat("rotatez", 90.0), (1, 0, 0)), (0, 1, 0))
    assert np.allclose(apply(mat("rotatex", 90.0), (0, 1, 0)), (0, 0, 1))
    assert np.allclose(apply(mat("rotatey", 90.0), (0, 0, 1)), (1, 0, 0))
    assert np.allclose(apply(mat("rotatez", 30.0), (1, 0, 0)), (math.cos(math.pi / 6), 0.5, 0))
    assert np.allclose(apply(mat("rotatey", -90.0), (1, 0, 0)), (0, 0, 1))


def test_quarter_turns_are_exact():
    for name in ("rotatex", "rotatey", "rotatez"):
        for deg in (-450.0, -90.0, 0.0, 90.0, 180.0, 270.0, 360.0, 720.0):
            m = mat(name, deg)
            assert set(np.unique(m)) <= {-1.0, 0.0, 1.0}
        assert np.array_equal(mat(name, 360.0), np.eye(4))
    assert np.array_equal(mat("rotate", 90.0, (0.0, 0.0, 2.0)), mat("rotatez", 90.0))


def test_translate_and_scale():
    assert np.allclose(apply(mat("translate", 1.0, -2.0, 3.0), (1, 1, 1)), (2, -1, 4))
    for axis, name in enumerate(("translatex", "translatey", "translatez")):
        expected = np.zeros(3)
        expected[axis] = 2.5
        assert np.allclose(apply(mat(name, 2.5), (0, 0, 0)), expected)
    assert np.allclose(apply(mat("scale", 2.0, 3.0, -1.0), (1, 1, 1)), (2, 3, -1))
    assert np.allclose(mat("scalexyz", 0.7), mat("scale", 0.7, 0.7, 0.7))


def test_non_finite_angle_is_an_evaluation_error():
    with pytest.raises(CharliEvaluationError):
        mat("rotatex", math.inf)


finite = st.floats(-1e3, 1e3, allow_nan=False)
points = st.tuples(finite, finite, finite)


@hsettings(max_examples=200, deadline=None)
@given(st.floats(-720, 720), st.sampled_from([(1, 0, 0), (0, 1, 0), (0, 0, 1)]), st.floats(0.01, 100))
def test_rotate_about_an_axis_equals_the_axis_rotation(deg, axis, length):
    name = {(1, 0, 0): "rotatex", (0, 1, 0): "rotatey", (0, 0, 1): "rotatez"}[axis]
    scaled = tuple(length * float(a) for a in axis)
    assert np.allclose(mat("rotate", deg, scaled), mat(name, deg), atol=1e-12)


@hsettings(max_examples=200, deadline=None)
@given(st.floats(-720, 720), points)
def test_rotate_is_a_rotation_that_fixes_its_axis(deg, axis):
    n = np.linalg.norm(axis)
    assume(n > 1e-6)
    m = mat("rotate", deg, axis)
    r = m[:3, :3]
    assert np.allclose(r @ r.T, np.eye(3), atol=1e-9)
    assert np.linalg.det(r) == pytest.approx(1.0)
    assert np.allclose(r @ np.array(axis) / n, np.array(axis) / n, atol=1e-9)
    # counter-clockwise looking down the axis: (axis × u) is where u turns at +90
    u = np.cross(axis, (1.0, 0.0, 0.0) if abs(axis[0]) < 0.9 * n else (0.0, 1.0, 0.0))
    u /= np.linalg.norm(u)
    assert np.allclose(mat("rotate", 90.0, axis)[:3, :3] @ u, np.cross(np.array(axis) / n, u), atol=1e-9)


def test_rotate_zero_axis_is_an_error():
    with pytest.raises(CharliEvaluationError, match="rotate needs a non-zero axis"):
        mat("rotate", 30.0, (0.0, 0.0, 0.0))


def _check_lookat(eye, target):
    m = mat("lookat", eye, target)
    r = m[:3, :3]
    assert np.allclose(r @ r.T, np.eye(3), atol=1e-9) and np.linalg.det(r) == pytest.approx(1.0)
    assert np.allclose(m[:3, 3], eye)
    forward = apply(m, (0, 0, -1)) - np.array(eye)  # local −Z, in world coordinates
    to_target = np.array(target) - np.array(eye)
    assert np.allclose(forward, to_target / np.linalg.norm(to_target), atol=1e-9)
    up = r[:, 1]
    assert up[1] >= -1e-12, "upright: local +Y never points below the horizon"
    assert abs(r[1, 0]) < 1e-9, "no roll: local +X stays horizontal"


@hsettings(max_examples=200, deadline=None)
@given(points, points)
def test_lookat_is_rigid_and_faces_the_target(eye, target):
    assume(np.linalg.norm(np.subtract(eye, target)) > 1e-3)
    _check_lookat(eye, target)


def test_lookat_cases():
    m = mat("lookat", (0.0, 0.0, 5.0), (0.0, 0.0, 0.0))
    assert np.allclose(m, mat("translatez", 5.0))  # the default camera pose, moved back
    _check_lookat((0.0, 5.0, 0.0), (0.0, 0.0, 0.0))  # straight down
    _check_lookat((0.0, -5.0, 0.0), (0.0, 0.0, 0.0))  # straight up
    assert np.allclose(mat("lookat", (0.0, 5.0, 0.0), (0.0, 0.0, 0.0))[:3, 1], (0, 0, -1))
    with pytest.raises(CharliEvaluationError):
        mat("lookat", (1.0, 2.0, 3.0), (1.0, 2.0, 3.0))


def test_transforms_written_after_a_statement_compose_as_t_r_s():
    # cube(1) scale(1,2,1) rotatez(30) translatex(4): scale, then rotate, then translate
    s, r, t = mat("scale", 1.0, 2.0, 1.0), mat("rotatez", 30.0), mat("translatex", 4.0)
    p = np.array([0.5, 0.5, 0.5])
    stepwise = p * (1, 2, 1)
    c, sn = math.cos(math.radians(30)), math.sin(math.radians(30))
    stepwise = np.array([c * stepwise[0] - sn * stepwise[1], sn * stepwise[0] + c * stepwise[1], stepwise[2]])
    stepwise = stepwise + (4, 0, 0)
    assert np.allclose(apply(t @ r @ s, p), stepwise)
    assert not np.allclose(apply(s @ r @ t, p), stepwise)


# -- attributes -----------------------------------------------------------------------------
def test_attribute_values():
    assert REG.attributes["colour"].value((1.0, 0.5, 0.0)) == (1.0, 0.5, 0.0)
    assert REG.attributes["color"].key == REG.attributes["hsv"].key == "colour"
    assert REG.attributes["colour"].value((1.5, -0.2, 0.0)) == (1.5, -0.2, 0.0)  # not clamped
    assert REG.attributes["opacity"].value((0.25,)) == 0.25
    assert REG.attributes["shininess"].value((32.0,)) == 32.0
    tex = REG.attributes["texture"]
    assert tex.value(full(tex, ("wood.png",))) == ("wood.png", 1.0)
    assert tex.value(("wood.png", 4.0)) == ("wood.png", 4.0)
    wire = REG.attributes["wireframe"]
    assert wire.value(full(wire, ())) is True
    assert wire.value((0.0,)) is False and wire.value((0.3,)) is True


@hsettings(max_examples=300, deadline=None)
@given(st.floats(-720, 720), st.floats(0, 1), st.floats(0, 1))
def test_hsv_matches_colorsys(h, s, v):
    rgb = REG.attributes["hsv"].value((h, s, v))
    assert isinstance(rgb, tuple) and len(rgb) == 3
    assert np.allclose(rgb, colorsys.hsv_to_rgb((h % 360.0) / 360.0, s, v), atol=1e-9)


def test_hsv_primaries_and_wrap():
    hsv = REG.attributes["hsv"]
    assert np.allclose(hsv.value((0.0, 1.0, 1.0)), (1, 0, 0))
    assert np.allclose(hsv.value((120.0, 1.0, 1.0)), (0, 1, 0))
    assert np.allclose(hsv.value((240.0, 1.0, 1.0)), (0, 0, 1))
    assert np.allclose(hsv.value((360.0, 1.0, 1.0)), (1, 0, 0))
    assert np.allclose(hsv.value((-120.0, 1.0, 1.0)), (0, 0, 1))


# -- lines and polygons ---------------------------------------------------------------------
def test_line_polyline_polygon():
    g = build("line", (0.0, 0.0, 0.0), (1.0, 2.0, 3.0))
    assert g.lines == ((0, 1),) and np.array_equal(g.vertices, [[0, 0, 0], [1, 2, 3]])
    g = build("polyline", *SAMPLES["polyline"])
    assert g.lines == ((0, 1, 2),) and not g.faces
    g = build("polygon", *SAMPLES["polygon"])
    assert g.faces == ((0, 1, 2, 3),) and not g.lines
    assert np.allclose(face_normals(g)[0], (0, 0, 1))  # counter-clockwise seen from +Z
    assert REG.primitives["polyline"].params[-1].minimum == 2
    assert REG.primitives["polygon"].params[-1].minimum == 3


# -- solids ---------------------------------------------------------------------------------
@pytest.mark.parametrize("size", [1.0, 2.0, 0.5])
def test_cube(size):
    g = build("cube", size)
    assert g.vertices.shape == (8, 3) and len(g.faces) == 6 and all(len(f) == 4 for f in g.faces)
    assert np.allclose(g.vertices.min(axis=0), -size / 2) and np.allclose(g.vertices.max(axis=0), size / 2)
    normals = face_normals(g)
    unit = normals / np.linalg.norm(normals, axis=1, keepdims=True)
    assert np.allclose(np.abs(unit).sum(axis=1), 1.0), "each face is axis-aligned"
    assert np.allclose(unit, centroids(g) / (size / 2)), "each face points outwards"
    assert_closed_outward(g, size ** 3, rel=1e-12)


@pytest.mark.parametrize("resolution", [3, 4, 24, 7])
def test_sphere(resolution):
    g = build("sphere", 2.0, resolution=resolution)
    assert np.allclose(np.linalg.norm(g.vertices, axis=1), 2.0)
    n, rings = max(3, resolution), max(2, max(3, resolution) // 2)
    assert len(g.vertices) == 2 + n * (rings - 1)
    assert len(g.faces) == n * rings
    assert (np.einsum("ij,ij->i", face_normals(g), centroids(g)) > 0).all()
    tm = as_trimesh(g)
    assert tm.is_watertight and tm.is_winding_consistent and tm.volume > 0


def test_sphere_volume_at_high_resolution():
    assert_closed_outward(build("sphere", 1.5, resolution=256), 4 / 3 * math.pi * 1.5 ** 3, rel=1e-3)


def _ngon_area(r, n):
    return 0.5 * n * r * r * math.sin(2 * math.pi / n)


@pytest.mark.parametrize("resolution", [3, 24, 256])
def test_cylinder(resolution):
    r, h = 0.5, 5.0
    g = build("cylinder", r, h, resolution=resolution)
    assert np.allclose(g.vertices.min(axis=0)[1], -h / 2) and np.allclose(g.vertices.max(axis=0)[1], h / 2)
    assert np.allclose(np.hypot(g.vertices[:, 0], g.vertices[:, 2]), r)
    assert len(g.faces) == resolution + 2
    assert (np.einsum("ij,ij->i", face_normals(g), centroids(g)) > 0).all()
    assert_closed_outward(g, _ngon_area(r, resolution) * h, rel=1e-9)
    if resolution == 256:
        assert as_trimesh(g).volume == pytest.approx(math.pi * r * r * h, rel=1e-3)


@pytest.mark.parametrize("resolution", [3, 24, 256])
def test_cone(resolution):
    r, h = 1.0, 2.0
    g = build("cone", r, h, resolution=resolution)
    assert len(g.vertices) == resolution + 1
    assert np.allclose(g.vertices[-1], (0, h / 2, 0))
    assert np.allclose(g.vertices[:-1, 1], -h / 2)
    assert (np.einsum("ij,ij->i", face_normals(g), centroids(g)) > 0).all()
    assert_closed_outward(g, _ngon_area(r, resolution) * h / 3, rel=1e-9)
    if resolution == 256:
        assert as_trimesh(g).volume == pytest.approx(math.pi * r * r * h / 3, rel=1e-3)


@pytest.mark.parametrize("resolution", [6, 24, 256])
def test_torus(resolution):
    big, small = 1.0, 0.25
    g = build("torus", big, small, resolution=resolution)
    m = max(3, resolution // 2)
    assert len(g.vertices) == resolution * m and len(g.faces) == resolution * m
    assert np.allclose(g.vertices[:, 1].max(), small * max(math.sin(2 * math.pi * k / m) for k in range(m)))
    ring = np.hypot(g.vertices[:, 0], g.vertices[:, 2])
    assert np.allclose(np.hypot(ring - big, g.vertices[:, 1]), small)  # on the tube
    # outwards: away from the circle through the middle of the tube
    c = centroids(g)
    core = c * [1, 0, 1]
    core *= big / np.linalg.norm(core, axis=1, keepdims=True)
    assert (np.einsum("ij,ij->i", face_normals(g), c - core) > 0).all()
    tm = as_trimesh(g)
    assert tm.is_watertight and tm.is_winding_consistent and tm.volume > 0
    if resolution == 256:
        assert tm.volume == pytest.approx(2 * math.pi ** 2 * big * small ** 2, rel=2e-3)


def test_grid():
    g = build("grid", 4.0, 3.0, 0.5)
    assert len(g.faces) == 12 and all(len(f) == 4 for f in g.faces)
    assert len(g.vertices) == 5 * 4
    assert np.allclose(g.vertices.min(axis=0), (-1.0, 0, -0.75))
    assert np.allclose(g.vertices.max(axis=0), (1.0, 0, 0.75))
    normals = face_normals(g)
    assert np.allclose(normals / np.linalg.norm(normals, axis=1, keepdims=True), (0, 1, 0))
    assert np.allclose(np.linalg.norm(normals, axis=1), 0.25)  # each cell size × size
    tm = as_trimesh(g)
    assert tm.is_winding_consistent and len(tm.faces) == 24
    assert np.allclose(g.vertices[1] - g.vertices[0], (0.5, 0, 0))  # row-major from −X, −Z
    assert np.allclose(g.vertices[5] - g.vertices[0], (0, 0, 0.5))
    assert len(build("grid").faces) == 100
    assert len(build("grid", 2.6, 1.2).faces) == 3  # counts are rounded


@pytest.mark.parametrize("bad", [0.0, -3.0, math.inf, math.nan])
def test_grid_refuses_bad_counts(bad):
    with pytest.raises(CharliEvaluationError):
        build("grid", bad, 10.0)


def test_grid_refuses_huge_grids():
    with pytest.raises(CharliEvaluationError, match="limit"):
        build("grid", 1e5, 1e5)


def test_built_geometry_is_shared_safely():
    g = build("cube")
    with pytest.raises(ValueError):
        g.vertices[0, 0] = 5.0
    assert build("cube").vertices[0, 0] == -0.5


# -- mesh files -----------------------------------------------------------------------------
CUBE_OBJ = """# a unit cube, quads, with texture coordinates
v -0.5 -0.5 -0.5
v 0.5 -0.5 -0.5
v -0.5 0.5 -0.5
v 0.5 0.5 -0.5
v -0.5 -0.5 0.5
v 0.5 -0.5 0.5
v -0.5 0.5 0.5
v 0.5 0.5 0.5
vt 0 0
vt 1 0
vt 1 1
vt 0 1
f 6/1 2/2 4/3 8/4
f 1/1 5/2 7/3 3/4
f 7/1 8/2 4/3 3/4
f 1/1 2/2 6/3 5/4
f 5/1 6/2 8/3 7/4
f 2/1 1/2 3/3 4/4
"""


def test_mesh_reads_an_obj_relative_to_base_dir(tmp_path):
    (tmp_path / "models").mkdir()
    (tmp_path / "models" / "box.obj").write_text(CUBE_OBJ)
    g = build("mesh", "models/box.obj", base_dir=str(tmp_path))
    assert g.vertices.shape == (8, 3) and len(g.faces) == 6  # the file's quads stay quads
    assert all(len(f) == 4 for f in g.faces) and len(g.triangles) == 12
    assert np.allclose(g.vertices[1], (0.5, -0.5, -0.5))  # the file's vertex order
    assert_closed_outward(g, 1.0, rel=1e-12)
    absolute = build("mesh", str(tmp_path / "models" / "box.obj"), base_dir="/nonexistent")
    assert np.array_equal(absolute.vertices, g.vertices)


def test_mesh_welds_a_triangle_soup(tmp_path):
    trimesh.creation.box().export(tmp_path / "box.stl")
    g = build("mesh", "box.stl", base_dir=str(tmp_path))
    assert g.vertices.shape == (8, 3)
    assert_closed_outward(g, 1.0, rel=1e-9)


@pytest.mark.parametrize("name, text", [("missing.obj", None), ("empty.obj", ""),
                                        ("words.obj", "this is not a mesh\n"),
                                        ("bad.xyz", "1 2\n"), ("folder", "dir")])
def test_mesh_unreadable_files_are_file_errors(tmp_path, name, text):
    if text == "dir":
        (tmp_path / name).mkdir()
    elif text is not None:
        (tmp_path / name).write_text(text)
    with pytest.raises(CharliFileError, match="cannot read mesh"):
        build("mesh", name, base_dir=str(tmp_path))
