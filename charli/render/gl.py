"""The `gl` renderer, the default: OpenGL 3.3 through moderngl on a headless (EGL) context.

    with GLRenderer(size=(1280, 720)) as gl:
        pixels = gl.render(kernel.goto_frame(12))     # (720, 1280, 3) uint8

What it draws: every surface and line primitive of the realisation, seen
through the scene's first camera (its `fov`, its world matrix) or, when the
scene has none, the default camera framing the scene (`camera.frame`; pass
`camera=` to hold one fixed over an animation, as the render loop does); lit
by the scene's point, directional and ambient lights or the default rig
(`lights.py`); Blinn–Phong shading with the `colour`, `opacity` (blended;
transparent instances are drawn after the opaque ones, back to front, without
writing depth) and `shininess` attributes (no highlight when a primitive has
none); flat normals (each polygon's own, quads stay quads); lines and
polylines as GL lines; `wireframe` draws a surface's polygon edges.
Multisample anti-aliasing (4 samples by default) is resolved before the
pixels are read.

How: the geometry of a record is a value shared by every instance and every
frame, so each geometry is uploaded once (each polygon's corners with its
normal, a fan of triangles; edges and segments as index buffers), kept while
frames use it, and all instances of it are drawn in one instanced call, each
instance's model matrix, colour and shininess read from one instance buffer.
A frame's work is re-gathering the instance data from the realisation's world
matrices (opaque instances sorted near to far, so that hidden fragments fail
the depth test before they are shaded), one write of the instance buffer, a
draw call per geometry, and the read-back. Normals reach world space through
the cofactor of each instance's matrix (any transform, mirrors and
non-uniform scales included) and face the camera (two-sided lighting); back
faces of closed, consistently outward surfaces are culled.

Lighting that is constant over a flat face (ambient and directional light
without a highlight, the default rig) is computed once per polygon corner in
the vertex shader; where it varies over a face (point lights, highlights) a
second program computes it per pixel. Mesa's llvmpipe runs fragment shaders
per sample under multisampling, so this keeps 4x MSAA affordable.

Pipelining: `render()` is `prepare()` (everything on the CPU, reading the
realisation), `submit()` (upload, draw, resolve the samples, flush: Mesa's
threads draw while the caller goes on) and `fetch()` (read the oldest frame in
flight). With two instance buffers and two pictures (the frames share one
multisampled target), the render loop keeps two frames in flight: frame n is
drawn while frame n+1 is updated, prepared and set up.

When no OpenGL context can be made, the error names the Debian packages
that provide EGL and Mesa's software rasteriser.
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np

from ..errors import CharliError
from ..kernel.collector import give_back
from .base import CAMERAS_AND_LIGHTS, DEFAULT_BACKGROUND, DEFAULT_SIZE, LINES, SURFACES, Renderer
from .camera import Camera, view_for
from .lights import scene_lights
from .scene import CHUNK, FILL, WIRE, GeometryCache, contrast, handedness, layout, rows, touch

MAX_LIGHTS = 16
SPECULAR = 0.5            # the strength of a white highlight
SLOTS = 2                 # frames in flight
FLOATS = 21               # per instance: 16 model matrix, 4 colour, 1 shininess (84 bytes)
DEBIAN_PACKAGES = "libegl1 libegl-mesa0 libgl1 libgl1-mesa-dri"

_LIGHTS = """
#define MAX_LIGHTS %d
uniform vec3 u_eye;
uniform int u_nlights;
uniform vec4 u_lpos[MAX_LIGHTS];   // w = 1: a point light's position; w = 0: towards a distant light
uniform vec3 u_lcol[MAX_LIGHTS];
uniform vec3 u_ambient;
uniform float u_specular;

