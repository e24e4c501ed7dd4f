"""mesh("file"): OBJ, PLY, OFF, STL and glTF read with their polygons and vertex colours, cached,
relative to the script, with positioned errors; a .glb's node hierarchy included as a model."""

from __future__ import annotations

import struct
from pathlib import Path

import numpy as np
import pytest
import trimesh

import charli
from charli.types.meshfiles import read_mesh

QUAD_OBJ = """# a quad and a triangle, with vertex colours
v 0 0 0 1 0 0
v 1 0 0 0 1 0
v 1 0 1 0 0 1
v 0 0 1 1 1 1
v 2 0 0 0.5 0.5 0.5
f 1 4 3 2
f 2/1/1 3/1/1 -1/1/1
"""

MIXED_FACES = ((0, 3, 2, 1), (1, 2, 4))
CORNERS = [(0, 0, 0), (1, 0, 0), (1, 0, 1), (0, 0, 1), (2, 0, 0)]


def ply_ascii() -> bytes:
    lines = ["ply", "format ascii 1.0", "element vertex 5", "property float x", "property float y",
             "property float z", "property uchar red", "property uchar green", "property uchar blue",
             "element face 2", "property list uchar int vertex_indices", "end_header"]
    lines += [f"{x} {y} {z} 255 0 {i * 50}" for i, (x, y, z) in enumerate(CORNERS)]
    lines += [f"{len(f)} " + " ".join(map(str, f)) for f in MIXED_FACES]
    return ("\n".join(lines) + "\n").encode()


def ply_binary() -> bytes:
    head = ("ply\nformat binary_little_endian 1.0\nelement vertex 5\nproperty double x\nproperty double y\n"
            "property double z\nelement face 2\nproperty list uchar uint vertex_indices\nend_header\n").encode()
    body = b"".join(struct.pack("<3d", *p) for p in CORNERS)
    body += b"".join(struct.pack("<B", len(f)) + struct.pack(f"<{len(f)}I", *f) for f in MIXED_FACES)
    return head + body


def off_text() -> bytes:
    return ("OFF\n5 2 0\n" + "".join(f"{x} {y} {z}\n" for x, y, z in CORNERS)
            + "4 0 3 2 1\n3 1 2 4\n").encode()


@pytest.mark.parametrize("name, data", [("q.obj", QUAD_OBJ.encode()), ("q.ply", ply_ascii()),
                                        ("b.ply", ply_binary()), ("q.off", off_text())])
def test_polygon_formats_keep_their_faces(name, data):
    mesh = read_mesh(data, name)
    assert np.array_equal(mesh.vertices, CORNERS)
    assert mesh.offsets.tolist() == [0, 4, 7]
    assert mesh.indices.tolist() == [0, 3, 2, 1, 1, 2, 4]   # a quad and a triangle, as written


def test_vertex_colours_are_kept():
    obj = read_mesh(QUAD_OBJ.encode(), "q.obj")
    assert obj.colours.tolist()[:2] == [[1, 0, 0, 1], [0, 1, 0, 1]]
    ply = read_mesh(ply_ascii(), "q.ply")
    assert np.allclose(ply.colours[:, 2], [0, 50 / 255, 100 / 255, 150 / 255, 200 / 255])
    box = trimesh.creation.box()
    box.visual.vertex_colors = np.tile([10, 20, 30, 255], (8, 1))
    glb = read_mesh(box.export(file_type="glb"), "box.glb")
    assert np.allclose(glb.colours[:, :3], np.array([10, 20, 30]) / 255)


def test_stl_and_glb_are_triangles_welded():
    box = trimesh.creation.box()
    stl = read_mesh(box.export(file_type="stl"), "box.stl")  # a triangle soup: 36 corners
    assert len(stl.vertices) == 8 and len(stl.offsets) == 13
    glb = read_mesh(trimesh.Scene(box).export(file_type="glb"), "box.glb")
    assert len(glb.vertices) == 8 and len(glb.offsets) == 13


def test_a_script_extrudes_a_whole_quad_of_a_file(tmp_path):
    (tmp_path / "assets").mkdir()
    (tmp_path / "assets" / "quad.obj").write_text(QUAD_OBJ)
    script = tmp_path / "scene.charli"
    script.write_text('mesh("assets/quad.obj") extrude(1, 2);\n')   # relative to the script
    k = charli.load(script)
    rec = next(r for r, _, _ in k.realisation.primitives())
    assert len(rec.faces[0]) == 4 and np.allclose(rec.vertices[list(rec.faces[0])][:, 1], 2.0)  # all 4 corners
    assert rec.geometry.colours.shape == (9, 4)  # and the lifted corners keep their colours


