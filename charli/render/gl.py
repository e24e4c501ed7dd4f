"""The `gl` renderer, the default: OpenGL 3.3 through moderngl on a headless (EGL) context.

    with GLRenderer(size=(1280, 720)) as gl:
        pixels = gl.render(kernel.goto_frame(12))     # (720, 1280, 3) uint8, sRGB

What it draws: every surface and line primitive of the realisation, seen
through the scene's first camera (its `fov`, its world matrix) or, when the
scene has none, the default camera framing the scene (`camera.frame`; pass
`camera=` to hold one fixed over an animation, as the render loop does), in
the default look of `look.py`:

- lit by the scene's point, directional and ambient lights, or the default
  key, fill and rim rig with a hemisphere ambient (`lights.py`); shading in
  linear light (colours converted from sRGB by `charli.colour`), Blinn–Phong
  with the `colour`, `opacity` (blended; transparent instances are drawn
  after the opaque ones, back to front, without writing depth) and
  `shininess` attributes (no highlight when a primitive has none); flat
  normals (each polygon's plane, from the derivatives of the position);
  pictures written as sRGB;
- shadows from one light (the key, or the scene's brightest): a depth map
  from the light, looked up with percentage-closer filtering over a spiral
  of taps, each a bilinear comparison, so that shadow edges are soft;
- optionally, screen-space ambient occlusion (a depth pre-pass, then the
  occlusion of each pixel by its neighbours, scaling the ambient light) and
  a ground that only catches shadows (`look.Ground`);
- lines, polylines and `wireframe` edges as screen-space quads with
  anti-aliased edges, `linewidth` pixels wide at 720 lines (2 by default),
  scaled with the picture's smaller side.

Anti-aliasing is FXAA on the drawn picture by default; multisampling
(`samples=`) instead is resolved before the pixels are read.

How: the geometry of a record is a value shared by every instance and every
frame, so each geometry is uploaded once (its shared vertices and the
triangles of its polygons' fans; segments as quads), kept while frames use it,
and all instances of it are drawn in one instanced call, each instance's
model matrix, colour and shininess (a line's width) read from one instance
buffer. A frame's work is re-gathering the instance data from the
realisation's world matrices (`instancing.py`: opaque instances sorted near
to far, so that hidden fragments fail the depth test before they are shaded;
with the camera and what keeps still unchanged, only the moving ones), one write of
the instance buffer, the shadow map's depth pass, a draw call per geometry,
and the read-back. The shadow map's depth of the casters that keep still is
kept between frames (`still.py`): a frame copies it and draws only the
casters that moved over it; each frame in flight has a map of its own. Likewise
the picture of what keeps still is kept (`glkept.py`): with a view that
stays the same, a frame draws again only the tiles where a moving instance
or its shadow can be (`damage.py`), with the instances that reach them, and
reads back only those. Vertices carry only positions: llvmpipe shades vertices
on one thread, so a cube is 8 vertex runs an instance, not 24, and lighting
is done per pixel, where llvmpipe's threads share the work. Back faces of
closed, consistently outward surfaces are culled.

Pipelining: `render()` is `prepare()` (everything on the CPU, reading the
realisation), `submit()` (upload, draw, flush: Mesa's threads draw while the
caller goes on) and `fetch()` (read the oldest frame in flight). With two
instance buffers and two pictures, the render loop keeps two frames in
flight: frame n is drawn while frame n+1 is updated and prepared and frame
n-2 encoded. A frame's FXAA pass is submitted with the next frame (or when it
is fetched), because llvmpipe waits for a picture to be drawn before a draw
may read it: submitted at once, it would hold the caller until the frame is
drawn.

When no OpenGL context can be made, the error names the Debian packages
that provide EGL and Mesa's software rasteriser.
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np

from ..colour import srgb_to_linear
from ..errors import CharliError
from ..kernel.collector import give_back
from . import glsl
from .base import CAMERAS_AND_LIGHTS, DEFAULT_BACKGROUND, DEFAULT_SIZE, LINES, SURFACES, Renderer
from .camera import Camera, View, view_for
from .lights import scene_lights
from .look import DEFAULT, Look, line_pixels
from .scene import CHUNK, FILL, GeometryCache, contrast, depth_extent, layout, touch, world_bounds
from .shadows import ground_plane, poisson_taps, shadow_view
from .glcalls import gl_functions
from .glkept import KeptPicture
from .instancing import FLOATS, known_view, place
from .glresources import GPUGeometry, capacity, create_context, light_uniforms, set_uniforms
from .still import StillCasters

SLOTS = 2                 # frames in flight
FLIP = np.diag([1.0, -1.0, 1.0, 1.0])   # the picture is drawn upside down: rows read back top first
SPIRAL = 12               # occlusion samples a pixel at most (glsl.MAX_KERNEL)


class _Job(NamedTuple):
    """A frame prepared for drawing."""

    view: object
    lights: list
    draws: list
    total: int
    changed: bool
    dropped: list
    bounds: tuple | None      # (lo, hi): the box the shadows and the ground are fitted to
    still: int | None         # the still casters' version (`still.StillCasters`), or None: the map drawn whole
    shadow: tuple | None      # (the shadow map's `ShadowView`, the index of the light casting), or None
    vp: bytes                 # the view-projection matrix, as the programs read it
    kept: object              # how the kept picture is used (`glkept.KeptFrame`), or None: drawn whole
    written: int              # the rows of instance data written (the others are the last frame's)


class GLRenderer(Renderer):
    """OpenGL rendering through moderngl on a headless EGL context (Mesa llvmpipe on a CPU).

    size: (width, height); background: (r, g, b) (sRGB); samples: multisample
    anti-aliasing samples (0 or 1 for none; at most what the driver offers);
    camera: a `Camera` used when the scene has none (default: frame the
    scene's box every frame); look: a `look.Look` (shadows, occlusion, ground,
    the default line width); shadows, ssao, ground: switch those on (True) or
    off (False) over the look's; line_width: the default `linewidth` (pixels
    at 720 lines) over the look's; keep_still: keep the shadow map's depth of
    the casters that keep still between frames (`still.py`; the same pictures,
    drawn faster where most things keep still; on by default), or draw the map
    whole every frame; keep_picture: keep the picture of what keeps still and draw
    a frame again only where it changed (`glkept.py`; needs keep_still; not under
    multisampling or SSAO), or draw every frame whole. A frame gives the same bytes
    either way, first in a farm's chunk or after others (tests/render/
    test_still_shadows.py, test_kept_picture.py, test_farm.py).
    """

    name = "gl"
    accepts = SURFACES | LINES | CAMERAS_AND_LIGHTS

    def __init__(self, size=DEFAULT_SIZE, background=DEFAULT_BACKGROUND, *, samples: int = 0,
                 fxaa: bool = True, camera: Camera | None = None, look: Look = DEFAULT, shadows: bool | None = None,
                 ssao: bool | None = None, ground: bool | None = None, line_width: float | None = None,
                 keep_still: bool = True, keep_picture: bool = True) -> None:
        super().__init__(size, background)
        import moderngl

        self._mgl = moderngl
        self.look = look.with_options(shadows=shadows, ssao=ssao, ground=ground)
        self.line_width = float(line_width) if line_width is not None else self.look.linewidth
        self.ctx = create_context()
        ctx = self.ctx
        ctx.depth_func = "<"     # (GL's initial one, said: the kept picture sets another and back)
        self.camera = camera
        self.samples = max(0, min(int(samples), int(ctx.max_samples))) if samples and samples > 1 else 0
        program = ctx.program
        self._programs: dict[tuple, object] = {}   # surface and ground programs by combination
        self._line = program(vertex_shader=glsl.LINE_VERTEX, fragment_shader=glsl.LINE_FRAGMENT)
        self._depth = program(vertex_shader=glsl.DEPTH_VERTEX, fragment_shader=glsl.DEPTH_FRAGMENT)
        self._ground_depth = program(vertex_shader=glsl.GROUND_VERTEX, fragment_shader=glsl.DEPTH_FRAGMENT)
        self._occlusion = program(vertex_shader=glsl.SCREEN_VERTEX, fragment_shader=glsl.OCCLUSION_FRAGMENT)
        w, h = self.size
        # two of everything a frame is read from, so that one frame can be drawn by Mesa's threads
        # while the next is prepared and set up: pictures and instance buffers, by slot. Under
        # multisampling the frames share one multisampled target, each resolved into its slot's
        # picture as soon as it is drawn; Mesa rasterises the frames in the order they were
        # submitted, so the next frame's drawing into the shared target follows the resolve of the last
        self.fxaa = bool(fxaa) and not self.samples
        self._images: list = []
        self._msaa = None
        if self.samples:
            self._msaa = ctx.framebuffer([ctx.renderbuffer((w, h), 4, samples=self.samples)],
                                         ctx.depth_renderbuffer((w, h), samples=self.samples))
            self._targets = [ctx.framebuffer([ctx.renderbuffer((w, h), 4)]) for _ in range(SLOTS)]
        elif self.fxaa:
            # drawn into the slot's picture (the slots share a depth buffer), then anti-aliased into
            # the slot's target by the next submit or fetch, whichever comes first (`_finish`): llvmpipe
            # waits for a picture to be drawn before it lets a draw read it, and a frame's drawing
            # should go on while the caller prepares the next one and encodes the last
            depth = ctx.depth_renderbuffer((w, h))
            self._images = [ctx.texture((w, h), 4) for _ in range(SLOTS)]
            for image in self._images:
                image.repeat_x = image.repeat_y = False
            self._canvases = [ctx.framebuffer([image], depth) for image in self._images]
            self._targets = [ctx.framebuffer([ctx.renderbuffer((w, h), 4)]) for _ in range(SLOTS)]
        else:
            self._msaa = None
            self._targets = [ctx.framebuffer([ctx.renderbuffer((w, h), 4)], ctx.depth_renderbuffer((w, h)))
                             for _ in range(SLOTS)]
        if not self.fxaa:
            self._canvases = [self._msaa if self._msaa is not None else self._targets[s] for s in range(SLOTS)]
        # what the surfaces sample: the shadow map (unit 1) and the occlusion (unit 2), or stand-ins
        self._no_shadow = ctx.depth_texture((1, 1), data=np.ones(1, dtype=np.float32).tobytes())
        self._no_ao = ctx.texture((1, 1), 1, data=b"\xff")
        self._shadow_maps: list = []
        self._shadow_fbos: list = []
        sh = self.look.shadows
        if sh is not None:
            # a map a slot: the next frame's shadow pass (with the still map's copy, a blit outside
            # moderngl's tracking) never writes the map a frame still in flight reads
            for _ in range(SLOTS):
                shadow_map = ctx.depth_texture((sh.size, sh.size))
                shadow_map.compare_func = "<="
                shadow_map.filter = (moderngl.LINEAR, moderngl.LINEAR)
                shadow_map.repeat_x = shadow_map.repeat_y = False
                self._shadow_maps.append(shadow_map)
                self._shadow_fbos.append(ctx.framebuffer(depth_attachment=shadow_map))
            # the depth of the casters that keep still, copied into the frame's map (see still.py)
            self._still_map = ctx.depth_texture((sh.size, sh.size))
            self._still_map.compare_func = "<="     # (the kept picture's shadow map)
            self._still_map.filter = (moderngl.LINEAR, moderngl.LINEAR)
            self._still_map.repeat_x = self._still_map.repeat_y = False
            self._still_fbo = ctx.framebuffer(depth_attachment=self._still_map)
        self._ao_depth = self._ao_depth_fbo = self._ao = self._ao_fbo = None
        if self.look.occlusion is not None:
            self._ao_depth = ctx.depth_texture((w, h))
            self._ao_depth.repeat_x = self._ao_depth.repeat_y = False
            self._ao_depth.filter = (moderngl.NEAREST, moderngl.NEAREST)
            self._ao_depth.compare_func = ""     # read as depth values, not compared
            self._ao_depth_fbo = ctx.framebuffer(depth_attachment=self._ao_depth)
            self._ao = ctx.texture((w, h), 1)
            self._ao.repeat_x = self._ao.repeat_y = False
            self._ao_fbo = ctx.framebuffer([self._ao])
        quad = ctx.buffer(np.array([-1, -1, 1, -1, -1, 1, 1, 1], dtype=np.float32).tobytes())
        self._quad = quad
        self._ground_depth_vao = ctx.vertex_array(self._ground_depth, [(quad, "2f", "in_pos")])
        self._screen_vao = ctx.vertex_array(self._occlusion, [(quad, "2f", "in_pos")])
        self._fxaa = program(vertex_shader=glsl.SCREEN_VERTEX, fragment_shader=glsl.FXAA_FRAGMENT)
        self._fxaa_vao = ctx.vertex_array(self._fxaa, [(quad, "2f", "in_pos")])
        self._cache = GeometryCache()
        self._flush, self._copy_depth = gl_functions()
        self.keep_still = bool(keep_still) and self._copy_depth is not None
        # the kept picture: not under multisampling (the frames share one target) nor occlusion
        # (a screen-space pass: it reads beyond the damaged tiles)
        self.keep_picture = (bool(keep_picture) and self.keep_still and not self.samples
                             and self.look.occlusion is None)
        self._kept = KeptPicture(ctx, self.size, self.background, self._fxaa, self.look, self.fxaa) \
            if self.keep_picture else None
        self._kept_finish: dict[int, np.ndarray] = {}   # slot -> the quads its anti-aliasing draws
        self._shown: dict[int, tuple | None] = {}  # slot -> (the rectangles read back, the kept picture's pixels)
        self._drawn = self._kept_redrawn = 0
        self._still = StillCasters()
        self._still_drawn: tuple | None = None    # what the still map holds: (version, light's view)
        self._cast = self._still_redrawn = 0
        self._last_vp: bytes | None = None        # the light's view of the last shadow pass
        self._gpu: dict[int, GPUGeometry] = {}
        # instance buffers: ("frame", slot) every instance of a slot's frame, ("part", slot) those
        # drawn in its damaged tiles, "kept" those of the kept picture
        self._instances: dict = {}
        self._capacity: dict = {}                 # instances each holds
        self._slot = 0                            # the slot the next frame is drawn into
        self._in_flight: list[int] = []           # slots submitted and not fetched, oldest first
        self._unfinished: list[int] = []          # slots drawn whose anti-aliasing pass is not yet submitted
        self._data = np.zeros((0, FLOATS), dtype=np.float32)
        self._linear = np.zeros((0, 4), dtype=np.float32)
        self._layout_key: tuple | None = None
        self._drawn_update = -2  # the kernel update of the realisation laid out last
        self._follows = False
        self._layout = None
        self._layout_serial = 0   # counts the layouts made
        self._known = None        # what a frame reuses of the last for the still instances (`prepare`)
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
        self._follows = follows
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
        lay = layout(prims, attrs, self._cache, line_default=contrast(self.background),
                     width_default=self.line_width)
        self._layout, self._layout_key = lay, (list(prims), list(attrs))
        self._layout_serial += 1
        # shading is in linear light: the colours as written (sRGB) converted once a layout
        linear = np.empty_like(lay.colours)
        linear[:, :3] = srgb_to_linear(lay.colours[:, :3]) if len(linear) else 0.0
        linear[:, 3] = lay.colours[:, 3]
        self._linear = linear
        return lay, True

    def _gpu_geometry(self, info) -> GPUGeometry:
        g = self._gpu.get(id(info.geometry))
        if g is None or g.info is not info:
            if g is not None:
                g.release()
            g = self._gpu[id(info.geometry)] = GPUGeometry(info)
        return g

    def _ensure_capacity(self, tag, n: int) -> bool:
        """Grow an instance buffer to hold n instances; True when it was reallocated."""
        if n <= self._capacity.get(tag, 0):
            return False
        cap = capacity(n)
        if tag in self._instances:
            self._instances[tag].release()
        self._instances[tag] = self.ctx.buffer(reserve=cap * FLOATS * 4, dynamic=True)
        self._capacity[tag] = cap
        for g in self._gpu.values():   # their vertex arrays point into the old buffer
            for key in [k for k in g.vaos if k[0] == tag]:
                g.vaos.pop(key).release()
        return True

    def _upload(self, tag, draws, rows: np.ndarray) -> int:
        """The instance data of `rows` (a mask of the frame's rows) into buffer `tag`, each of the
        frame's `draws` at the place it has in the frame's buffer (so that vertex arrays are kept
        across frames); the number of instances written."""
        self._ensure_capacity(tag, len(rows))
        buf, stride, n = self._instances[tag], FLOATS * 4, 0
        for _, first, k, _, _, _ in draws:
            chosen = self._data[first:first + k][rows[first:first + k]]
            if len(chosen):
                buf.write(chosen.tobytes(), offset=first * stride)
                n += len(chosen)
        return n

    def _vao(self, g: GPUGeometry, tag, kind: str, first: int, program):
        instances = self._instances[tag]
        key = (tag, kind, first, id(program))
        vao = g.vaos.get(key)
        if vao is None:
            vb, ib, _ = g.buffers_for(self.ctx, kind)
            if kind == FILL:
                vao = self.ctx.vertex_array(program, [(vb, "3f", "in_pos")], index_buffer=ib, index_element_size=4)
            else:
                vao = self.ctx.vertex_array(program, [(vb, "3f 3f 2f", "in_a", "in_b", "in_corner")],
                                            index_buffer=ib, index_element_size=4)
            stride = FLOATS * 4
            base = first * stride
            for j, name in enumerate(("i_m0", "i_m1", "i_m2", "i_m3")):
                vao.bind(program[name].location, "f", instances, "4f", offset=base + 16 * j,
                         stride=stride, divisor=1)
            if "i_colour" in program:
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
        batches = lay.batches
        total = sum(len(b.indices) for b in batches)
        if changed or len(self._data) < total:
            self._data = np.zeros((max(total, 1), FLOATS), dtype=np.float32)
        data = self._data
        # where each batch's instances go in the buffer, opaque first, transparent last
        order = [b for b in batches if not b.transparent] + [b for b in batches if b.transparent]
        moving = self._still.follow(realisation, self._follows, changed) if self.keep_still else None
        # with the instances that keep still known and a camera fixed, a frame after one seen with
        # that camera reuses what it worked out for them: their order, their rows of instance data,
        # their depth range; only the moving ones are placed again
        camera = Camera.of(realisation) or self.camera
        key = None if moving is None or camera is None else \
            (self._layout_serial, self._still.version, camera.matrix.tobytes(), camera.fov)
        known = self._known if self._known is not None and self._known[0] == key else None
        if known is None:
            view = view_for(realisation, self.size, batches, self.camera, chunk=CHUNK)
        else:
            view = known_view(camera, self.size, batches, world, moving, known)
        draws, placed, keep = [], [], {}
        first, written = 0, 0
        for b in order:
            k = len(b.indices)
            idx, still, sides, wrote = place(b, data[first:first + k], world, lay, self._linear, view, moving,
                                             None if known is None else known[1].get(id(b)),
                                             None if key is None else keep)
            written += wrote
            cull = b.info.orientation * (next(iter(sides)) if len(sides) == 1 else 0) if b.kind == FILL else 0
            specular = b.kind == FILL and bool((data[first:first + k, 20] >= 0.0).any())   # (a highlight costs a pow)
            draws.append((b, first, k, cull, specular, still))
            placed.append(idx)
            first += k
        if key is None:
            self._known = None    # (this frame's rows are not what it held)
        elif known is None:
            still_part = [b._replace(indices=keep[id(b)][0]) for b in batches if id(b) in keep]
            self._known = (key, keep, depth_extent(still_part, world, View(camera, self.size), CHUNK))
        dropped = self._cache.prune()   # geometries the last two frames did not use
        bounds = None
        if self.look.shadows is not None or self.look.ground is not None:
            bounds = self._bounds(view, batches, world)
        lights = scene_lights(realisation, view)
        shadow = self._shadow_view(lights, bounds)
        # drawn upside down, so that the rows read back come top row first: no flip to copy
        vp = np.ascontiguousarray((FLIP @ view.view_projection).T, dtype=np.float32).tobytes()
        job = _Job(view, lights, draws, total, changed, dropped, bounds,
                   None if moving is None else self._still.version, shadow, vp, None, written)
        if moving is not None and self.keep_picture:
            job = job._replace(kept=self._kept.plan(job, lay, world, moving, placed, self._layout_serial))
        return job

    def _shadow_view(self, lights, bounds):
        """(the shadow map's view, the index of the light casting), or None: no shadows."""
        sh = self.look.shadows
        if sh is None or bounds is None:
            return None
        casters = [i for i, light in enumerate(lights) if light.shadows]
        if not casters:
            return None
        ground_y = ground_plane(bounds[0], bounds[1], self.look.ground.reach)[0][1] \
            if self.look.ground is not None else None
        sv = shadow_view(lights[casters[0]], bounds[0], bounds[1], sh.size, ground_y)
        return None if sv is None else (sv, casters[0])

    @staticmethod
    def _bounds(view, batches, world):
        """The box the shadow map and the ground are fitted to: the default camera's (the scene's
        box over the animation when it is held, so shadows keep still; this frame's otherwise), or
        for a scene's own camera this frame's instances' boxes."""
        extent = view.camera.extent
        if extent is not None:
            return np.asarray(extent[0], dtype=np.float64), np.asarray(extent[1], dtype=np.float64)
        return world_bounds(batches, world)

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
        for s in self._unfinished:   # the last frame's anti-aliasing: drawn by now, while the caller worked
            self._finish(s)
        self._unfinished.clear()
        slot = self._slot
        self._ensure_capacity(("frame", slot), job.total)
        if job.total:
            self._instances[("frame", slot)].write(memoryview(self._data[:job.total]).cast("B"))
        uploaded = job.total
        kept = job.kept
        if kept is not None:
            if kept.key != self._kept.drawn:
                uploaded += self._upload("kept", job.draws, kept.still_rows)
            uploaded += self._upload(("part", slot), job.draws, kept.rows)
        self._cast, self._still_redrawn, self._kept_redrawn = 0, 0, 0
        shadowed = self._draw(slot, job)
        if job.changed:
            give_back()   # what laying out and first drawing a new set of batches freed (see give_back)
        self._in_flight.append(slot)
        self._slot = (slot + 1) % SLOTS
        self.stats = {"instances": job.total, "draw_calls": len(job.draws), "geometries": len(self._gpu),
                      "layout_rebuilt": int(job.changed), "shadow_casters": int(shadowed),
                      "shadow_instances_drawn": self._cast, "still_map_drawn": self._still_redrawn,
                      "instances_placed": job.written, "instances_uploaded": uploaded,
                      "picture_instances_drawn": self._drawn,
                      "kept_picture_drawn": self._kept_redrawn,
                      "damaged_tiles": kept.tiles if kept is not None else -1}

    def fetch(self) -> np.ndarray:
        """The picture of the oldest frame in flight (waits for it to be drawn)."""
        if not self._in_flight:
            raise CharliError("no frame submitted to fetch")
        slot = self._in_flight.pop(0)
        if slot in self._unfinished:
            self._unfinished.remove(slot)
            self._finish(slot)
        shown = self._shown.pop(slot, None)
        if shown is None:
            return self._read(self._targets[slot])
        # over the kept picture: its pixels, but where this frame drew again (one read of the box
        # around those rectangles, laid over a copy a rectangle at a time)
        shown, kept = shown
        out = kept.copy()            # (the kept picture this frame was drawn over)
        if len(shown):
            x0, y0 = shown[:, :2].min(axis=0).tolist()
            x1, y1 = shown[:, 2:].max(axis=0).tolist()
            part = self._read(self._targets[slot], (x0, y0, x1 - x0, y1 - y0))
            for a, b, c, d in (shown - (x0, y0, x0, y0)).tolist():
                out[y0 + b:y0 + d, x0 + a:x0 + c] = part[b:d, a:c]
        return out

    # ---------------------------------------------------------------- drawing
    def _fills(self, tag, draws, program, cull: bool = False, part: str = "all") -> int:
        """Every opaque filled batch with `program` (the depth passes), back faces culled where they
        can be when `cull` (the picture is not flipped there: counter-clockwise is front); `part`
        "still" or "moving" draws only the instances that keep still or those that moved. Returns
        the number of instances drawn."""
        ctx, mgl = self.ctx, self._mgl
        ctx.disable(mgl.CULL_FACE)
        drawn = 0
        for b, first, k, side, _, still in draws:
            if part == "still":
                k = still
            elif part == "moving":
                first, k = first + still, k - still
            if k == 0 or b.kind != FILL or b.transparent:
                continue
            if cull:
                if side:
                    ctx.enable(mgl.CULL_FACE)
                    ctx.front_face = "ccw" if side > 0 else "cw"
                else:
                    ctx.disable(mgl.CULL_FACE)
            g = self._gpu_geometry(b.info)
            _, _, count = g.buffers_for(self.ctx, FILL)
            if count:
                self._vao(g, tag, FILL, first, program).render(self._mgl.TRIANGLES, vertices=count, instances=k)
                drawn += k
        return drawn

    def _shadow_pass(self, slot, job):
        """Draw the shadow map of the light that casts shadows; its view and index, or None."""
        if job.shadow is None:
            return None
        sh, sv = self.look.shadows, job.shadow[0]
        tag = ("frame", slot)
        ctx = self.ctx
        target = self._shadow_fbos[slot]
        vp = np.ascontiguousarray(sv.matrix.T, dtype=np.float32).tobytes()
        ctx.enable(self._mgl.DEPTH_TEST)
        ctx.polygon_offset = (1.5, 2.0)
        self._depth["u_vp"].write(vp)
        # a light's view that moves every frame (the box of a camera fitted to each frame) would
        # have the still map drawn every frame too: it is kept from the second frame of a view on
        follows_view, self._last_vp = vp == self._last_vp, vp
        if job.still is None or (not follows_view and self._still_drawn != (job.still, vp)):
            target.use()
            ctx.viewport = (0, 0, sh.size, sh.size)
            target.clear(depth=1.0)
            self._cast = self._fills(tag, job.draws, self._depth, cull=True)   # (open surfaces cast from both sides)
        else:
            # the still casters' depth, drawn when they or the light's view changed, copied into the
            # frame's map; the casters that moved drawn over it
            if self._still_drawn != (job.still, vp):
                self._still_fbo.use()
                ctx.viewport = (0, 0, sh.size, sh.size)
                self._still_fbo.clear(depth=1.0)
                self._cast = self._fills(tag, job.draws, self._depth, cull=True, part="still")
                self._still_drawn, self._still_redrawn = (job.still, vp), 1
            self._copy_depth(target, self._still_fbo, sh.size)
            target.use()
            ctx.viewport = (0, 0, sh.size, sh.size)
            self._cast += self._fills(tag, job.draws, self._depth, cull=True, part="moving")
        ctx.polygon_offset = (0.0, 0.0)
        ctx.disable(self._mgl.CULL_FACE)
        return job.shadow

    def _ground_at(self, job):
        return ground_plane(job.bounds[0], job.bounds[1], self.look.ground.reach)

    def _occlusion_pass(self, slot, job, vp: bytes, flip) -> bool:
        """Draw the depth pre-pass and the occlusion texture; False when there is no occlusion."""
        occ = self.look.occlusion
        if occ is None:
            return False
        ctx, mgl = self.ctx, self._mgl
        self._ao_depth_fbo.use()
        ctx.viewport = (0, 0, *self.size)
        self._ao_depth_fbo.clear(depth=1.0)
        ctx.enable(mgl.DEPTH_TEST)
        ctx.disable(mgl.CULL_FACE)
        self._depth["u_vp"].write(vp)
        self._fills(("frame", slot), job.draws, self._depth)
        if self.look.ground is not None and job.bounds is not None:
            centre, half = self._ground_at(job)
            set_uniforms(self._ground_depth, {"u_vp": vp, "u_centre": tuple(centre), "u_half": half})
            self._ground_depth_vao.render(mgl.TRIANGLE_STRIP)
        self._ao_fbo.use()
        ctx.disable(mgl.DEPTH_TEST)
        self._ao_depth.use(location=3)
        view = job.view
        size = max(float(np.linalg.norm(job.bounds[1] - job.bounds[0])), 1e-6) if job.bounds is not None \
            else max(view.far - view.near, 1e-6) / 4
        kernel = np.zeros((glsl.MAX_KERNEL, 2), dtype=np.float32)
        kernel[:SPIRAL] = poisson_taps(SPIRAL, 1.0)
        set_uniforms(self._occlusion, {
            "u_depth": 3, "u_viewport": tuple(float(x) for x in self.size),
            "u_unproject": np.ascontiguousarray(np.linalg.inv(flip @ view.projection).T, dtype=np.float32).tobytes(),
            "u_radius": occ.radius * size, "u_focal": view.focal * self.size[1] / 2.0,
            "u_strength": occ.strength, "u_kernel": kernel, "u_nkernel": min(occ.samples, SPIRAL)})
        self._screen_vao.render(mgl.TRIANGLE_STRIP)
        return True

    def _draw(self, slot, job) -> bool:
        """Draw a frame into its slot's picture; True when a shadow map was drawn."""
        mgl, ctx = self._mgl, self.ctx
        view = job.view
        shadow = self._shadow_pass(slot, job)
        vp = job.vp
        occluded = self._occlusion_pass(slot, job, vp, FLIP)
        (self._ao if occluded else self._no_ao).use(location=2)
        common, kinds, shadowed = light_uniforms(view, job.lights, shadow, self.look.shadows)
        common.update({"u_vp": vp, "u_viewport": tuple(float(x) for x in self.size), "u_shadow_map": 1,
                       "u_ao": 2, "u_scale": line_pixels(1.0, self.size)})
        self._frame_uniforms, self._set = common, set()
        set_uniforms(self._line, common)
        taps = min(self.look.shadows.taps, glsl.MAX_TAPS) if shadow is not None else 0
        look = (kinds, shadowed, taps, occluded)
        fbo, kept = self._canvases[slot], job.kept
        if kept is None:
            fbo.use()
            ctx.viewport = (0, 0, *self.size)
            ctx.clear(*self.background, 1.0, depth=1.0)
            (self._shadow_maps[slot] if shadow is not None else self._no_shadow).use(location=1)
            self._drawn = self._scene(fbo, ("frame", slot), job, job.draws, shadow, look)
        else:
            if kept.key != self._kept.drawn:
                # the instances that keep still, with the still casters' shadows (and anti-aliased)
                canvas = self._kept.canvas
                canvas.use()
                ctx.viewport = (0, 0, *self.size)
                ctx.clear(*self.background, 1.0, depth=1.0)
                (self._still_map if shadow is not None else self._no_shadow).use(location=1)
                self._scene(canvas, "kept", job, kept.still_draws, shadow, look)
                if self.fxaa:
                    self._smooth(self._kept.smooth, self._kept.image)
                    self._fxaa_vao.render(mgl.TRIANGLE_STRIP)
                self._kept.pixels = self._read(self._kept.smooth if self.fxaa else canvas)
                self._kept.drawn, self._kept_redrawn = kept.key, 1
            self._kept.begin(fbo, slot, kept.reset)
            (self._shadow_maps[slot] if shadow is not None else self._no_shadow).use(location=1)
            self._drawn = self._scene(fbo, ("part", slot), job, kept.draws, shadow, look)
        self._shown[slot] = None if kept is None else (kept.shown, self._kept.pixels)
        if self.fxaa:
            self._unfinished.append(slot)   # anti-aliased by `_finish`
            self._kept_finish[slot] = kept.smooth if kept is not None else None
        elif self._msaa is not None:
            ctx.copy_framebuffer(self._targets[slot], self._msaa)   # resolve the samples
        if self._flush is not None:
            self._flush()   # Mesa's threads start drawing now, while the caller goes on
        return shadow is not None

    def _scene(self, fbo, tag, job, draws, shadow, look) -> int:
        """The draws of instance buffer `tag` and the ground into `fbo` (its depth and colour as they
        are); the number of instances drawn."""
        mgl, ctx = self._mgl, self.ctx
        kinds, shadowed, taps, occluded = look
        ctx.enable(mgl.DEPTH_TEST)
        ctx.blend_func = mgl.SRC_ALPHA, mgl.ONE_MINUS_SRC_ALPHA
        fbo.depth_mask = True
        drawn = 0
        ground_drawn = self.look.ground is None or job.bounds is None
        for b, first, k, cull, specular, _ in draws:
            if not ground_drawn and b.transparent:
                self._draw_ground(job, shadow, taps, occluded)
                ground_drawn = True
            if k == 0:
                continue
            g = self._gpu_geometry(b.info)
            _, _, count = g.buffers_for(ctx, b.kind)
            if count == 0:
                continue
            # back faces of closed, outward-facing surfaces are culled (mirrored instances: front);
            # counter-clockwise faces turn clockwise in the upside-down picture
            if cull:
                ctx.enable(mgl.CULL_FACE)
                ctx.front_face = "cw" if cull > 0 else "ccw"
            else:
                ctx.disable(mgl.CULL_FACE)
            # blending only where something is transparent or a line's edge fades: it costs on every sample
            if b.transparent or b.kind != FILL:
                ctx.enable(mgl.BLEND)
            else:
                ctx.disable(mgl.BLEND)
            fbo.depth_mask = not b.transparent
            program = self._program("surface", kinds, shadowed, specular, taps, occluded) if b.kind == FILL \
                else self._line
            self._vao(g, tag, b.kind, first, program).render(mgl.TRIANGLES, vertices=count, instances=k)
            drawn += k
        if not ground_drawn:
            self._draw_ground(job, shadow, taps, occluded)
        fbo.depth_mask = True
        ctx.disable(mgl.CULL_FACE | mgl.BLEND)
        ctx.front_face = "ccw"
        return drawn

    def _smooth(self, target, image) -> None:
        """Ready FXAA to read `image` into `target`."""
        ctx, mgl = self.ctx, self._mgl
        target.use()
        ctx.viewport = (0, 0, *self.size)
        ctx.disable(mgl.DEPTH_TEST | mgl.CULL_FACE | mgl.BLEND)
        image.use(location=4)
        set_uniforms(self._fxaa, {"u_image": 4, "u_texel": (1.0 / self.size[0], 1.0 / self.size[1])})

    def _finish(self, slot: int) -> None:
        """Anti-alias a slot's drawn picture into its target (FXAA; over a kept picture, only around
        the damaged tiles), and flush."""
        quads = self._kept_finish.pop(slot, None)
        self._smooth(self._targets[slot], self._images[slot])
        if quads is None:
            self._fxaa_vao.render(self._mgl.TRIANGLE_STRIP)
        else:
            self._kept.finish(self._targets[slot], slot, quads)
        if self._flush is not None:
            self._flush()

    def _program(self, what: str, *combination):
        """The surface or ground program of a combination (made once), its frame's uniforms set."""
        key = (what, *combination)
        got = self._programs.get(key)
        if got is None:
            if what == "surface":
                got = self.ctx.program(vertex_shader=glsl.SURFACE_VERTEX,
                                       fragment_shader=glsl.surface_fragment(*combination))
            else:
                prog = self.ctx.program(vertex_shader=glsl.GROUND_VERTEX,
                                        fragment_shader=glsl.ground_fragment(*combination))
                got = (prog, self.ctx.vertex_array(prog, [(self._quad, "2f", "in_pos")]))
            self._programs[key] = got
        program = got if what == "surface" else got[0]
        if key not in self._set:
            set_uniforms(program, self._frame_uniforms)
            self._set.add(key)
        return got

    def _draw_ground(self, job, shadow, taps: int, occluded: bool) -> None:
        """The ground under the opaque surfaces: depth tested, writing no depth; only where a shadow
        or the occlusion can darken it (else it is the background)."""
        centre, half = self._ground_at(job)
        if job.view.eye[1] <= centre[1]:
            return   # seen from below: it would hide what stands on it
        lit_from_above = shadow is not None and shadow[0].towards[1] > 0.0
        if not lit_from_above and not occluded:
            return
        ctx, mgl = self.ctx, self._mgl
        program, vao = self._program("ground", taps if lit_from_above else 0, occluded)
        set_uniforms(program, {"u_centre": tuple(centre), "u_half": half, "u_darkness": self.look.ground.darkness,
                            "u_background": tuple(float(x) for x in srgb_to_linear(self.background))})
        ctx.disable(mgl.CULL_FACE | mgl.BLEND)
        ctx.depth_mask = False
        vao.render(mgl.TRIANGLE_STRIP)
        ctx.depth_mask = True

    def _read(self, fbo, box=None) -> np.ndarray:
        """The pixels of `fbo` (of the box (x, y, w, h) of it), top row first."""
        w, h = self.size if box is None else box[2:]
        buf = bytearray(w * h * 3)
        fbo.read_into(buf, components=3, alignment=1, viewport=box)
        return np.frombuffer(buf, dtype=np.uint8).reshape(h, w, 3)

    def close(self) -> None:
        if self._closed:
            return
        self._closed = True
        for g in self._gpu.values():
            g.release()
        self._gpu.clear()
        if self._kept is not None:
            self._kept.release()
        try:
            self.ctx.release()
        except Exception:
            pass