// Blinn-Phong at a point p with normal n (facing the viewer); shine < 0: no highlight
vec3 shade(vec3 p, vec3 n, vec3 base, float shine) {
    vec3 V = normalize(u_eye - p);
    vec3 c = u_ambient * base;
    for (int i = 0; i < u_nlights; ++i) {
        vec3 L = u_lpos[i].w > 0.5 ? normalize(u_lpos[i].xyz - p) : u_lpos[i].xyz;
        float ndl = dot(n, L);
        if (ndl <= 0.0) continue;
        c += u_lcol[i] * base * ndl;
        if (shine >= 0.0) {
            vec3 H = normalize(L + V);
            c += u_lcol[i] * u_specular * pow(max(dot(n, H), 0.0), max(shine, 0.0001));
        }
    }
    return c;
}
""" % MAX_LIGHTS

_INSTANCE = """
uniform mat4 u_vp;
in vec4 i_m0;
in vec4 i_m1;
in vec4 i_m2;
in vec4 i_m3;
in vec4 i_colour;
in float i_shine;
"""

# surfaces: one vertex per polygon corner, with the polygon's normal (flat shading); the normal
# goes to world space through the cofactor matrix (the inverse transpose up to a positive
# factor, the determinant's sign taken out), then turns to the side the camera sees
_SURFACE_VERTEX = _LIGHTS + _INSTANCE + """
in vec3 in_pos;
in vec3 in_normal;
out vec3 v_world;
flat out vec3 v_normal;
flat out vec4 v_colour;
flat out float v_shine;
void main() {
    mat4 m = mat4(i_m0, i_m1, i_m2, i_m3);
    vec4 w = m * vec4(in_pos, 1.0);
    vec3 a = i_m0.xyz, b = i_m1.xyz, c = i_m2.xyz;
    mat3 cof = mat3(cross(b, c), cross(c, a), cross(a, b));
    vec3 n = cof * in_normal * sign(dot(a, cross(b, c)));
    float len = length(n);
    n = len > 0.0 ? n / len : vec3(0.0, 0.0, 1.0);
    if (dot(n, u_eye - w.xyz) < 0.0) n = -n;
    v_world = w.xyz;
    v_normal = n;
    v_shine = i_shine;
    // lighting that is constant over a flat face is done here, once per corner
#if PER_PIXEL
    v_colour = i_colour;
#else
    v_colour = vec4(shade(w.xyz, n, i_colour.rgb, -1.0), i_colour.a);
#endif
    gl_Position = u_vp * w;
}
"""

_SURFACE_FRAGMENT = _LIGHTS + """
in vec3 v_world;
flat in vec3 v_normal;
flat in vec4 v_colour;
flat in float v_shine;
out vec4 f_colour;
void main() {
#if PER_PIXEL
    f_colour = vec4(shade(v_world, v_normal, v_colour.rgb, v_shine), v_colour.a);
#else
    f_colour = v_colour;
#endif
}
"""

_LINE_VERTEX = "#version 330\n" + _INSTANCE + """
in vec3 in_pos;
flat out vec4 v_colour;
void main() {
    v_colour = i_colour;
    gl_Position = u_vp * (mat4(i_m0, i_m1, i_m2, i_m3) * vec4(in_pos, 1.0));
}
"""

_LINE_FRAGMENT = """
#version 330
flat in vec4 v_colour;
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


def _gl_flush():
    """glFlush of the current context, or None: moderngl does not offer it, and without it Mesa
    starts drawing only when the picture is read, so nothing overlaps."""
    import ctypes
    import ctypes.util

    try:
        lib = ctypes.CDLL(ctypes.util.find_library("GL") or "libGL.so.1")
        flush = lib.glFlush
    except (OSError, AttributeError):
        return None
    flush.restype = None
    flush.argtypes = []
    return flush


class _Job(NamedTuple):
    """A frame prepared for drawing."""

    view: object
    lights: list
    draws: list
    total: int
    changed: bool
    dropped: list


