"""The `gl` renderer, the default: OpenGL 3.3 through moderngl on a headless (EGL) context.

    with GLRenderer(size=(1280, 720)) as gl:
        pixels = gl.render(kernel.goto_frame(12))     # (720, 1280, 3) uint8

What it draws: every surface and line primitive of the realisation, seen
through the scene's first camera (its `fov`, its world matrix) or, when the
scene has none, the default camera framing the scene's box (`camera.frame`;
pass `camera=` to hold one fixed over an animation, as the render loop does);
lit by the scene's point, directional and ambient lights or the default rig
(`lights.py`); Blinn–Phong shading with the `colour`, `opacity` (blended;
transparent instances are drawn after the opaque ones, back to front, without
writing depth) and `shininess` attributes (no highlight when a primitive has
no `shininess`); flat normals; lines and polylines as GL lines; `wireframe`
draws a surface's polygon edges (quads stay quads). Multisample
anti-aliasing (4 samples by default) is resolved before the pixels are read.

How: the geometry of a record is a value shared by every instance and every
frame, so each geometry is uploaded once (vertices, triangle and edge
indices, kept while frames use it) and all instances of it are drawn in one
instanced call, each instance's model matrix, colour and shininess read from
one instance buffer. A frame's work is re-gathering the instance data from
the realisation's world matrices, one write of the instance buffer, a draw
call per geometry, and the read-back. Flat normals come from screen-space
derivatives of the world position in the fragment shader (the face's plane
is exact for any transform, non-uniform scales included, and no vertex is
duplicated); faces are lit from the side the camera sees (two-sided).

When no OpenGL context can be made, the error names the Debian packages
that provide EGL and Mesa's software rasteriser.
"""

from __future__ import annotations

import numpy as np

from ..errors import CharliError
from .base import CAMERAS_AND_LIGHTS, DEFAULT_BACKGROUND, DEFAULT_SIZE, LINES, SURFACES, Renderer
from .camera import Camera, view_for
from .lights import scene_lights
from .scene import FILL, LINE, WIRE, GeometryCache, contrast, layout, touch

MAX_LIGHTS = 16
SPECULAR = 0.5            # the strength of a white highlight
FLOATS = 24               # per instance: 16 model matrix, 4 colour, 1 shininess, 3 padding
DEBIAN_PACKAGES = "libegl1 libegl-mesa0 libgl1 libgl1-mesa-dri"

_VERTEX = """
#version 330
uniform mat4 u_vp;
in vec3 in_pos;
in vec4 i_m0;
in vec4 i_m1;
in vec4 i_m2;
in vec4 i_m3;
in vec4 i_colour;
in float i_shine;
out vec3 v_world;
flat out vec4 v_colour;
flat out float v_shine;
void main() {
    vec4 w = mat4(i_m0, i_m1, i_m2, i_m3) * vec4(in_pos, 1.0);
    v_world = w.xyz;
    v_colour = i_colour;
    v_shine = i_shine;
    gl_Position = u_vp * w;
}
"""

_SURFACE = """
#version 330
#define MAX_LIGHTS %d
uniform vec3 u_eye;
uniform int u_nlights;
uniform vec4 u_lpos[MAX_LIGHTS];   // w = 1: a point light's position; w = 0: towards a distant light
uniform vec3 u_lcol[MAX_LIGHTS];
uniform vec3 u_ambient;
uniform float u_specular;
in vec3 v_world;
flat in vec4 v_colour;
flat in float v_shine;
out vec4 f_colour;
void main() {
    vec3 n = cross(dFdx(v_world), dFdy(v_world));
    vec3 V = normalize(u_eye - v_world);
    float len = length(n);
    n = len > 0.0 ? n / len : V;
    if (dot(n, V) < 0.0) n = -n;
    vec3 base = v_colour.rgb;
    vec3 c = u_ambient * base;
    for (int i = 0; i < u_nlights; ++i) {
        vec3 L = u_lpos[i].w > 0.5 ? normalize(u_lpos[i].xyz - v_world) : u_lpos[i].xyz;
        float ndl = dot(n, L);
        if (ndl <= 0.0) continue;
        c += u_lcol[i] * base * ndl;
        if (v_shine >= 0.0) {
            vec3 H = normalize(L + V);
            c += u_lcol[i] * u_specular * pow(max(dot(n, H), 0.0), max(v_shine, 0.0001));
        }
    }
    f_colour = vec4(c, v_colour.a);
}
""" % MAX_LIGHTS

_FLAT = """
#version 330
in vec3 v_world;
flat in vec4 v_colour;
flat in float v_shine;
out vec4 f_colour;
void main() {
    f_colour = v_colour;
}
"""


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


