"""Mesh files: a file's bytes in, vertices, polygon faces and vertex colours out.

    read_mesh(data, path, node="")   OBJ, PLY, OFF, STL, glTF/GLB -> MeshData
    scene_nodes(data, path)          the node hierarchy of a glTF/GLB file (for `include "x.glb";`)

Polygons are kept where the format has them. trimesh reads every one of these
formats, but it triangulates OBJ, OFF and mixed-size PLY faces while it
parses them (its OBJ loader splits quads and n-gons as it reads the `f`
lines, its OFF and PLY loaders call `triangulate_quads`) and offers no way to
keep them; so OBJ, OFF and PLY are read here (their faces are plain lists of
vertex indices), and STL (triangles only) and glTF/GLB (triangles and a
scene graph) through trimesh. Vertex colours are kept where the file has them
(OBJ's `v x y z r g b`, COFF, PLY's red/green/blue/alpha, glTF's COLOR_0), as
(N, 4) floats from 0 to 1 as the file gives them (display colours: sRGB).

Vertices at exactly the same position are welded (an STL file repeats every
corner), keeping the file's order otherwise; materials, texture coordinates
and normals are ignored. Any fault of the file is a `CharliFileError` naming
it (the kernel places it at the `mesh` statement).
"""

from __future__ import annotations

import io
import os
import re
from dataclasses import dataclass

import numpy as np

from ..errors import CharliFileError
from . import polygons

POLYGON_FORMATS = (".obj", ".ply", ".off")
TRIMESH_FORMATS = (".stl", ".glb", ".gltf")
FORMATS = POLYGON_FORMATS + TRIMESH_FORMATS


@dataclass(frozen=True, slots=True)
class MeshData:
    """A mesh read from a file: vertices (N, 3), packed faces (offsets, indices), colours (N, 4) or None."""

    vertices: np.ndarray
    offsets: np.ndarray
    indices: np.ndarray
    colours: np.ndarray | None = None


def _bad(path: str, why: str) -> CharliFileError:
    return CharliFileError(f"cannot read mesh {os.path.basename(path)!r}: {why}", file=path)


def read_mesh(data: bytes, path: str, node: str = "") -> MeshData:
    """The mesh of a file's contents, judged by its extension; `node` picks one node's mesh (in the
    node's own coordinates) of a glTF/GLB file, "" the whole scene placed."""
    ext = os.path.splitext(path)[1].lower()
    if node and ext not in (".glb", ".gltf"):
        raise _bad(path, f"only glTF files have nodes (asked for {node!r})")
    try:
        if ext == ".obj":
            mesh = _read_obj(data.decode("utf-8", "replace"), path)
        elif ext == ".off":
            mesh = _read_off(data.decode("utf-8", "replace"), path)
        elif ext == ".ply":
            mesh = _read_ply(data, path)
        elif ext in TRIMESH_FORMATS:
            mesh = _read_trimesh(data, path, ext, node)
        else:
            raise _bad(path, f"unknown format {ext or '(no extension)'}: use one of {', '.join(FORMATS)}")
    except CharliFileError:
        raise
    except Exception as exc:  # a parser's error on a malformed file is bad input, whatever its type
        raise _bad(path, f"{type(exc).__name__}: {exc}") from None
    return _checked(mesh, path)


def _checked(mesh: MeshData, path: str) -> MeshData:
    v = np.ascontiguousarray(mesh.vertices, dtype=np.float64).reshape(-1, 3)
    if len(mesh.offsets) <= 1:
        raise _bad(path, "it holds no faces")
    if not np.isfinite(v).all():
        raise _bad(path, "it has non-finite vertex coordinates")
    idx = np.asarray(mesh.indices, dtype=np.int64)
    if idx.min() < 0 or idx.max() >= len(v):
        raise _bad(path, f"a face refers to a vertex that does not exist (it has {len(v)} vertices)")
    if (np.diff(mesh.offsets) < 3).any():
        raise _bad(path, "a face has fewer than three corners")
    merged, remap = _weld_exact(v)
    offsets, idx, _ = polygons.drop_repeats(np.asarray(mesh.offsets, dtype=np.int64), remap[idx])
    if len(offsets) <= 1:
        raise _bad(path, "its faces have no area")
    colours = None
    if mesh.colours is not None:
        first = np.full(len(merged), -1, dtype=np.int64)
        order = np.arange(len(v))[::-1]
        first[remap[order]] = order  # the first vertex of each welded group keeps its colour
        colours = np.clip(np.asarray(mesh.colours, dtype=np.float64)[first], 0.0, 1.0)
        colours.setflags(write=False)
    merged.setflags(write=False)
    return MeshData(merged, polygons.frozen_ints(offsets), polygons.frozen_ints(idx), colours)