def test_parsed_once_per_content(tmp_path):
    path = tmp_path / "quad.obj"
    path.write_text(QUAD_OBJ)
    script = tmp_path / "scene.charli"
    script.write_text('mesh("quad.obj");\nmesh("quad.obj") translatex({ 0 at 0 sec linear 1 at 1 sec });\n'
                      'mesh("quad.obj") cast to mesh extrude(1, { 0 at 0 sec linear 1 at 1 sec });\n')
    k = charli.load(script)
    k.goto_frame(0)
    k.goto_frame(12)
    assets = k.description.assets
    assert assets.parses == 1 and str(path) in assets.files
    path.write_text(QUAD_OBJ.replace("v 2 0 0", "v 3 0 0"))
    again = charli.load(script)
    again.goto_frame(0)
    assert again.description.assets.parses == 1
    rec = [r for r, _, _ in again.realisation.primitives()][0]
    assert rec.vertices[4].tolist() == [3.0, 0.0, 0.0]


@pytest.mark.parametrize("content, message", [
    (None, "cannot read mesh 'missing.obj': no such file"),
    ("v 0 0\n", "a vertex needs x, y and z"),
    ("v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 9\n", "a face refers to a vertex that does not exist"),
    ("v 0 0 0\n", "it holds no faces"),
])
def test_a_missing_or_bad_file_is_a_positioned_error(tmp_path, content, message):
    if content is not None:
        (tmp_path / "missing.obj").write_text(content)
    script = tmp_path / "scene.charli"
    script.write_text('cube(1);\nmesh("missing.obj") translatex(1);\n')
    with pytest.raises(charli.CharliFileError) as info:
        charli.load(script).goto_frame(0)
    assert message in info.value.message
    assert (info.value.file, info.value.line, info.value.column) == (str(script), 2, 1)


def robot_glb(folder: Path) -> Path:
    body = trimesh.creation.box((1, 2, 1))
    arm = trimesh.creation.box((0.2, 1, 0.2))
    hand = trimesh.creation.icosphere(1, 0.2)
    scene = trimesh.Scene()
    scene.add_geometry(body, node_name="body", geom_name="body_mesh")
    turn = trimesh.transformations.rotation_matrix(np.radians(30), [0, 0, 1])
    turn[:3, 3] = (0.7, 0.5, 0)
    scene.add_geometry(arm, node_name="arm.left", geom_name="arm_mesh", parent_node_name="body", transform=turn)
    down = np.eye(4)
    down[:3, 3] = (0, -0.6, 0)
    scene.add_geometry(hand, node_name="hand", geom_name="hand_mesh", parent_node_name="arm.left", transform=down)
    path = folder / "robot.glb"
    path.write_bytes(scene.export(file_type="glb"))
    return path


def test_a_glb_hierarchy_is_included_as_a_model_whose_nodes_are_items(tmp_path):
    path = robot_glb(tmp_path)
    script = tmp_path / "scene.charli"
    script.write_text('include "robot.glb";\nrobot translatex(5);\n')
    k = charli.load(script)
    assert k.node("robot/body/arm_left").name == "arm_left"      # a node with children: a model
    placed = [(r, w) for r, w, _ in k.realisation.primitives()]
    assert [r.params[1] for r, _ in placed] == ["body", "arm.left", "hand"]
    # each node's mesh where the file puts it, under the script's own transform
    reference = trimesh.load(path)
    for (rec, world), name in zip(placed, ["body", "arm.left", "hand"]):
        matrix, key = reference.graph[name]
        expected = trimesh.transform_points(reference.geometry[key].vertices, matrix) + (5, 0, 0)
        got = rec.vertices @ world[:3, :3].T + world[:3, 3]
        assert np.allclose(np.sort(got, axis=0), np.sort(expected, axis=0), atol=1e-9)
    assert k.to_script() == script.read_text()
    assert [p.path for p in k.pick((5.0, 0.0, 10.0), (0, 0, -1))][0].startswith("robot/body")


EXAMPLES = Path(__file__).resolve().parents[2] / "examples" / "modelling"


def test_the_examples_import_a_mesh_extrude_a_whole_face_and_include_libraries():
    house = charli.load(EXAMPLES / "imported.charli")
    house.goto_time(1.5)
    porch = next(r for r, _, _ in house.realisation.primitives())
    assert porch.faces[3] == (9, 10, 11, 12) and np.allclose(porch.vertices[9:13, 2], 1.8)  # the whole wall
    assert porch.geometry.colours is not None and len(porch.faces) == 9 + 4
    cube = charli.load(EXAMPLES / "extrude.charli")
    cube.goto_time(1.5)
    top = next(r for r, _, _ in cube.realisation.primitives())
    assert np.allclose(top.vertices[list(top.faces[2])][:, 1], 0.5 + 1.2)   # all four corners of the top
    library = charli.load(EXAMPLES / "library.charli")
    assert [i.path for i in library.description.root.includes] == ["charli:shapes", "parts/fence.charli"]
    assert library.to_script() == (EXAMPLES / "library.charli").read_text()
    assert sum(r.name == "cube" for r, _, _ in library.realisation.primitives()) == 6
