"""USD export, read back with usd-core: the kernel's values at sampled times."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest

pxr = pytest.importorskip("pxr")
from pxr import Gf, Usd, UsdGeom, UsdLux  # noqa: E402

import charli  # noqa: E402
from charli.colour import srgb_to_linear  # noqa: E402
from charli.export import export  # noqa: E402
from charli.export.sampling import LUX_PER_INTENSITY, animation_frames, realise, walk  # noqa: E402
from charli.export.usd import identifier  # noqa: E402

THESIS = Path(__file__).resolve().parents[2] / "examples" / "thesis"


def thesis(name: str):
    return charli.load(THESIS / f"{name}.charli")


def world(prim, code) -> np.ndarray:
    """A prim's world matrix at a time code, as a column-vector matrix."""
    return np.array(UsdGeom.Xformable(prim).ComputeLocalToWorldTransform(code)).T


def gprims(stage, code):
    """(charli path, prim) of the visible geometry at a time code."""
    out = []
    for p in stage.Traverse():
        if p.IsA(UsdGeom.Gprim) and UsdGeom.Imageable(p).ComputeVisibility(code) != UsdGeom.Tokens.invisible:
            out.append((p.GetCustomDataByKey("charliPath"), p))
    return out


def check_frames(stage, k, frames, atol=1e-6):
    for f in frames:
        r = realise(k, f)
        visible = gprims(stage, f)
        drawn = [e for e in walk(r) if e.record is not None and e.record.geometry is not None
                 and len(e.record.geometry.vertices)]
        assert len(visible) == len(drawn), f"frame {f}"
        for e in drawn:
            m = r.world[e.index]
            v = np.asarray(e.record.geometry.vertices)
            ok = False
            for path, p in sorted(visible, key=lambda x: x[0] != e.path):
                if p.IsA(UsdGeom.Mesh):
                    pts = np.array(UsdGeom.Mesh(p).GetPointsAttr().Get(f))
                    if pts.shape != v.shape or not np.allclose(pts, v, atol=atol):
                        continue
                if np.allclose(world(p, f), m, atol=atol):
                    ok = True
                    break
            assert ok, (e.path, f)


