"""Readers for the export tests: a glTF file evaluated at a time (its animation applied), a RIB tokenizer."""

from __future__ import annotations

import re

import numpy as np
import pygltflib

from charli.export.sampling import rotation_matrix, walk

_WIDTH = {"SCALAR": 1, "VEC2": 2, "VEC3": 3, "VEC4": 4, "MAT4": 16}
_DTYPE = {5126: np.float32, 5125: np.uint32, 5123: np.uint16, 5121: np.uint8}


def load(path) -> pygltflib.GLTF2:
    g = pygltflib.GLTF2().load(str(path))
    return g


def _blob(g) -> bytes:
    b = g.binary_blob()
    if b is None:
        b = g.get_data_from_buffer_uri(g.buffers[0].uri)
    return b


def accessor(g, i: int) -> np.ndarray:
    """An accessor's data as a (count, width) array (tightly packed views, as Charli writes them)."""
    a = g.accessors[i]
    view = g.bufferViews[a.bufferView]
    blob = _blob(g)
    width = _WIDTH[a.type]
    dtype = _DTYPE[a.componentType]
    start = (view.byteOffset or 0) + (a.byteOffset or 0)
    data = np.frombuffer(blob, dtype=dtype, count=a.count * width, offset=start)
    return data.reshape(a.count, width).astype(np.float64 if dtype == np.float32 else np.int64)


def _slerp(q0, q1, u):
    d = float(np.dot(q0, q1))
    if d < 0:
        q1, d = -q1, -d
    if d > 0.9995:
        q = q0 + u * (q1 - q0)
        return q / np.linalg.norm(q)
    th = np.arccos(d)
    return (np.sin((1 - u) * th) * q0 + np.sin(u * th) * q1) / np.sin(th)


def sample_sampler(g, sampler, t: float, path: str) -> np.ndarray:
    times = accessor(g, sampler.input)[:, 0]
    t = float(np.float32(t))  # the times are stored as float32: compare like with like
    values = accessor(g, sampler.output)
    n = len(times)
    values = values.reshape(n, -1)
    if t <= times[0]:
        return values[0]
    if t >= times[-1]:
        return values[-1]
    k = int(np.searchsorted(times, t, side="right")) - 1
    if sampler.interpolation == "STEP":
        return values[k]
    u = (t - times[k]) / (times[k + 1] - times[k])
    if path == "rotation":
        return _slerp(values[k], values[k + 1], u)
    return values[k] * (1 - u) + values[k + 1] * u


def animated(g, t: float):
    """Node TRS/weights at time t: {node index: {path: value}}, and pointer values {pointer: value}."""
    nodes: dict[int, dict] = {}
    pointers: dict[str, np.ndarray] = {}
    for anim in g.animations or ():
        for ch in anim.channels:
            value = sample_sampler(g, anim.samplers[ch.sampler], t, ch.target.path)
            if ch.target.path == "pointer":
                pointers[ch.target.extensions["KHR_animation_pointer"]["pointer"]] = value
            else:
                nodes.setdefault(ch.target.node, {})[ch.target.path] = value
    return nodes, pointers


def local_matrix(node, over: dict | None = None) -> np.ndarray:
    over = over or {}
    if node.matrix is not None and not over:
        return np.array(node.matrix, dtype=np.float64).reshape(4, 4).T
    t = over.get("translation", node.translation or [0, 0, 0])
    q = over.get("rotation", node.rotation or [0, 0, 0, 1])
    s = over.get("scale", node.scale or [1, 1, 1])
    m = np.eye(4)
    m[:3, :3] = rotation_matrix(np.asarray(q) / np.linalg.norm(q)) * np.asarray(s, dtype=np.float64)
    m[:3, 3] = t
    return m


def worlds(g, t: float = 0.0) -> dict[int, np.ndarray]:
    """Every node's world matrix at time t."""
    anim, _ = animated(g, t)
    out: dict[int, np.ndarray] = {}

    def visit(i, parent):
        m = parent @ local_matrix(g.nodes[i], anim.get(i))
        out[i] = m
        for c in g.nodes[i].children:
            visit(c, m)

    for r in g.scenes[g.scene or 0].nodes:
        visit(r, np.eye(4))
    return out