class _GPUGeometry:
    """One geometry's buffers, made when first drawn so: each polygon's corners with its normal and
    the triangles of its fan (FILL); the vertices with edge or segment indices (WIRE, LINE)."""

    __slots__ = ("info", "buffers", "vaos")

    def __init__(self, info) -> None:
        self.info = info
        self.buffers: dict[str, tuple] = {}   # kind -> (vertex buffer, index buffer or None, count)
        self.vaos: dict[tuple, object] = {}

    def buffers_for(self, ctx, kind: str):
        got = self.buffers.get(kind)
        if got is None:
            v = np.asarray(self.info.geometry.vertices, dtype=np.float64)
            if kind == FILL:
                # each polygon its own corners, with its (Newell) normal, as a fan of triangles
                corners, normals, tris, base = [], [], [], 0
                for a in self.info.faces:                             # (F, n) by corner count
                    f, n = a.shape
                    p = v[a]                                          # (F, n, 3)
                    q = np.roll(p, -1, axis=1)
                    normal = np.stack([((p[..., 1] - q[..., 1]) * (p[..., 2] + q[..., 2])).sum(1),
                                       ((p[..., 2] - q[..., 2]) * (p[..., 0] + q[..., 0])).sum(1),
                                       ((p[..., 0] - q[..., 0]) * (p[..., 1] + q[..., 1])).sum(1)], axis=1)
                    corners.append(p.reshape(-1, 3))
                    normals.append(np.repeat(normal, n, axis=0))
                    start = base + np.arange(f)[:, None] * n
                    k = np.arange(1, n - 1)[None, :]
                    tris.append(np.stack([np.broadcast_to(start, (f, n - 2)), start + k, start + k + 1],
                                         axis=-1).reshape(-1, 3))
                    base += f * n
                if corners:
                    data = np.concatenate([np.concatenate(corners), np.concatenate(normals)], axis=1)
                    ib = np.concatenate(tris).reshape(-1)
                else:
                    data, ib = np.zeros((1, 6)), np.zeros(0)
                data = np.ascontiguousarray(data, dtype=np.float32)
                ib = np.ascontiguousarray(ib, dtype=np.uint32)
                got = (ctx.buffer(data.tobytes()), ctx.buffer(ib.tobytes() if ib.size else b"\0" * 4), len(ib))
            else:
                idx = self.info.edges if kind == WIRE else self.info.segments
                vb = np.ascontiguousarray(v, dtype=np.float32)
                ib = np.ascontiguousarray(idx, dtype=np.uint32).reshape(-1)
                got = (ctx.buffer(vb.tobytes() if vb.size else b"\0" * 12),
                       ctx.buffer(ib.tobytes() if ib.size else b"\0" * 4), len(ib))
            self.buffers[kind] = got
        return got

    def release(self) -> None:
        for vao in self.vaos.values():
            vao.release()
        for vb, ib, _ in self.buffers.values():
            vb.release()
            if ib is not None:
                ib.release()
        self.vaos.clear()
        self.buffers.clear()