class _GPUGeometry:
    """One geometry's buffers: vertices and, made when first drawn so, triangle/edge/segment indices."""

    __slots__ = ("info", "vbo", "ibos", "vaos")

    def __init__(self, ctx, info) -> None:
        self.info = info
        v = np.ascontiguousarray(info.geometry.vertices, dtype=np.float32)
        self.vbo = ctx.buffer(v.tobytes() if len(v) else b"\0" * 12)
        self.ibos: dict[str, tuple] = {}
        self.vaos: dict[tuple, object] = {}

    def indices(self, ctx, kind: str):
        """(index buffer, index count) for drawing this geometry as `kind`."""
        got = self.ibos.get(kind)
        if got is None:
            if kind == FILL:
                idx = self.info.triangles
            elif kind == WIRE:
                idx = self.info.edges
            else:
                idx = self.info.segments
            data = np.ascontiguousarray(idx, dtype=np.uint32).reshape(-1)
            got = self.ibos[kind] = (ctx.buffer(data.tobytes() if len(data) else b"\0" * 4), len(data))
        return got

    def release(self) -> None:
        for vao in self.vaos.values():
            vao.release()
        for ibo, _ in self.ibos.values():
            ibo.release()
        self.vbo.release()
        self.vaos.clear()
        self.ibos.clear()


