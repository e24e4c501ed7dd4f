"""The gl renderer's GL resources and uniform values: a context, geometries' buffers, lights' uniforms.

In: moderngl (a headless EGL context), a geometry's facts (`scene.GeometryInfo`), the lights of a
frame. Out: `create_context()`, `GPUGeometry` (a geometry's vertex and index buffers and vertex
arrays, made when first drawn), `set_uniforms` and `light_uniforms` (the values the surface
programs read).
"""

from __future__ import annotations

import numpy as np

from ..errors import CharliError
from . import glsl
from .scene import FILL, WIRE
from .shadows import poisson_taps

SPECULAR = 0.5            # the strength of a white highlight
DEBIAN_PACKAGES = "libegl1 libegl-mesa0 libgl1 libgl1-mesa-dri"


def create_context():
    """A headless OpenGL 3.3 context (EGL), or a CharliError saying what to install."""
    try:
        import moderngl
    except ImportError as exc:
        raise CharliError(f"the gl renderer needs the moderngl package ({exc})",
                          hint="pip install moderngl") from None
    try:
        return moderngl.create_standalone_context(backend="egl", require=330)
    except Exception as exc:  # moderngl and glcontext raise plain Exceptions
        raise CharliError(
            f"cannot create an OpenGL context for the gl renderer: {exc}",
            hint=f"install EGL and Mesa's software rasteriser: apt-get install {DEBIAN_PACKAGES}"
                 " (or use --renderer svg)") from None


def capacity(n: int) -> int:
    """What a buffer grown to hold `n` items holds: the next power of two, 64 at least (so that a
    count growing one by one reallocates a handful of times)."""
    return max(64, 1 << (max(n, 1) - 1).bit_length())


class GPUGeometry:
    """One geometry's buffers, made when first drawn so: its vertices with the triangles of its
    polygons' fans (FILL); each edge or segment as a quad of four corners (WIRE, LINE)."""

    __slots__ = ("info", "buffers", "vaos")

    def __init__(self, info) -> None:
        self.info = info
        self.buffers: dict[str, tuple] = {}   # kind -> (vertex buffer, index buffer, count)
        self.vaos: dict[tuple, object] = {}

    def buffers_for(self, ctx, kind: str):
        got = self.buffers.get(kind)
        if got is None:
            v = np.asarray(self.info.geometry.vertices, dtype=np.float64)
            if kind == FILL:
                tris = [np.stack([np.broadcast_to(a[:, :1], (len(a), a.shape[1] - 2)), a[:, 1:-1], a[:, 2:]],
                                 axis=-1).reshape(-1) for a in self.info.faces if a.shape[1] >= 3]
                ib = np.concatenate(tris) if tris else np.zeros(0)
                vb = np.ascontiguousarray(v if len(v) else np.zeros((1, 3)), dtype=np.float32)
            else:
                idx = self.info.edges if kind == WIRE else self.info.segments
                idx = np.asarray(idx, dtype=np.int64).reshape(-1, 2)
                s = len(idx)
                corner = np.array([[0.0, -1.0], [0.0, 1.0], [1.0, 1.0], [1.0, -1.0]])
                data = np.empty((s, 4, 8))
                data[:, :, 0:3] = v[idx[:, 0]][:, None, :] if s else 0.0
                data[:, :, 3:6] = v[idx[:, 1]][:, None, :] if s else 0.0
                data[:, :, 6:8] = corner
                vb = np.ascontiguousarray(data.reshape(-1, 8) if s else np.zeros((1, 8)), dtype=np.float32)
                ib = (np.arange(s)[:, None] * 4 + np.array([0, 1, 2, 0, 2, 3])).reshape(-1)
            ib = np.ascontiguousarray(ib, dtype=np.uint32)
            got = (ctx.buffer(vb.tobytes()), ctx.buffer(ib.tobytes() if ib.size else b"\0" * 4), len(ib))
            self.buffers[kind] = got
        return got

    def release(self) -> None:
        for vao in self.vaos.values():
            vao.release()
        for vb, ib, _ in self.buffers.values():
            vb.release()
            ib.release()
        self.vaos.clear()
        self.buffers.clear()


def set_uniforms(program, values: dict) -> None:
    """Set the uniforms a program has (the compiler drops those it does not use, and the unused end
    of an array: an array, given as rows of a numpy array, is cut to the length the program keeps)."""
    for name, value in values.items():
        if name in program:
            u = program[name]
            if isinstance(value, np.ndarray):
                u.write(np.ascontiguousarray(value[:u.array_length], dtype=np.float32).tobytes())
            elif isinstance(value, (bytes, bytearray)):
                u.write(value)
            else:
                u.value = value


def light_uniforms(view, lights, shadow, shadows) -> tuple[dict, tuple, int]:
    """The light and shadow uniforms (positions, colours, ambient, the shadowed light's map), the
    kinds of the lights in the uniforms' order and the index of the shadowed one (-1: none).
    shadow: (shadow view, index of the light casting) or None; shadows: the look's `Shadows`."""
    ambient, sky, below = np.zeros(3), np.zeros(3), np.zeros(3)
    pos = np.zeros((glsl.MAX_LIGHTS, 4), dtype=np.float32)
    col = np.zeros((glsl.MAX_LIGHTS, 3), dtype=np.float32)
    n, shadowed, kinds = 0, -1, []
    for i, light in enumerate(lights):
        if light.kind == "ambient":
            ambient += light.colour
            continue
        if light.kind == "hemisphere":
            sky += light.colour
            below += light.ground
            continue
        if n == glsl.MAX_LIGHTS:
            continue
        if light.kind == "point":
            pos[n] = (*light.position, 1.0)
        else:
            pos[n] = (*(-np.asarray(light.direction)), 0.0)
        col[n] = light.colour
        kinds.append(light.kind)
        if shadow is not None and i == shadow[1]:
            shadowed = n
        n += 1
    values = {"u_eye": tuple(float(x) for x in view.eye), "u_lpos": pos,
              "u_lcol": col, "u_ambient": tuple(ambient), "u_sky": tuple(sky),
              "u_below": tuple(below), "u_specular": SPECULAR}
    if shadow is not None:
        sh = shadows
        texel = 1.0 / sh.size
        taps = np.zeros((glsl.MAX_TAPS, 2), dtype=np.float32)
        n_taps = min(sh.taps, glsl.MAX_TAPS)
        taps[:n_taps] = poisson_taps(n_taps, sh.softness * texel)
        values.update({"u_shadow_vp": np.ascontiguousarray(shadow[0].matrix.T, dtype=np.float32).tobytes(),
                       "u_taps": taps[:n_taps], "u_bias": sh.bias * texel * 0.5,
                       "u_offset": shadow[0].texel * sh.bias})
    return values, tuple(kinds), shadowed