def by_path(g) -> dict[str, int]:
    return {n.extras["path"]: i for i, n in enumerate(g.nodes) if n.extras and "path" in n.extras}


def holder(g, i: int) -> int:
    """The node that holds node i's mesh (itself, or its `:shear` inner node)."""
    for c in g.nodes[i].children:
        if (g.nodes[c].name or "").endswith(":shear"):
            return c
    return i


def kernel_worlds(r) -> dict[str, np.ndarray]:
    """The kernel's world matrix of each primitive, by instance path."""
    return {e.path: r.world[e.index] for e in walk(r) if e.record is not None}


def world_points(g, t: float) -> list[tuple[str, np.ndarray]]:
    """(path, world-space vertices) of each visible primitive node at time t, morphs applied."""
    anim, _ = animated(g, t)
    w = worlds(g, t)
    out = []
    for i, node in enumerate(g.nodes):
        path = (node.extras or {}).get("path")
        if path is None:
            continue
        h = holder(g, i)
        meshes = []
        if g.nodes[h].mesh is not None:
            meshes.append((h, g.nodes[h].mesh))
        segs = []
        for c in g.nodes[h].children:
            name = g.nodes[c].name or ""
            if g.nodes[c].mesh is not None and (":shape" in name or ":look" in name):
                meshes.append((c, g.nodes[c].mesh))
            elif g.nodes[c].mesh is not None and ":segment" in name:
                segs.append(c)
        if segs:  # a moving line: a unit segment per child, its ends placed by the child's TRS
            ends = [np.array([[0, 0, 0, 1], [1, 0, 0, 1.0]]) @ w[c].T for c in segs]
            pts = np.array([e[0, :3] for e in ends] + [ends[-1][1, :3]])
            out.append((path, pts))
        for node_i, mi in meshes:
            m = w[node_i]
            if abs(np.linalg.det(m[:3, :3])) < 1e-12:
                continue  # hidden
            prim = g.meshes[mi].primitives[0]
            pos = accessor(g, prim.attributes.POSITION)
            if prim.targets:
                weights = anim.get(node_i, {}).get("weights", g.meshes[mi].weights)
                for wt, target in zip(weights, prim.targets):
                    ti = target["POSITION"] if isinstance(target, dict) else target.POSITION
                    pos = pos + wt * accessor(g, ti)
            out.append((path, pos @ m[:3, :3].T + m[:3, 3]))
    return out


# ------------------------------------------------------------------ RIB
_TOKEN = re.compile(r'"(?:[^"\\]|\\.)*"|\[|\]|[-+]?(?:\d+\.?\d*|\.\d+)(?:[eE][-+]?\d+)?|[A-Za-z_][A-Za-z0-9_]*|#[^\n]*|\S')


def rib_requests(text: str) -> list[tuple[str, list]]:
    """A RIB file as (request, arguments) pairs; arrays are lists; raises ValueError when malformed."""
    out: list[tuple[str, list]] = []
    stack: list[list] = []
    current: list | None = None
    for tok in _TOKEN.findall(text):
        if tok.startswith("#"):
            continue
        if tok == "[":
            stack.append([])
            continue
        if tok == "]":
            if not stack:
                raise ValueError("unbalanced ]")
            arr = stack.pop()
            (stack[-1] if stack else current).append(arr)
            continue
        if tok[0] == '"':
            value = tok[1:-1]
        elif re.fullmatch(r"[-+]?(?:\d+\.?\d*|\.\d+)(?:[eE][-+]?\d+)?", tok):
            value = float(tok)
        elif re.fullmatch(r"[A-Za-z_][A-Za-z0-9_]*", tok):
            if stack:
                raise ValueError(f"request {tok} inside an array")
            current = []
            out.append((tok, current))
            continue
        else:
            raise ValueError(f"unexpected {tok!r}")
        if stack:
            stack[-1].append(value)
        elif current is None:
            raise ValueError(f"an argument {tok!r} before any request")
        else:
            current.append(value)
    if stack:
        raise ValueError("unbalanced [")
    return out


