"""glTF export: nodes, shared meshes, materials, and animation channels that match the kernel."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest

pygltflib = pytest.importorskip("pygltflib")

import charli  # noqa: E402
from charli.colour import linear_to_srgb, srgb_to_linear  # noqa: E402
from charli.export import export  # noqa: E402
from charli.export.gltf import roughness  # noqa: E402
from charli.export.sampling import animation_frames, realise, walk  # noqa: E402

from export_helpers import (accessor, animated, by_path, holder, kernel_worlds, load, local_matrix,  # noqa: E402
                            world_points, worlds)

THESIS = Path(__file__).resolve().parents[2] / "examples" / "thesis"


def thesis(name: str):
    return charli.load(THESIS / f"{name}.charli")


def check_frames(g, k, frames, atol=1e-5):
    """At each frame time, every drawn primitive of the kernel is a visible glTF node with the same
    world-space points, and nothing else is visible."""
    for f in frames:
        r = realise(k, f)
        listed = world_points(g, f / k.fps)
        visible = [p for _, p in listed]
        pts = dict(listed)
        expected = []
        for e in walk(r):
            if e.record is None or e.record.geometry is None or not len(e.record.geometry.vertices):
                continue
            m = r.world[e.index]
            expected.append((e.path, np.asarray(e.record.geometry.vertices) @ m[:3, :3].T + m[:3, 3]))
        assert len(visible) == len(expected), f"frame {f}"
        for path, v in expected:
            got = pts.get(path)
            if got is not None and got.shape == v.shape and np.allclose(got, v, atol=atol):
                continue
            # a node whose path differs from its first frame's (an `if` spliced a sibling in before it)
            assert any(p.shape == v.shape and np.allclose(p, v, atol=atol) for p in visible), (path, f)


@pytest.mark.parametrize("name", ["body_fixed", "tree", "h", "two_lines", "colours", "h_animated"])
def test_conformance_examples_match_the_kernel(tmp_path, name):
    k = thesis(name)
    out = tmp_path / f"{name}.glb"
    assert export(k, out) == [str(out)]
    g = load(out)
    frames = animation_frames(k)
    check_frames(g, k, sorted({frames[0], frames[len(frames) // 2], frames[-1]}))
    # every primitive's node sits under its instance path's nodes, named by the steps
    r = k.goto_frame(0)
    nodes = by_path(g)
    for e in walk(r):
        i = nodes[e.path]
        assert g.nodes[i].name == e.path.rsplit("/", 1)[-1]


def test_body_hierarchy_and_shared_meshes(tmp_path):
    k = thesis("body_fixed")
    export(k, tmp_path / "body.glb")
    g = load(tmp_path / "body.glb")
    nodes = by_path(g)
    for path in ("body", "body/upper_body", "body/upper_body/arm", "body/upper_body/arm#2",
                 "body/upper_body/arm#2/lower_arm", "body/lower_body/leg#2/lower_leg"):
        assert path in nodes
    arm2 = g.nodes[nodes["body/upper_body/arm#2"]]
    assert arm2.name == "arm#2"
    assert nodes["body/upper_body/arm#2/lower_arm"] in arm2.children
    assert arm2.translation == pytest.approx([0.65, 2.0, 0.0])  # the instance's own translate
    assert g.scenes[g.scene].nodes == [nodes["body"]]
    # 15 cubes drawn with two geometries (cube(1) and cube(0.5)) and one material: two meshes
    cubes = [n for n in g.nodes if n.mesh is not None]
    assert len(cubes) == 15
    assert len(g.meshes) == 2 and len(g.materials) == 1
    assert not g.animations
    # the product of the local matrices is the kernel's world matrix
    r = k.goto_frame(0)
    w = worlds(g)
    for path, m in kernel_worlds(r).items():
        np.testing.assert_allclose(w[nodes[path]], m, atol=1e-6)


def test_the_h_fractal_shares_one_line_mesh(tmp_path):
    export(thesis("h"), tmp_path / "h.glb")
    g = load(tmp_path / "h.glb")
    lines = [n for n in g.nodes if n.mesh is not None]
    assert len(lines) == 31
    assert len(g.meshes) == 1
    prim = g.meshes[0].primitives[0]
    assert prim.mode == 1  # LINES
    mat = g.materials[prim.material]
    assert "KHR_materials_unlit" in mat.extensions
    assert "KHR_materials_unlit" in g.extensionsUsed


def test_two_lines_rotation_channel_matches_the_kernel(tmp_path):
    k = thesis("two_lines")
    export(k, tmp_path / "two.glb")
    g = load(tmp_path / "two.glb")
    nodes = by_path(g)
    anim = g.animations[0]
    targets = {(c.target.node, c.target.path): anim.samplers[c.sampler] for c in anim.channels}
    first, second = nodes["thing/line"], nodes["thing/line#2"]
    assert set(targets) == {(first, "rotation"), (second, "rotation")}
    sampler = targets[(first, "rotation")]
    assert sampler.interpolation == "LINEAR"  # ease, sampled every frame
    times = accessor(g, sampler.input)[:, 0]
    np.testing.assert_allclose(times, np.arange(49) / 24, atol=1e-6)  # frames 0 to 48: 2 s at 24 fps
    for t in (1.0, 0.5, 2.0, 37 / 24):
        r = k.goto_time(t)
        local = {e.path: e.local for e in walk(r)}
        anim_values, _ = animated(g, t)
        for path, i in (("thing/line", first), ("thing/line#2", second)):
            got = local_matrix(g.nodes[i], anim_values.get(i))
            np.testing.assert_allclose(got, local[path], atol=1e-6)
        # the angle itself: rotatex(same + opposite) for the first line
        q = anim_values[first]["rotation"]
        angle = math.degrees(2 * math.atan2(q[0], q[3]))
        expected = math.degrees(math.atan2(local["thing/line"][2, 1], local["thing/line"][1, 1]))
        assert angle == pytest.approx(expected, abs=1e-4)
    # between frames the channel interpolates the frames: close to the kernel's curve
    t = 0.51
    r = k.goto_time(t)
    local = {e.path: e.local for e in walk(r)}
    anim_values, _ = animated(g, t)
    np.testing.assert_allclose(local_matrix(g.nodes[first], anim_values[first]), local["thing/line"], atol=2e-3)


def test_h_animated_every_level_moves(tmp_path):
    k = thesis("h_animated")
    export(k, tmp_path / "h.glb")
    g = load(tmp_path / "h.glb")
    paths = {c.target.path for c in g.animations[0].channels}
    assert paths == {"rotation", "scale"}  # rotatey(angle), scalexyz(shrink)
    check_frames(g, k, [0, 13, 48, 71, 96])


def test_animated_colour_as_a_material_switch_in_linear_light(tmp_path):
    """Blender 3.4 ignores KHR_animation_pointer: an animated colour is a child per colour step, each
    with its own material (linear values), shown at its frames by a STEP scale keyed at changes."""
    k = thesis("colours")
    export(k, tmp_path / "c.gltf")
    g = load(tmp_path / "c.gltf")
    assert g.buffers[0].uri.startswith("data:application/octet-stream;base64,")
    assert "KHR_animation_pointer" not in (g.extensionsUsed or [])
    looks = [i for i, n in enumerate(g.nodes) if ":look" in (n.name or "")]
    frames = animation_frames(k)
    assert 2 < len(looks) <= len(frames)
    for t in (0.0, 2.5, 5.0, 10.0):
        shown = [i for i in looks if abs(np.linalg.det(worlds(g, t)[i][:3, :3])) > 1e-12]
        assert len(shown) == 1
        material = g.materials[g.meshes[g.nodes[shown[0]].mesh].primitives[0].material]
        r = k.goto_time(t)
        srgb = [a["colour"] for _, _, a in r.primitives()][1]
        shown_srgb = linear_to_srgb(np.asarray(material.pbrMetallicRoughness.baseColorFactor[:3]))
        assert np.abs(shown_srgb - np.asarray(srgb)).max() <= 1 / 255  # the step's colour
    # the keys of each switch: at most three (hidden, shown, hidden again), not one a frame
    anim = g.animations[0]
    for ch in anim.channels:
        assert accessor(g, anim.samplers[ch.sampler].input).shape[0] <= 3
    # the constant colour is a material of its own, in linear light
    constant = g.materials[g.meshes[g.nodes[by_path(g)["thing/cube"]].mesh].primitives[0].material]
    assert constant.pbrMetallicRoughness.baseColorFactor == pytest.approx([*srgb_to_linear([0.4] * 3), 1.0])
    check_frames(g, k, [0, 30, 120, 240])


def test_step_interpolation_gives_step_samplers(tmp_path):
    k = charli.loads("var x; x = {0 at 0 sec step 2 at 0.5 sec step 5 at 1 sec};\n"
                     "cube(1) translatex(x) rotatey({0 at 0 sec linear 90 at 1 sec});\n"
                     "sphere(1) translatey(frame / 24);")
    export(k, tmp_path / "s.glb")
    g = load(tmp_path / "s.glb")
    anim = g.animations[0]
    kinds = {(g.nodes[c.target.node].name, c.target.path): anim.samplers[c.sampler].interpolation
             for c in anim.channels}
    # the cube's matrix reads a linear track too: LINEAR; the sphere's reads only `frame`: STEP
    assert kinds == {("cube", "translation"): "LINEAR", ("cube", "rotation"): "LINEAR",
                     ("sphere", "translation"): "STEP"}
    k2 = charli.loads("def a(p) cube(1) translatex(p); end; a({0 at 0 sec step 2 at 0.5 sec step 5 at 1 sec});")
    export(k2, tmp_path / "s2.glb")
    g2 = load(tmp_path / "s2.glb")
    anim = g2.animations[0]
    assert [anim.samplers[c.sampler].interpolation for c in anim.channels] == ["STEP"]
    check_frames(g2, k2, range(0, 25))
    # a STEP channel holds a frame's value until the next frame
    r = k2.goto_frame(12)
    hold = kernel_worlds(r)["a/cube"]
    assert worlds(g2, 12.6 / 24)[holder(g2, by_path(g2)["a/cube"])] == pytest.approx(hold, abs=1e-6)


def test_shape_changes_with_a_fixed_topology_are_morph_targets(tmp_path):
    k = charli.loads("cube({1 at 0 sec linear 2 at 1 sec}) colour({0 at 0 sec linear 1 at 1 sec}, 0, 0);")
    export(k, tmp_path / "m.glb")
    g = load(tmp_path / "m.glb")
    (mesh,) = g.meshes
    prim = mesh.primitives[0]
    assert len(prim.targets) == 24  # frames 1 to 24 are other shapes than frame 0's
    anim = g.animations[0]
    paths = {c.target.path for c in anim.channels}
    assert paths == {"weights", "pointer"}
    check_frames(g, k, range(0, 25), atol=1e-6)


def test_topology_changes_are_baked_per_shape(tmp_path):
    k = charli.loads("grid({2 at 0 sec linear 4 at 1 sec}, 2, 1) translatex(time);")
    export(k, tmp_path / "b.glb")
    g = load(tmp_path / "b.glb")
    shapes = [n for n in g.nodes if ":shape" in (n.name or "")]
    assert len(shapes) == 3  # nx = 2, 3, 4
    anim = g.animations[0]
    scale = [anim.samplers[c.sampler] for c in anim.channels
             if c.target.path == "scale" and ":shape" in (g.nodes[c.target.node].name or "")]
    assert len(scale) == 3 and all(s.interpolation == "STEP" for s in scale)
    check_frames(g, k, range(0, 25))


def test_structure_changes_hide_what_comes_and_goes(tmp_path):
    k = charli.loads("def a cube(1); end;\nif time > 0.5 a; else cylinder(1, 1); end;\n"
                     "a scale(1, 1 + time, 1) rotatez(30 * time) translatex({0 at 0 sec linear 1 at 1 sec});")
    export(k, tmp_path / "i.glb")
    g = load(tmp_path / "i.glb")
    check_frames(g, k, range(0, 25))
    # the moving instance keeps its own node (its path is `a` first, then `a#2`)
    anim = g.animations[0]
    moving = {c.target.node for c in anim.channels if c.target.path == "translation"}
    assert len(moving) == 1


def test_a_moving_shear_is_split_into_two_nodes(tmp_path):
    k = charli.loads("cube(1) scale(1, {1 at 0 sec linear 3 at 1 sec}, 1) rotatez({0 at 0 sec linear 90 at 1 sec})"
                     " scale(2, 1, 1);")
    export(k, tmp_path / "sh.glb")
    g = load(tmp_path / "sh.glb")
    assert any((n.name or "").endswith(":shear") for n in g.nodes)
    assert all(n.matrix is None for n in g.nodes)
    check_frames(g, k, range(0, 25))


def test_materials_cameras_and_lights(tmp_path):
    k = charli.loads("camera({30 at 0 sec linear 60 at 1 sec}) translatez(5);\n"
                     "pointlight(2) colour(1, 0, 0) translatey(3); dirlight(0.5); ambient(0.3);\n"
                     "cube(1) colour(0.2, 0.4, 0.6) opacity(0.5) shininess(30);\n"
                     "sphere(1) wireframe(1) translatex(3);")
    export(k, tmp_path / "l.glb")
    g = load(tmp_path / "l.glb")
    (cam,) = g.cameras
    assert cam.type == "perspective" and cam.perspective.yfov == pytest.approx(math.radians(30))
    _, pointers = animated(g, 1.0)
    assert pointers["/cameras/0/perspective/yfov"] == pytest.approx([math.radians(60)], abs=1e-6)
    lights = g.extensions["KHR_lights_punctual"]["lights"]
    # photometric units (see charli.export.sampling.LUX_PER_INTENSITY): lux, and candela at the
    # light's distance from the middle of the scene (here 3 from the point light)
    lux = 683 * math.pi
    middle = (-0.5 + 4.0) / 2  # the scene spans x = -0.5 (the cube) to 4 (the sphere), y and z about 0
    d2 = middle ** 2 + 3.0 ** 2
    assert [(x["type"], x["color"]) for x in lights] == [("point", [1.0, 0.0, 0.0]), ("directional", [1.0, 1.0, 1.0])]
    assert lights[0]["intensity"] == pytest.approx(2.0 * lux * d2)
    assert lights[1]["intensity"] == pytest.approx(0.5 * lux)
    nodes = by_path(g)
    assert g.nodes[nodes["pointlight"]].extensions == {"KHR_lights_punctual": {"light": 0}}
    assert g.nodes[nodes["pointlight"]].translation == [0.0, 3.0, 0.0]
    assert g.nodes[nodes["ambient"]].extras["ambient"] == pytest.approx(0.3)
    cube = g.meshes[g.nodes[nodes["cube"]].mesh].primitives[0]
    mat = g.materials[cube.material]
    # glTF colours are linear (the script's are sRGB: IEC 61966-2-1's curve)
    assert mat.pbrMetallicRoughness.baseColorFactor == pytest.approx([*srgb_to_linear([0.2, 0.4, 0.6]), 0.5])
    assert mat.pbrMetallicRoughness.baseColorFactor[0] == pytest.approx(0.0331048, abs=1e-6)
    assert mat.pbrMetallicRoughness.metallicFactor == 0
    assert mat.pbrMetallicRoughness.roughnessFactor == pytest.approx((2 / 32) ** 0.25)
    assert mat.alphaMode == "BLEND" and mat.doubleSided
    sphere = g.meshes[g.nodes[nodes["sphere"]].mesh].primitives[0]
    assert sphere.mode == 1  # wireframe: its edges as lines
    assert roughness(None) == 1.0 and roughness(0) == 1.0 and roughness(128) < 0.4


def test_glb_and_gltf_hold_the_same_document(tmp_path):
    k = thesis("h_animated")
    export(k, tmp_path / "a.glb", frames=range(10, 20))
    export(k, tmp_path / "a.gltf", frames=range(10, 20))
    a, b = load(tmp_path / "a.glb"), load(tmp_path / "a.gltf")
    assert [n.name for n in a.nodes] == [n.name for n in b.nodes]
    ch = a.animations[0].channels[0]
    times = accessor(a, a.animations[0].samplers[ch.sampler].input)[:, 0]
    np.testing.assert_allclose(times, np.arange(10, 20) / 24, atol=1e-6)  # the kernel's times
    np.testing.assert_allclose(accessor(a, 5), accessor(b, 5))


def test_a_static_shear_is_two_nodes_too(tmp_path):
    # glTF requires a node's matrix to be decomposable to TRS: no `matrix` is ever written
    k = charli.loads("def a cube(1) translatex(1); end;\ncube(1) rotatez(30) scale(2, 1, 1);\n"
                     "a rotatex(20) scale(1, 3, 1);")
    export(k, tmp_path / "s.glb")
    g = load(tmp_path / "s.glb")
    assert [n.name for n in g.nodes] == ["cube", "cube:shear", "a", "a:shear", "cube"]
    assert all(n.matrix is None for n in g.nodes)
    check_frames(g, k, [0], atol=1e-9)


BLOBS = ("blob(<0, 0, 0>, 1, 1) translatex(0.5);\n"
         "blob(<1, 0, 0>, 1, 1) translatey({0 at 0 sec linear 1 at 1 sec});\n"
         "sphere(1) cast to mesh translatez(3);")


def test_blobs_are_blended_as_the_renderers_draw_them(tmp_path):
    k = charli.loads(BLOBS)
    export(k, tmp_path / "b.glb", frames=range(0, 3))
    g = load(tmp_path / "b.glb")
    check_frames(g, k, range(0, 3))
    r = realise(k, 0)
    assert [p.name for p in r.prims] == ["mesh", "mesh"]  # one blended surface, and the sphere


def test_animated_lines_grow_linearly_with_the_frames(tmp_path):
    """A moving line is a node per segment with TRS keys: whip's glTF grows with the frame count
    (at 289 frames well under 1 MB), and every segment is where the kernel puts it."""
    whip = Path(__file__).resolve().parents[2] / "examples" / "motion" / "whip.charli"
    sizes = {}
    for n in (73, 289):
        k = charli.load(whip)
        out = tmp_path / f"whip{n}.glb"
        export(k, out, frames=range(0, n))
        sizes[n] = out.stat().st_size
    assert sizes[289] <= 1_000_000
    assert sizes[289] / sizes[73] < 4.2  # (4 times the frames; a fixed part besides)
    g = load(tmp_path / "whip289.glb")
    assert any(":segment" in (n.name or "") for n in g.nodes)
    assert not any(p.targets for m in g.meshes for p in m.primitives)  # no morph targets
    check_frames(g, charli.load(whip), [0, 40, 150, 288])
