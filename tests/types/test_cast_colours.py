"""Vertex colours kept through casts (issue 18): a mesh file's colours survive `cast to mesh` of a
model, `cast to polygon`, the mesh operations after a cast, and reach the glTF and USD exports."""

import json

import numpy as np
import pytest
from pxr import Usd, UsdGeom

import charli
from charli.colour import srgb_to_linear
from charli.export import export

# a coloured quad (red, green, blue, yellow corners), as a PLY file gives it
PLY = """ply
format ascii 1.0
element vertex 4
property float x
property float y
property float z
property uchar red
property uchar green
property uchar blue
element face 1
property list uchar int vertex_indices
end_header
0 0 0 255 0 0
1 0 0 0 255 0
1 0 1 0 0 255
0 0 1 255 255 0
4 0 1 2 3
"""
CORNERS = {(0, 0, 0): (1, 0, 0), (1, 0, 0): (0, 1, 0), (1, 0, 1): (0, 0, 1), (0, 0, 1): (1, 1, 0)}


@pytest.fixture
def scene(tmp_path):
    (tmp_path / "quad.ply").write_text(PLY)

    def load(text):
        path = tmp_path / "scene.charli"
        path.write_text(text)
        return charli.load(path)
    return load


def prims(k):
    return [(r, m) for r, m, _ in k.realisation.primitives()]


def colour_at(geometry, matrix=np.eye(4)):
    """{world corner: colour} of a geometry's vertices."""
    v = geometry.vertices @ np.asarray(matrix)[:3, :3].T + np.asarray(matrix)[:3, 3]
    return {tuple(np.round(p, 6) + 0.0): tuple(np.round(c[:3], 6)) for p, c in zip(v, geometry.colours)}


def test_a_model_cast_to_a_mesh_keeps_each_vertex_its_colour(scene):
    k = scene('def m mesh("quad.ply"); mesh("quad.ply") translatex(1); end;\nm cast to mesh;\n')
    (rec, matrix), = prims(k)
    g = rec.geometry
    assert len(g.vertices) == 6 and g.colours.shape == (6, 4)      # the shared edge welded
    got = colour_at(g, matrix)
    for (x, y, z), c in CORNERS.items():
        assert got[(x, y, z)] == c           # the first quad's; where the quads weld (x = 1), the first's
        if x == 1:
            assert got[(2, y, z)] == c       # the second quad's own far edge


def test_pieces_without_vertex_colours_are_white_beside_coloured_ones(scene):
    k = scene('def m mesh("quad.ply"); cube(0.5) translatey(2); end;\nm cast to mesh;\n')
    (rec, matrix), = prims(k)
    g = rec.geometry
    assert len(g.vertices) == 12
    got = colour_at(g, matrix)
    assert all(got[p] == c for p, c in CORNERS.items())
    assert sum(c == (1, 1, 1) for c in got.values()) == 8             # the cube's corners


def test_cast_to_polygon_gives_each_polygon_its_corners_colours(scene):
    k = scene('mesh("quad.ply") cast to polygon;\n')
    (rec, matrix), = prims(k)
    assert rec.name == "polygon"
    assert colour_at(rec.geometry, matrix) == CORNERS


def test_operations_after_a_cast_keep_the_colours(scene):
    k = scene('def m mesh("quad.ply"); end;\nm cast to mesh subdivide(1) smooth(1) twist(10);\n')
    (rec, _), = prims(k)
    g = rec.geometry
    assert g.colours.shape == (len(g.vertices), 4) and len(g.vertices) == 9
    # Catmull-Clark's face point is the mean of the four corners' colours
    assert any(np.allclose(c[:3], (0.5, 0.5, 0.25)) for c in g.colours)


def test_a_models_mesh_colours_reach_gltf_and_usd(scene, tmp_path):
    k = scene('def m mesh("quad.ply"); mesh("quad.ply") translatex(1); end;\nm cast to mesh;\n')
    (rec, _), = prims(k)
    linear = srgb_to_linear(rec.geometry.colours[:, :3])
    export(k, tmp_path / "m.gltf")
    doc = json.loads((tmp_path / "m.gltf").read_text())
    prim = doc["meshes"][0]["primitives"][0]
    assert "COLOR_0" in prim["attributes"]
    assert doc["accessors"][prim["attributes"]["COLOR_0"]]["count"] == 6
    export(k, tmp_path / "m.usda")
    stage = Usd.Stage.Open(str(tmp_path / "m.usda"))
    mesh = next(UsdGeom.Mesh(p) for p in stage.Traverse() if p.IsA(UsdGeom.Mesh))
    colour = mesh.GetDisplayColorPrimvar()
    assert colour.GetInterpolation() == UsdGeom.Tokens.vertex
    np.testing.assert_allclose(np.array(colour.Get()), linear, atol=1e-6)