class GLRenderer(Renderer):
    """OpenGL rendering through moderngl on a headless EGL context (Mesa llvmpipe on a CPU).

    size: (width, height); background: (r, g, b); samples: multisample
    anti-aliasing samples (0 or 1 for none; at most what the driver offers);
    camera: a `Camera` used when the scene has none (default: frame the
    scene's box every frame); line_width: in pixels (default: one pixel per
    500 of the picture's smaller side, at least 1; where the driver draws wide
    lines, as Mesa's llvmpipe does).
    """

    name = "gl"
    accepts = SURFACES | LINES | CAMERAS_AND_LIGHTS

    def __init__(self, size=DEFAULT_SIZE, background=DEFAULT_BACKGROUND, *, samples: int = 4,
                 camera: Camera | None = None, line_width: float | None = None) -> None:
        super().__init__(size, background)
        import moderngl

        self._mgl = moderngl
        self.ctx = create_context()
        ctx = self.ctx
        self.camera = camera
        self.line_width = float(line_width) if line_width else max(1.0, min(self.size) / 500.0)
        self.samples = max(0, min(int(samples), int(ctx.max_samples))) if samples and samples > 1 else 0
        # two surface programs: lighting per polygon corner where it is constant over a flat face
        # (ambient and directional light, no highlight), per pixel where it is not
        self._surfaces = [ctx.program(vertex_shader=f"#version 330\n#define PER_PIXEL {i}\n" + _SURFACE_VERTEX,
                                      fragment_shader=f"#version 330\n#define PER_PIXEL {i}\n" + _SURFACE_FRAGMENT)
                          for i in (0, 1)]
        self._flat = ctx.program(vertex_shader=_LINE_VERTEX, fragment_shader=_LINE_FRAGMENT)
        w, h = self.size
        # two of everything a frame is read from, so that one frame can be drawn by Mesa's threads
        # while the next is prepared and set up: pictures and instance buffers, by slot. Under
        # multisampling the frames share one multisampled target (4 samples of colour and depth:
        # 29 MB at 720p), each resolved into its slot's picture as soon as it is drawn; Mesa
        # rasterises the frames in the order they were submitted, so the next frame's drawing into
        # the shared target follows the resolve of the last
        if self.samples:
            self._msaa = ctx.framebuffer([ctx.renderbuffer((w, h), 4, samples=self.samples)],
                                         ctx.depth_renderbuffer((w, h), samples=self.samples))
            self._targets = [ctx.framebuffer([ctx.renderbuffer((w, h), 4)]) for _ in range(SLOTS)]
        else:
            self._msaa = None
            self._targets = [ctx.framebuffer([ctx.renderbuffer((w, h), 4)], ctx.depth_renderbuffer((w, h)))
                             for _ in range(SLOTS)]
        self._cache = GeometryCache()
        self._flush = _gl_flush()
        self._gpu: dict[int, _GPUGeometry] = {}
        self._instances: list = [None] * SLOTS    # the instance buffer of each slot
        self._capacity = [0] * SLOTS              # instances it holds
        self._slot = 0                            # the slot the next frame is drawn into
        self._in_flight: list[int] = []           # slots submitted and not fetched, oldest first
        self._data = np.zeros((0, FLOATS), dtype=np.float32)
        self._layout_key: tuple | None = None
        self._drawn_update = -2  # the kernel update of the realisation laid out last
        self._layout = None
        self._closed = False
        self.stats: dict[str, int] = {}

    # ---------------------------------------------------------------- layout
    def _layout_for(self, realisation):
        """The batches and looks of this realisation; reused while its records and attributes are the same.

        When the kernel patched the realisation in place since the one drawn last, its change report
        says whether any primitive's geometry or attributes changed; if none did, the layout is
        reused without reading the attributes at all (a scan of every record).
        """
        update = getattr(realisation, "update", None)
        known = realisation.known_changes() if hasattr(realisation, "known_changes") else None
        follows = update is not None and update == self._drawn_update + 1
        self._drawn_update = update if update is not None else -2
        if (follows and known is not None and not known.rebuilt and self._layout is not None
                and not any("geometry" in a or "attributes" in a for a in known.dirtied.values())):
            touch(self._layout.batches, self._cache)
            return self._layout, False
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
            g = self._gpu[id(info.geometry)] = _GPUGeometry(info)
        return g

    def _ensure_capacity(self, slot: int, n: int) -> bool:
        """Grow a slot's instance buffer to hold n instances; True when it was reallocated."""
        if n <= self._capacity[slot] and self._instances[slot] is not None:
            return False
        cap = max(64, 1 << (max(n, 1) - 1).bit_length())
        if self._instances[slot] is not None:
            self._instances[slot].release()
        self._instances[slot] = self.ctx.buffer(reserve=cap * FLOATS * 4, dynamic=True)
        self._capacity[slot] = cap
        for g in self._gpu.values():   # their vertex arrays point into the old buffer
            for key in [k for k in g.vaos if k[0] == slot]:
                g.vaos.pop(key).release()
        return True

    def _vao(self, g: _GPUGeometry, slot: int, kind: str, first: int, per_pixel: bool = False):
        program = self._surfaces[int(per_pixel)] if kind == FILL else self._flat
        instances = self._instances[slot]
        key = (slot, kind, first, per_pixel)
        vao = g.vaos.get(key)
        if vao is None:
            vb, ib, _ = g.buffers_for(self.ctx, kind)
            if kind == FILL:
                vao = self.ctx.vertex_array(program, [(vb, "3f 3f", "in_pos", "in_normal")], index_buffer=ib,
                                            index_element_size=4)
            else:
                vao = self.ctx.vertex_array(program, [(vb, "3f", "in_pos")], index_buffer=ib,
                                            index_element_size=4)
            stride = FLOATS * 4
            base = first * stride
            for j, name in enumerate(("i_m0", "i_m1", "i_m2", "i_m3")):
                vao.bind(program[name].location, "f", instances, "4f", offset=base + 16 * j,
                         stride=stride, divisor=1)
            vao.bind(program["i_colour"].location, "f", instances, "4f", offset=base + 64,
                     stride=stride, divisor=1)
            if "i_shine" in program:
                vao.bind(program["i_shine"].location, "f", instances, "1f", offset=base + 80,
                         stride=stride, divisor=1)
            g.vaos[key] = vao
        return vao

    # ---------------------------------------------------------------- render
    def render(self, realisation) -> np.ndarray:
        """The picture of a realisation: `prepare`, `submit`, `fetch`."""
        job = self.prepare(realisation)
        while self._in_flight:      # frames a pipelined caller left behind
            self.fetch()
        self.submit(job)
        return self.fetch()

    def prepare(self, realisation) -> "_Job":
        """The CPU side of a frame (no GL call): batches, view, lights, the instance data.

        The render loop prepares frame n+1 while Mesa's threads still draw
        frame n: `prepare(n+1)`, `fetch()` (n), `submit(n+1)`. Everything read
        from the realisation is read here, so it may change afterwards.
        """
        if self._closed:
            raise CharliError("this gl renderer is closed")
        self.check_types(realisation)
        lay, changed = self._layout_for(realisation)
        world = realisation.world
        view = view_for(realisation, self.size, lay.batches, self.camera, chunk=CHUNK)
        batches = lay.batches
        total = sum(len(b.indices) for b in batches)
        if changed or len(self._data) < total:
            self._data = np.zeros((max(total, 1), FLOATS), dtype=np.float32)
        data = self._data
        # where each batch's instances go in the buffer, opaque first, transparent last
        order = [b for b in batches if not b.transparent] + [b for b in batches if b.transparent]
        draws = []
        first = 0
        for b in order:
            idx = b.indices
            k = len(idx)
            if k > 1 and (b.transparent or b.kind == FILL):
                # opaque surfaces near to far, so that hidden fragments fail the depth test before
                # they are shaded; transparent ones far to near, so that they blend in order
                d = np.empty(k)
                for s in range(0, k, CHUNK):
                    d[s:s + CHUNK] = view.depth(world[idx[s:s + CHUNK], :3, 3])
                if b.transparent:
                    np.negative(d, out=d)
                idx = idx[np.argsort(d, kind="stable")]
                del d
            block = data[first:first + k]
            # gathered a chunk at a time: a million instances' float64 matrices would be a
            # temporary of 128 MB, a chunk's is 4 MB
            sides = set()
            for s in range(0, k, CHUNK):
                part = idx[s:s + CHUNK]
                m = rows(world, part)   # (a view, when the chunk is one run of the primitives)
                if b.kind == FILL:
                    sides.add(handedness(m))
                out = block[s:s + len(part)]
                out[:, :16].reshape(len(part), 4, 4)[...] = m.transpose(0, 2, 1)  # (column-major, cast in one pass)
                out[:, 16:20] = lay.colours[part]
                out[:, 20] = lay.shininess[part]
            cull = b.info.orientation * (sides.pop() if len(sides) == 1 else 0) if b.kind == FILL else 0
            per_pixel = b.kind == FILL and bool((block[:, 20] >= 0.0).any())
            draws.append((b, first, k, cull, per_pixel))
            first += k
        dropped = self._cache.prune()   # geometries the last two frames did not use
        return _Job(view, scene_lights(realisation, view), draws, total, changed, dropped)

    @property
    def in_flight(self) -> int:
        """How many frames are submitted and not fetched (at most 2)."""
        return len(self._in_flight)

    def submit(self, job: "_Job") -> None:
        """Upload a prepared frame's instance data (one buffer write) and draw it; Mesa's threads
        draw while the caller goes on. Two frames may be in flight; a third fetches the oldest
        first (and drops its picture: fetch before submitting a third)."""
        if len(self._in_flight) == SLOTS:
            self.fetch()
        for info in job.dropped:
            g = self._gpu.pop(id(info.geometry), None)
            if g is not None:
                g.release()
        slot = self._slot
        self._ensure_capacity(slot, job.total)
        if job.total:
            self._instances[slot].write(memoryview(self._data[:job.total]).cast("B"))
        self._draw(slot, job.view, job.lights, job.draws)
        if job.changed:
            give_back()   # what laying out and first drawing a new set of batches freed (see give_back)
        self._in_flight.append(slot)
        self._slot = (slot + 1) % SLOTS
        self.stats = {"instances": job.total, "draw_calls": len(job.draws), "geometries": len(self._gpu),
                      "layout_rebuilt": int(job.changed)}

    def fetch(self) -> np.ndarray:
        """The picture of the oldest frame in flight (waits for it to be drawn)."""
        if not self._in_flight:
            raise CharliError("no frame submitted to fetch")
        slot = self._in_flight.pop(0)
        return self._read(self._targets[slot])

    def _draw(self, slot, view, lights, draws) -> None:
        mgl, ctx = self._mgl, self.ctx
        fbo = self._msaa if self._msaa is not None else self._targets[slot]
        fbo.use()
        ctx.viewport = (0, 0, *self.size)
        ctx.clear(*self.background, 1.0, depth=1.0)
        ctx.enable(mgl.DEPTH_TEST)
        ctx.blend_func = mgl.SRC_ALPHA, mgl.ONE_MINUS_SRC_ALPHA
        try:
            ctx.line_width = self.line_width
        except Exception:  # a driver without wide lines draws them one pixel wide
            pass
        # drawn upside down, so that the rows read back come top row first: no flip to copy
        flip = np.diag([1.0, -1.0, 1.0, 1.0])
        vp = np.ascontiguousarray((flip @ view.view_projection).T, dtype=np.float32).tobytes()
        for p in (*self._surfaces, self._flat):
            p["u_vp"].write(vp)
        point_lights = self._set_lights(view, lights)
        fbo.depth_mask = True
        for b, first, k, cull, per_pixel in draws:
            if k == 0:
                continue
            g = self._gpu_geometry(b.info)
            _, _, count = g.buffers_for(ctx, b.kind)
            if count == 0:
                continue
            # lighting per pixel where it varies over a face (point lights, highlights)
            per_pixel = b.kind == FILL and (per_pixel or point_lights)
            # back faces of closed, outward-facing surfaces are culled (mirrored instances: front);
            # counter-clockwise faces turn clockwise in the upside-down picture
            if cull:
                ctx.enable(mgl.CULL_FACE)
                ctx.front_face = "cw" if cull > 0 else "ccw"
            else:
                ctx.disable(mgl.CULL_FACE)
            # blending only where something is transparent: it costs on every sample
            if b.transparent:
                ctx.enable(mgl.BLEND)
            else:
                ctx.disable(mgl.BLEND)
            fbo.depth_mask = not b.transparent
            mode = mgl.TRIANGLES if b.kind == FILL else mgl.LINES
            self._vao(g, slot, b.kind, first, per_pixel).render(mode, vertices=count, instances=k)
        fbo.depth_mask = True
        ctx.disable(mgl.CULL_FACE | mgl.BLEND)
        ctx.front_face = "ccw"
        if self._msaa is not None:
            ctx.copy_framebuffer(self._targets[slot], self._msaa)   # resolve the samples
        if self._flush is not None:
            self._flush()   # Mesa's threads start drawing now, while the caller goes on

    def _set_lights(self, view, lights) -> bool:
        """Set the light uniforms; True when a point light is among them."""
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
        values = {"u_eye": tuple(float(x) for x in view.eye), "u_nlights": n,
                  "u_ambient": tuple(float(x) for x in ambient), "u_specular": SPECULAR}
        for p in self._surfaces:      # a program may not use every uniform (the compiler drops them)
            for name, value in values.items():
                if name in p:
                    p[name].value = value
            if "u_lpos" in p:
                p["u_lpos"].write(pos.tobytes())
                p["u_lcol"].write(col.tobytes())
        return any(light.kind == "point" for light in lights)

    def _read(self, fbo) -> np.ndarray:
        w, h = self.size
        buf = bytearray(w * h * 3)
        fbo.read_into(buf, components=3, alignment=1)
        return np.frombuffer(buf, dtype=np.uint8).reshape(h, w, 3)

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