def _weld_exact(v: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Vertices at exactly equal positions made one, numbered in order of first appearance."""
    _, first, inverse = np.unique(v, axis=0, return_index=True, return_inverse=True)
    order = np.argsort(first)
    rank = np.empty_like(order)
    rank[order] = np.arange(len(order))
    return v[first[order]].copy(), rank[inverse.reshape(-1)]


def _packed(faces: list[list[int]]) -> tuple[np.ndarray, np.ndarray]:
    return polygons.pack(faces) if faces else (np.zeros(1, dtype=np.int64), polygons.EMPTY)


# -- Wavefront OBJ --------------------------------------------------------------------------
def _read_obj(text: str, path: str) -> MeshData:
    """`v x y z [r g b [a]]` and `f a b c ...` (a vertex given as `i`, `i/t`, `i//n` or `i/t/n`,
    negative indices counting back from the last vertex); other lines are ignored."""
    vertices: list[list[float]] = []
    colours: list[list[float]] = []
    coloured = True
    faces: list[list[int]] = []
    for number, line in enumerate(text.splitlines(), 1):
        parts = line.split("#", 1)[0].split()
        if not parts:
            continue
        tag = parts[0]
        if tag == "v":
            if len(parts) < 4:
                raise _bad(path, f"line {number}: a vertex needs x, y and z")
            vertices.append([float(x) for x in parts[1:4]])
            if len(parts) >= 7:
                rgb = [float(x) for x in parts[4:8]]
                colours.append(rgb + [1.0] * (4 - len(rgb)))
            else:
                coloured = False
        elif tag == "f":
            n = len(vertices)
            face = []
            for corner in parts[1:]:
                i = int(corner.split("/", 1)[0])
                face.append(i - 1 if i > 0 else n + i)
            if len(face) < 3:
                raise _bad(path, f"line {number}: a face needs three corners")
            faces.append(face)
    offsets, indices = _packed(faces)
    cols = np.asarray(colours) if coloured and colours and len(colours) == len(vertices) else None
    return MeshData(np.asarray(vertices, dtype=np.float64).reshape(-1, 3), offsets, indices, cols)


# -- OFF ------------------------------------------------------------------------------------
def _read_off(text: str, path: str) -> MeshData:
    """`OFF` (or `COFF`: a colour after each vertex), the counts, the vertices, then each face as
    its corner count and its corners."""
    words = re.sub(r"#[^\n]*", "", text).split()
    if not words or not words[0].upper().endswith("OFF"):
        raise _bad(path, "not an OFF file (it must begin with OFF)")
    coloured = words[0].upper().startswith("C")
    n, f = int(words[1]), int(words[2])
    lines = [ln.split() for ln in re.sub(r"#[^\n]*", "", text).splitlines() if ln.strip()]
    lines = lines[2:] if len(lines[0]) == 1 else lines[1:]   # header, counts (or both on one line)
    if len(lines) < n + f:
        raise _bad(path, f"it announces {n} vertices and {f} faces but holds fewer lines")
    vertices = np.array([[float(x) for x in ln[:3]] for ln in lines[:n]], dtype=np.float64)
    colours = None
    if coloured:
        raw = np.array([[float(x) for x in ln[3:7]] + [255.0] * (7 - len(ln)) for ln in lines[:n]])
        colours = raw / 255.0 if raw.max() > 1.0 else raw
    faces = []
    for ln in lines[n:n + f]:
        k = int(ln[0])
        faces.append([int(x) for x in ln[1:1 + k]])
    offsets, indices = _packed(faces)
    return MeshData(vertices, offsets, indices, colours)


# -- PLY ------------------------------------------------------------------------------------
_PLY_TYPES = {"char": "i1", "int8": "i1", "uchar": "u1", "uint8": "u1", "short": "i2", "int16": "i2",
              "ushort": "u2", "uint16": "u2", "int": "i4", "int32": "i4", "uint": "u4", "uint32": "u4",
              "float": "f4", "float32": "f4", "double": "f8", "float64": "f8"}


def _read_ply(data: bytes, path: str) -> MeshData:
    """ASCII and binary PLY: the `vertex` element's x, y, z (and red, green, blue, alpha), the
    `face` element's vertex_indices (or vertex_index) list; other elements are skipped."""
    end = data.find(b"end_header")
    if not data.startswith(b"ply") or end < 0:
        raise _bad(path, "not a PLY file (no `ply` header ending in `end_header`)")
    header = data[:end].decode("ascii", "replace").splitlines()
    body = data[data.index(b"\n", end) + 1:]
    fmt, elements = "ascii", []
    for line in header[1:]:
        w = line.split()
        if not w or w[0] in ("comment", "obj_info"):
            continue
        if w[0] == "format":
            fmt = w[1]
        elif w[0] == "element":
            elements.append((w[1], int(w[2]), []))
        elif w[0] == "property":
            if w[1] == "list":
                elements[-1][2].append((w[4], "list", _PLY_TYPES[w[2]], _PLY_TYPES[w[3]]))
            else:
                elements[-1][2].append((w[2], _PLY_TYPES[w[1]], None, None))
    if fmt == "ascii":
        values = _ply_ascii(body.decode("ascii", "replace"), elements)
    elif fmt in ("binary_little_endian", "binary_big_endian"):
        values = _ply_binary(body, elements, "<" if fmt == "binary_little_endian" else ">")
    else:
        raise _bad(path, f"unknown PLY format {fmt!r}")
    vertex = values.get("vertex")
    if vertex is None:
        raise _bad(path, "it has no vertex element")
    vertices = np.stack([np.asarray(vertex[c], dtype=np.float64) for c in "xyz"], axis=1)
    colours = None
    if all(c in vertex for c in ("red", "green", "blue")):
        rgb = [np.asarray(vertex[c], dtype=np.float64) for c in ("red", "green", "blue")]
        alpha = np.asarray(vertex["alpha"], dtype=np.float64) if "alpha" in vertex else None
        integer = np.asarray(vertex["red"]).dtype.kind in "iu"
        scale = 255.0 if integer else 1.0
        colours = np.stack(rgb + [alpha if alpha is not None else np.full(len(vertices), scale)], axis=1) / scale
    face = values.get("face", {})
    lists = face.get("vertex_indices", face.get("vertex_index"))
    if lists is None:
        raise _bad(path, "it has no face element with vertex_indices")
    offsets, indices = lists
    return MeshData(vertices, offsets, indices, colours)


def _ply_ascii(text: str, elements) -> dict:
    words = text.split()
    pos = 0
    out: dict = {}
    for name, count, props in elements:
        has_list = any(p[1] == "list" for p in props)
        if not has_list:
            width = len(props)
            block = np.asarray(words[pos:pos + count * width], dtype=np.float64).reshape(count, width)
            pos += count * width
            out[name] = {p[0]: block[:, i].astype(p[1]) for i, p in enumerate(props)}
            continue
        columns: dict = {p[0]: [] for p in props}
        for _ in range(count):
            for p in props:
                if p[1] == "list":
                    k = int(words[pos])
                    columns[p[0]].append([int(float(x)) for x in words[pos + 1:pos + 1 + k]])
                    pos += 1 + k
                else:
                    columns[p[0]].append(float(words[pos]))
                    pos += 1
        out[name] = {p[0]: (_packed(columns[p[0]]) if p[1] == "list" else np.asarray(columns[p[0]]))
                     for p in props}
    return out


def _ply_binary(body: bytes, elements, order: str) -> dict:
    pos = 0
    out: dict = {}
    for name, count, props in elements:
        lists = [p for p in props if p[1] == "list"]
        if not lists:
            dtype = np.dtype([(p[0], order + p[1]) for p in props])
            block = np.frombuffer(body, dtype=dtype, count=count, offset=pos)
            pos += count * dtype.itemsize
            out[name] = {p[0]: block[p[0]] for p in props}
            continue
        if len(props) == 1 and count:  # the usual face element: one list; try equal lengths first
            _, _, ctype, itype = props[0]
            k = int(np.frombuffer(body, dtype=order + ctype, count=1, offset=pos)[0])
            dtype = np.dtype([("n", order + ctype), ("i", order + itype, (k,))])
            if pos + count * dtype.itemsize <= len(body):
                block = np.frombuffer(body, dtype=dtype, count=count, offset=pos)
                if (block["n"] == k).all():
                    pos += count * dtype.itemsize
                    out[name] = {props[0][0]: polygons.uniform(block["i"].astype(np.int64))}
                    continue
        columns: dict = {p[0]: [] for p in props}
        view = memoryview(body)
        for _ in range(count):  # mixed lengths: one element at a time
            for p in props:
                if p[1] == "list":
                    ct, it = np.dtype(order + p[2]), np.dtype(order + p[3])
                    k = int(np.frombuffer(view, dtype=ct, count=1, offset=pos)[0])
                    pos += ct.itemsize
                    columns[p[0]].append(np.frombuffer(view, dtype=it, count=k, offset=pos).tolist())
                    pos += k * it.itemsize
                else:
                    t = np.dtype(order + p[1])
                    columns[p[0]].append(float(np.frombuffer(view, dtype=t, count=1, offset=pos)[0]))
                    pos += t.itemsize
        out[name] = {p[0]: (_packed(columns[p[0]]) if p[1] == "list" else np.asarray(columns[p[0]]))
                     for p in props}
    return out


# -- STL and glTF through trimesh -----------------------------------------------------------
def _load_trimesh(data: bytes, path: str, ext: str):
    import trimesh  # deferred: only scripts that read such meshes pay for the import

    return trimesh.load(io.BytesIO(data), file_type=ext[1:], process=False, maintain_order=True)


def _colours_of(geom) -> np.ndarray | None:
    visual = getattr(geom, "visual", None)
    if visual is None or getattr(visual, "kind", None) != "vertex":
        return None
    return np.asarray(visual.vertex_colors, dtype=np.float64)[:, :4] / 255.0


def _read_trimesh(data: bytes, path: str, ext: str, node: str) -> MeshData:
    import trimesh

    loaded = _load_trimesh(data, path, ext)
    parts = []
    if isinstance(loaded, trimesh.Trimesh):
        parts = [(np.eye(4), loaded)]
    elif isinstance(loaded, trimesh.Scene):
        if node:
            if node not in loaded.graph.nodes:
                known = ", ".join(sorted(map(str, loaded.graph.nodes_geometry))) or "none"
                raise _bad(path, f"it has no node {node!r} with a mesh (its nodes with meshes: {known})")
            _, key = loaded.graph[node]
            geom = loaded.geometry.get(key) if key is not None else None
            if geom is None:
                raise _bad(path, f"node {node!r} has no mesh")
            parts = [(np.eye(4), geom)]
        else:
            for name in loaded.graph.nodes_geometry:
                placement, key = loaded.graph[name]
                parts.append((placement, loaded.geometry.get(key)))
    parts = [(m, g) for m, g in parts if isinstance(g, trimesh.Trimesh) and len(g.faces)]
    if not parts:
        return MeshData(np.zeros((0, 3)), np.zeros(1, dtype=np.int64), polygons.EMPTY)
    vs, fs, cs, offset = [], [], [], 0
    for m, g in parts:
        v = np.asarray(g.vertices, dtype=np.float64)
        vs.append(v @ m[:3, :3].T + m[:3, 3])
        fs.append(np.asarray(g.faces, dtype=np.int64) + offset)
        cs.append(_colours_of(g))
        offset += len(v)
    faces = np.concatenate(fs)
    colours = np.concatenate(cs) if all(c is not None for c in cs) else None
    offsets, indices = polygons.uniform(faces)
    return MeshData(np.concatenate(vs), offsets, indices, colours)


@dataclass(frozen=True, slots=True)
class SceneNode:
    """One node of a glTF scene: its name, 4x4 matrix relative to its parent, whether it has a
    mesh of its own, and its children."""

    name: str
    matrix: np.ndarray
    has_mesh: bool
    children: tuple["SceneNode", ...]


def scene_nodes(data: bytes, path: str) -> list[SceneNode]:
    """The root nodes of a glTF/GLB file's scene, each with its children (CharliFileError if bad)."""
    import trimesh

    ext = os.path.splitext(path)[1].lower()
    try:
        loaded = _load_trimesh(data, path, ext)
    except Exception as exc:
        raise _bad(path, f"{type(exc).__name__}: {exc}") from None
    if isinstance(loaded, trimesh.Trimesh):
        return [SceneNode(os.path.splitext(os.path.basename(path))[0], np.eye(4), True, ())]
    graph = loaded.graph
    children: dict[str, list[str]] = {}
    for parent, child, *_ in graph.to_edgelist():
        children.setdefault(parent, []).append(child)
    with_mesh = set(graph.nodes_geometry)

    def make(name: str, parent: str) -> SceneNode:
        matrix, _ = graph.get(frame_to=name, frame_from=parent)
        return SceneNode(str(name), np.asarray(matrix, dtype=np.float64), name in with_mesh,
                         tuple(make(c, name) for c in children.get(name, ())))

    return [make(c, graph.base_frame) for c in children.get(graph.base_frame, ())]