def balanced(requests, pairs=(("FrameBegin", "FrameEnd"), ("WorldBegin", "WorldEnd"),
                              ("AttributeBegin", "AttributeEnd"), ("TransformBegin", "TransformEnd"),
                              ("ObjectBegin", "ObjectEnd"))) -> bool:
    opens = {a: b for a, b in pairs}
    closes = {b: a for a, b in pairs}
    stack = []
    for name, _ in requests:
        if name in opens:
            stack.append(name)
        elif name in closes:
            if not stack or stack[-1] != closes[name]:
                return False
            stack.pop()
    return not stack


def pov_balanced(text: str) -> bool:
    """Braces and angle-vector brackets balance, outside strings and comments."""
    text = re.sub(r'"(?:[^"\\]|\\.)*"', '""', text)
    text = re.sub(r"//[^\n]*", "", text)
    text = re.sub(r"/\*.*?\*/", "", text, flags=re.S)
    depth = 0
    for ch in text:
        if ch == "{":
            depth += 1
        elif ch == "}":
            depth -= 1
            if depth < 0:
                return False
    return depth == 0 and text.count("<") == text.count(">")


def rib_frames(requests) -> list[dict]:
    """Interpret a RIB stream: per frame, the camera transform (world to RenderMan camera space, column
    vectors) and each drawn primitive as (request, world-space points)."""
    frames = []
    frame = None
    ctm = np.eye(4)
    stack: list[np.ndarray] = []
    objects: dict = {}
    defining = None
    for name, args in requests:
        if name == "FrameBegin":
            frame = {"number": int(args[0]), "camera": None, "prims": [], "requests": []}
            ctm = np.eye(4)
            stack = []
            objects = {}
        elif frame is None:
            continue
        frame["requests"].append((name, args))
        if name == "FrameEnd":
            frames.append(frame)
            frame = None
        elif name == "WorldBegin":
            frame["camera"] = ctm
            ctm = np.eye(4)
        elif name in ("AttributeBegin", "TransformBegin"):
            stack.append(ctm)
        elif name in ("AttributeEnd", "TransformEnd"):
            ctm = stack.pop()
        elif name == "ConcatTransform":
            ctm = ctm @ np.array(args[0], dtype=np.float64).reshape(4, 4).T
        elif name == "CoordSysTransform":
            assert args == ["world"]
            ctm = np.eye(4)
        elif name == "Scale":
            ctm = ctm @ np.diag([*map(float, args[:3]), 1.0])
        elif name == "ObjectBegin":
            defining = int(args[0])
            objects[defining] = []
        elif name == "ObjectEnd":
            defining = None
        elif name in ("PointsPolygons", "Curves"):
            p = np.array(args[args.index("P") + 1], dtype=np.float64).reshape(-1, 3)
            if defining is not None:
                objects[defining].append((name, p, args))
            else:
                frame["prims"].append((name, p @ ctm[:3, :3].T + ctm[:3, 3], args))
        elif name == "ObjectInstance":
            for req, p, a in objects[int(args[0])]:
                frame["prims"].append((req, p @ ctm[:3, :3].T + ctm[:3, 3], a))
    return frames


def kernel_drawn(r) -> list[tuple[str, np.ndarray]]:
    """The kernel's drawn primitives in record order: (role, world-space points as RIB writes them)."""
    out = []
    attrs = r.attributes()
    for i, rec in enumerate(r.prims):
        g = rec.geometry
        if rec.role not in ("surface", "line") or g is None or not len(g.vertices):
            continue
        v = np.asarray(g.vertices, dtype=np.float64)
        m = r.world[i]
        w = v @ m[:3, :3].T + m[:3, 3]
        if rec.role == "line":
            w = w[[j for line in g.lines for j in line]]
        elif attrs[i].get("wireframe", False):
            continue
        out.append((rec.role, w))
    return out