class GLRenderer(Renderer):
    """OpenGL rendering through moderngl on a headless EGL context (Mesa llvmpipe on a CPU).

    size: (width, height); background: (r, g, b); samples: multisample
    anti-aliasing samples (0 or 1 for none; at most what the driver offers);
    camera: a `Camera` used when the scene has none (default: frame the
    scene's box every frame); line_width: in pixels (where the driver draws
    wide lines).
    """

    name = "gl"
    accepts = SURFACES | LINES | CAMERAS_AND_LIGHTS

    def __init__(self, size=DEFAULT_SIZE, background=DEFAULT_BACKGROUND, *, samples: int = 4,
                 camera: Camera | None = None, line_width: float = 1.0) -> None:
        super().__init__(size, background)
        import moderngl

        self._mgl = moderngl
        self.ctx = create_context()
        ctx = self.ctx
        self.camera = camera
        self.line_width = float(line_width)
        self.samples = max(0, min(int(samples), int(ctx.max_samples))) if samples and samples > 1 else 0
        self._surface = ctx.program(vertex_shader=_VERTEX, fragment_shader=_SURFACE)
        self._flat = ctx.program(vertex_shader=_VERTEX, fragment_shader=_FLAT)
        w, h = self.size
        if self.samples:
            self._msaa = ctx.framebuffer([ctx.renderbuffer((w, h), 4, samples=self.samples)],
                                         ctx.depth_renderbuffer((w, h), samples=self.samples))
            self._out = ctx.framebuffer([ctx.renderbuffer((w, h), 4)])
        else:
            self._msaa = None
            self._out = ctx.framebuffer([ctx.renderbuffer((w, h), 4)], ctx.depth_renderbuffer((w, h)))
        self._cache = GeometryCache()
        self._gpu: dict[int, _GPUGeometry] = {}
        self._instances = None        # the instance buffer
        self._capacity = 0            # instances it holds
        self._data = np.zeros((0, FLOATS), dtype=np.float32)
        self._layout_key: tuple | None = None
        self._layout = None
        self._closed = False
        self.stats: dict[str, int] = {}

    # ---------------------------------------------------------------- layout
    def _layout_for(self, realisation):
        """The batches and looks of this realisation; reused while its records and attributes are the same."""
        prims = realisation.prims
        attrs = realisation.attributes()
        key = self._layout_key
        if key is not None and key[0] == prims and key[1] == attrs:
            touch(self._layout.batches, self._cache)
            return self._layout, False
        lay = layout(prims, attrs, self._cache, line_default=contrast(self.background))
        self._layout, self._layout_key = lay, (list(prims), list(attrs))
        return lay, True

    def _gpu_geometry(self, info) -> _GPUGeometry:
        g = self._gpu.get(id(info.geometry))
        if g is None or g.info is not info:
            if g is not None:
                g.release()
            g = self._gpu[id(info.geometry)] = _GPUGeometry(self.ctx, info)
        return g

    def _ensure_capacity(self, n: int) -> bool:
        """Grow the instance buffer to hold n instances; True when it was reallocated."""
        if n <= self._capacity and self._instances is not None:
            return False
        cap = max(64, 1 << (max(n, 1) - 1).bit_length())
        if self._instances is not None:
            self._instances.release()
        self._instances = self.ctx.buffer(reserve=cap * FLOATS * 4, dynamic=True)
        self._capacity = cap
        for g in self._gpu.values():   # their vertex arrays point into the old buffer
            for vao in g.vaos.values():
                vao.release()
            g.vaos.clear()
        return True

    def _vao(self, g: _GPUGeometry, kind: str, first: int):
        program = self._surface if kind == FILL else self._flat
        key = (kind, first)
        vao = g.vaos.get(key)
        if vao is None:
            ibo, _ = g.indices(self.ctx, kind)
            vao = self.ctx.vertex_array(program, [(g.vbo, "3f", "in_pos")], index_buffer=ibo,
                                        index_element_size=4)
            stride = FLOATS * 4
            base = first * stride
            for j, name in enumerate(("i_m0", "i_m1", "i_m2", "i_m3")):
                vao.bind(program[name].location, "f", self._instances, "4f", offset=base + 16 * j,
                         stride=stride, divisor=1)
            vao.bind(program["i_colour"].location, "f", self._instances, "4f", offset=base + 64,
                     stride=stride, divisor=1)
            if "i_shine" in program:
                vao.bind(program["i_shine"].location, "f", self._instances, "1f", offset=base + 80,
                         stride=stride, divisor=1)
            g.vaos[key] = vao
        return vao

    # ---------------------------------------------------------------- render
    def render(self, realisation) -> np.ndarray:
        if self._closed:
            raise CharliError("this gl renderer is closed")
        self.check_types(realisation)
        lay, changed = self._layout_for(realisation)
        world = realisation.world
        view = view_for(realisation, self.size, lay.batches, self.camera)
        batches = lay.batches
        total = sum(len(b.indices) for b in batches)
        if self._ensure_capacity(total) or changed or len(self._data) < total:
            self._data = np.zeros((max(total, 1), FLOATS), dtype=np.float32)
        data = self._data
        # where each batch's instances go in the buffer, opaque first, transparent last
        order = [b for b in batches if not b.transparent] + [b for b in batches if b.transparent]
        draws = []
        first = 0
        for b in order:
            idx = b.indices
            if b.transparent:   # back to front, by the depth of each instance's origin
                d = view.depth(world[idx, :3, 3])
                idx = idx[np.argsort(-d, kind="stable")]
            k = len(idx)
            block = data[first:first + k]
            block[:, :16] = world[idx].transpose(0, 2, 1).reshape(k, 16)
            block[:, 16:20] = lay.colours[idx]
            block[:, 20] = lay.shininess[idx]
            draws.append((b, first, k))
            first += k
        if total:
            self._instances.write(data[:total].tobytes())
        self._draw(view, realisation, draws)
        pixels = self._read()
        for info in self._cache.prune():
            g = self._gpu.pop(id(info.geometry), None)
            if g is not None:
                g.release()
        self.stats = {"instances": total, "draw_calls": len(draws), "geometries": len(self._gpu),
                      "layout_rebuilt": int(changed)}
        return pixels

    def _draw(self, view, realisation, draws) -> None:
        mgl, ctx = self._mgl, self.ctx
        fbo = self._msaa or self._out
        fbo.use()
        ctx.viewport = (0, 0, *self.size)
        ctx.clear(*self.background, 1.0, depth=1.0)
        ctx.enable(mgl.DEPTH_TEST | mgl.BLEND)
        ctx.disable(mgl.CULL_FACE)
        ctx.blend_func = mgl.SRC_ALPHA, mgl.ONE_MINUS_SRC_ALPHA
        try:
            ctx.line_width = self.line_width
        except Exception:  # a driver without wide lines draws them one pixel wide
            pass
        vp = np.ascontiguousarray(view.view_projection.T, dtype=np.float32).tobytes()
        self._surface["u_vp"].write(vp)
        self._flat["u_vp"].write(vp)
        self._set_lights(view, realisation)
        fbo.depth_mask = True
        for b, first, k in draws:
            if k == 0:
                continue
            g = self._gpu_geometry(b.info)
            _, count = g.indices(ctx, b.kind)
            if count == 0:
                continue
            fbo.depth_mask = not b.transparent
            mode = mgl.TRIANGLES if b.kind == FILL else mgl.LINES
            self._vao(g, b.kind, first).render(mode, vertices=count, instances=k)
        fbo.depth_mask = True
        if self._msaa is not None:
            ctx.copy_framebuffer(self._out, self._msaa)

    def _set_lights(self, view, realisation) -> None:
        lights = scene_lights(realisation, view)
        ambient = np.zeros(3)
        pos = np.zeros((MAX_LIGHTS, 4), dtype=np.float32)
        col = np.zeros((MAX_LIGHTS, 3), dtype=np.float32)
        n = 0
        for light in lights:
            if light.kind == "ambient":
                ambient += light.colour
                continue
            if n == MAX_LIGHTS:
                continue
            if light.kind == "point":
                pos[n] = (*light.position, 1.0)
            else:
                pos[n] = (*(-np.asarray(light.direction)), 0.0)
            col[n] = light.colour
            n += 1
        p = self._surface
        p["u_eye"].value = tuple(float(x) for x in view.eye)
        p["u_nlights"].value = n
        p["u_lpos"].write(pos.tobytes())
        p["u_lcol"].write(col.tobytes())
        p["u_ambient"].value = tuple(float(x) for x in ambient)
        p["u_specular"].value = SPECULAR

    def _read(self) -> np.ndarray:
        w, h = self.size
        raw = self._out.read(components=4, alignment=1)
        img = np.frombuffer(raw, dtype=np.uint8).reshape(h, w, 4)
        return np.ascontiguousarray(img[::-1, :, :3])

    def close(self) -> None:
        if self._closed:
            return
        self._closed = True
        for g in self._gpu.values():
            g.release()
        self._gpu.clear()
        try:
            self.ctx.release()
        except Exception:
            pass