@pytest.mark.parametrize("name", ["body_fixed", "tree", "h", "two_lines", "colours", "h_animated"])
def test_conformance_examples_match_the_kernel(tmp_path, name):
    k = thesis(name)
    out = tmp_path / f"{name}.usdc"
    assert export(k, out) == [str(out)]
    stage = Usd.Stage.Open(str(out))
    frames = animation_frames(k)
    assert stage.GetStartTimeCode() == frames[0] and stage.GetEndTimeCode() == frames[-1]
    check_frames(stage, k, sorted({frames[0], frames[len(frames) // 2], frames[-1]}))


def test_stage_settings_and_hierarchy(tmp_path):
    k = thesis("body_fixed")
    export(k, tmp_path / "body.usda", fps=30)
    stage = Usd.Stage.Open(str(tmp_path / "body.usda"))
    assert stage.GetTimeCodesPerSecond() == 30 and stage.GetFramesPerSecond() == 30
    assert UsdGeom.GetStageUpAxis(stage) == UsdGeom.Tokens.y
    assert stage.GetDefaultPrim().GetPath() == "/World"
    arm = stage.GetPrimAtPath("/World/body/upper_body/arm_2/lower_arm")
    assert arm.IsValid() and arm.IsA(UsdGeom.Xform)
    assert arm.GetCustomDataByKey("charliPath") == "body/upper_body/arm#2/lower_arm"
    meshes = [p for p in stage.Traverse() if p.IsA(UsdGeom.Mesh)]
    assert len(meshes) == 15
    cube = UsdGeom.Mesh(meshes[0])
    assert list(cube.GetFaceVertexCountsAttr().Get()) == [4] * 6
    assert cube.GetSubdivisionSchemeAttr().Get() == UsdGeom.Tokens.none
    # USD's colours are linear: the default 0.8 grey (sRGB) is 0.6038 in linear light
    assert list(cube.GetDisplayColorAttr().Get()) == [Gf.Vec3f(*srgb_to_linear([0.8] * 3))]
    assert identifier("arm#2") == "arm_2" and identifier("2d") == "_2d"


def test_a_transform_at_a_sampled_time_is_the_kernel_s(tmp_path):
    k = thesis("two_lines")
    export(k, tmp_path / "two.usda")
    stage = Usd.Stage.Open(str(tmp_path / "two.usda"))
    line = stage.GetPrimAtPath("/World/thing/line")
    assert line.IsA(UsdGeom.BasisCurves)
    op = UsdGeom.Xformable(line).GetOrderedXformOps()[0]
    assert op.GetOpType() == UsdGeom.XformOp.TypeTransform
    assert len(op.GetAttr().GetTimeSamples()) == 49
    for t in (0.0, 0.5, 1.0, 2.0):
        r = k.goto_time(t)
        expected = {e.path: r.world[e.index] for e in walk(r) if e.record is not None}
        np.testing.assert_allclose(world(line, t * 24), expected["thing/line"], atol=1e-9)
        np.testing.assert_allclose(world(stage.GetPrimAtPath("/World/thing/line_2"), t * 24),
                                   expected["thing/line#2"], atol=1e-9)


def test_points_and_colours_are_time_sampled(tmp_path):
    k = charli.loads("cube({1 at 0 sec linear 2 at 1 sec}) colour({0 at 0 sec linear 1 at 1 sec}, 0, 0) "
                     "opacity(0.5);")
    export(k, tmp_path / "m.usda")
    stage = Usd.Stage.Open(str(tmp_path / "m.usda"))
    mesh = UsdGeom.Mesh(stage.GetPrimAtPath("/World/cube"))
    for f in (0, 6, 12, 24):
        r = k.goto_frame(f)
        (rec, _, attrs), = r.primitives()
        np.testing.assert_allclose(np.array(mesh.GetPointsAttr().Get(f)), rec.vertices, atol=1e-6)
        assert tuple(mesh.GetDisplayColorAttr().Get(f)[0]) == pytest.approx(srgb_to_linear(attrs["colour"]), abs=1e-6)
    assert list(mesh.GetDisplayOpacityAttr().Get()) == [0.5]
    # between frames USD interpolates the samples linearly: a linear size is exact there too
    r = k.goto_time(0.51)
    np.testing.assert_allclose(np.array(mesh.GetPointsAttr().Get(0.51 * 24)), r.prims[0].vertices, atol=1e-6)


def test_structure_changes_are_visibility_samples(tmp_path):
    k = charli.loads("if time > 0.5 cube(1) translatex(3); end; sphere(1) translatey(time);")
    export(k, tmp_path / "i.usda", frames=range(0, 25))
    stage = Usd.Stage.Open(str(tmp_path / "i.usda"))
    cube = UsdGeom.Imageable(stage.GetPrimAtPath("/World/cube"))
    assert cube.ComputeVisibility(6) == UsdGeom.Tokens.invisible
    assert cube.ComputeVisibility(18) == UsdGeom.Tokens.inherited
    check_frames(stage, k, range(0, 25))


def test_cameras_and_lights(tmp_path):
    k = charli.loads("camera({30 at 0 sec linear 60 at 1 sec}) translatez(5);\n"
                     "pointlight(2) colour(1, 0, 0) translatey(3); dirlight(0.5); ambient(0.3); cube(1);")
    export(k, tmp_path / "c.usda", aspect=2.0)
    stage = Usd.Stage.Open(str(tmp_path / "c.usda"))
    cam = UsdGeom.Camera(stage.GetPrimAtPath("/World/camera"))
    for f, fov in ((0, 30), (24, 60), (12, 45)):
        gf = cam.GetCamera(f)
        assert gf.GetFieldOfView(Gf.Camera.FOVVertical) == pytest.approx(fov, abs=1e-4)
        assert gf.aspectRatio == pytest.approx(2.0)
    np.testing.assert_allclose(world(cam.GetPrim(), 0)[:3, 3], [0, 0, 5])
    # UsdLux units (charli.export.usd): luminance times 2^exposure; a point light 4π·I·d² with d its
    # distance (3) from the middle of the scene (the cube at the origin), a distant light π·I
    point = UsdLux.SphereLight(stage.GetPrimAtPath("/World/pointlight"))
    assert emitted(point) == pytest.approx(4 * math.pi * 2 * 3.0 ** 2, rel=1e-6)
    assert point.GetNormalizeAttr().Get()
    assert tuple(point.GetColorAttr().Get()) == (1, 0, 0) and point.GetTreatAsPointAttr().Get()
    dirlight = UsdLux.DistantLight(stage.GetPrimAtPath("/World/dirlight"))
    assert emitted(dirlight) == pytest.approx(math.pi * 0.5, rel=1e-6)
    ambient = UsdLux.DomeLight(stage.GetPrimAtPath("/World/ambient"))
    assert emitted(ambient) == pytest.approx(0.3, rel=1e-6)
    # `intensity` alone is Blender 3.x's watts (its importer reads no exposure): the glTF export's
    # candela and lux through Blender's conversion, W = cd·4π/683 and sun W/m² = lux/683
    candela, lux = LUX_PER_INTENSITY * 2 * 3.0 ** 2, LUX_PER_INTENSITY * 0.5
    assert point.GetIntensityAttr().Get() == pytest.approx(candela * 4 * math.pi / 683, rel=1e-6)
    assert point.GetIntensityAttr().Get() == pytest.approx(4 * math.pi ** 2 * 2 * 3.0 ** 2, rel=1e-6)
    assert point.GetExposureAttr().Get() == pytest.approx(-math.log2(math.pi), rel=1e-6)
    assert dirlight.GetIntensityAttr().Get() == pytest.approx(lux / 683, rel=1e-6)
    assert dirlight.GetExposureAttr().Get() == 0
    assert ambient.GetIntensityAttr().Get() == pytest.approx(0.3) and ambient.GetExposureAttr().Get() == 0


def emitted(light, code=Usd.TimeCode.Default()) -> float:
    """A UsdLux light's value as the spec defines it: intensity times 2^exposure."""
    return light.GetIntensityAttr().Get(code) * 2 ** light.GetExposureAttr().Get(code)


def test_animated_light_intensities_keep_one_exposure(tmp_path):
    """An animated intensity is samples of `intensity` under one constant `exposure`: every frame's
    intensity·2^exposure is UsdLux's value, and `intensity` alone Blender 3.x's watts, at every frame."""
    k = charli.loads("pointlight({0.5 at 0 sec linear 3 at 1 sec}) translatey(2);\n"
                     "dirlight({2 at 0 sec linear 0.25 at 1 sec}); cube(1);")
    export(k, tmp_path / "a.usda", frames=range(0, 25))
    stage = Usd.Stage.Open(str(tmp_path / "a.usda"))
    point = UsdLux.SphereLight(stage.GetPrimAtPath("/World/pointlight"))
    dirlight = UsdLux.DistantLight(stage.GetPrimAtPath("/World/dirlight"))
    for light in (point, dirlight):
        assert light.GetIntensityAttr().GetNumTimeSamples() >= 2
        assert light.GetExposureAttr().GetNumTimeSamples() == 0
    for f in (0, 6, 12, 24):
        i_point, i_dir = 0.5 + 2.5 * f / 24, 2 - 1.75 * f / 24
        assert emitted(point, f) == pytest.approx(4 * math.pi * i_point * 2.0 ** 2, rel=1e-6)
        assert point.GetIntensityAttr().Get(f) == pytest.approx(4 * math.pi ** 2 * i_point * 2.0 ** 2, rel=1e-6)
        assert emitted(dirlight, f) == pytest.approx(math.pi * i_dir, rel=1e-6)
        assert dirlight.GetIntensityAttr().Get(f) == pytest.approx(math.pi * i_dir, rel=1e-6)


def test_lines_are_curves_of_a_constant_world_width(tmp_path):
    k = thesis("h")
    export(k, tmp_path / "h.usd")
    stage = Usd.Stage.Open(str(tmp_path / "h.usd"))
    curves = [UsdGeom.BasisCurves(p) for p in stage.Traverse() if p.IsA(UsdGeom.BasisCurves)]
    assert len(curves) == 31
    widths = []
    for c in curves:
        assert c.GetTypeAttr().Get() == UsdGeom.Tokens.linear
        assert list(c.GetCurveVertexCountsAttr().Get()) == [2]
        m = world(c.GetPrim(), 0)
        widths.append(c.GetWidthsAttr().Get()[0] * abs(np.linalg.det(m[:3, :3])) ** (1 / 3))
    assert max(widths) == pytest.approx(min(widths), rel=1e-5)
    assert not math.isnan(widths[0])


def test_blobs_are_blended_as_the_renderers_draw_them(tmp_path):
    k = charli.loads("blob(<0, 0, 0>, 1, 1) translatex(0.5);\n"
                     "blob(<1, 0, 0>, 1, 1) translatey({0 at 0 sec linear 1 at 1 sec});")
    export(k, tmp_path / "b.usda", frames=range(0, 3))
    stage = Usd.Stage.Open(str(tmp_path / "b.usda"))
    check_frames(stage, k, range(0, 3))


def test_a_mesh_files_polygons_and_vertex_colours_reach_usd(tmp_path):
    """USD keeps the polygons of a mesh file (a quad floor and walls, a roof of triangles) and its
    vertex colours, in linear light, as a vertex displayColor."""
    house = Path(__file__).resolve().parents[2] / "examples" / "modelling" / "assets" / "house.obj"
    k = charli.loads(f'mesh("{house}");')
    export(k, tmp_path / "h.usda")
    stage = Usd.Stage.Open(str(tmp_path / "h.usda"))
    mesh = UsdGeom.Mesh(stage.GetPrimAtPath("/World/mesh"))
    assert list(mesh.GetFaceVertexCountsAttr().Get()) == [4] * 5 + [3] * 4
    colour = mesh.GetDisplayColorPrimvar()
    assert colour.GetInterpolation() == UsdGeom.Tokens.vertex
    (rec, _, _), = k.realisation.primitives()
    np.testing.assert_allclose(np.array(colour.Get()), srgb_to_linear(rec.geometry.colours[:, :3]), atol=1e-6)
