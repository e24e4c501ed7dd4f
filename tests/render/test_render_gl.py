"""The gl renderer: pictures checked for what they show, not for exact pixels."""

import numpy as np
import pytest

import charli
from charli.errors import CharliError
from charli.kernel.registry import Registry
from charli.types.base import Geometry, Primitive
from render_helpers import box, centroid, example, ink

FRONT = "camera(45) lookat(<0, 0, 5>, <0, 0, 0>);\n"


def render(gl, text, frame=0, **options):
    r = gl(**options)
    return r.render(charli.loads(text).goto_frame(frame))


def test_picture_is_rgb_uint8_of_the_asked_size(gl):
    px = render(gl, "cube(1);", size=(96, 64))
    assert px.shape == (64, 96, 3) and px.dtype == np.uint8


def test_a_cube_in_front_of_the_camera_covers_the_middle_and_not_the_borders(gl):
    px = render(gl, FRONT + "cube(1);")
    drawn = ink(px)
    h, w = drawn.shape
    # at distance 5 with a 45° fov the half-height seen is 5 tan 22.5° = 2.07: the cube spans 24% of it
    assert drawn[int(h * 0.42):int(h * 0.58), int(w * 0.45):int(w * 0.55)].all()
    assert not drawn[: int(h * 0.3)].any() and not drawn[int(h * 0.7):].any()
    assert not drawn[:, : int(w * 0.3)].any() and not drawn[:, int(w * 0.7):].any()
    x0, y0, x1, y1 = box(drawn)
    assert abs((x0 + x1) / 2 - w / 2) < 3 and abs((y0 + y1) / 2 - h / 2) < 3


def test_the_fov_sizes_the_picture(gl):
    narrow = ink(render(gl, "camera(20) lookat(<0, 0, 5>, <0, 0, 0>); cube(1);")).sum()
    wide = ink(render(gl, "camera(60) lookat(<0, 0, 5>, <0, 0, 0>); cube(1);")).sum()
    assert narrow > 4 * wide


def test_a_colour_attribute_shows_in_the_pixels(gl):
    px = render(gl, FRONT + "cube(1) colour(1, 0, 0);").astype(int)
    r, g, b = px[60, 80]
    assert r > 100 and g < 30 and b < 30
    px = render(gl, FRONT + "colour(0, 0.5, 1); cube(1);").astype(int)
    r, g, b = px[60, 80]
    assert b > g > r


def test_moving_the_camera_moves_the_object_on_screen(gl):
    left = ink(render(gl, "camera(45) lookat(<1, 0, 5>, <1, 0, 0>); cube(1);"))
    right = ink(render(gl, "camera(45) lookat(<-1, 0, 5>, <-1, 0, 0>); cube(1);"))
    up = ink(render(gl, "camera(45) lookat(<0, -1, 5>, <0, -1, 0>); cube(1);"))
    assert centroid(left)[0] < 60 and centroid(right)[0] > 100
    assert centroid(up)[1] < 45


def test_an_animated_camera_moves_the_object_between_frames(gl):
    text = "camera(45) lookat(<{0 at 0 sec linear 2 at 1 sec}, 0, 5>, <{0 at 0 sec linear 2 at 1 sec}, 0, 0>);" \
           " cube(1);"
    k = charli.loads(text)
    r = gl()
    x0 = centroid(ink(r.render(k.goto_frame(0))))[0]
    x1 = centroid(ink(r.render(k.goto_frame(24))))[0]
    assert x0 == pytest.approx(80, abs=2) and x1 < x0 - 30


def test_without_a_camera_the_default_one_frames_the_scene(gl):
    for text in ("cube(1);", "cube(1) scale(20, 1, 1) translatey(7);", "sphere(0.01);"):
        drawn = ink(render(gl, text))
        h, w = drawn.shape
        x0, y0, x1, y1 = box(drawn)
        assert x0 > 0 and y0 > 0 and x1 < w - 1 and y1 < h - 1          # all of it is seen
        assert (x1 - x0) > 0.5 * w or (y1 - y0) > 0.5 * h               # and it fills the picture


def test_the_thesis_h_fractal_draws_its_lines(gl):
    px = gl(size=(320, 240)).render(example("h.charli").goto_frame(0))
    drawn = ink(px)
    h, w = drawn.shape
    # the default camera looks down on the flat H: the first line runs across the middle
    row = drawn[h // 2 - 2: h // 2 + 3].any(axis=0)
    assert row[int(w * 0.3): int(w * 0.7)].all()
    # 31 thin lines: some ink, mostly paper
    assert 0.005 < drawn.mean() < 0.2
    assert (px[drawn].max(axis=-1) < 200).mean() > 0.5   # dark lines on white


def test_line_colour_and_polylines(gl):
    px = render(gl, FRONT + "polyline(<-1, 0, 0>, <1, 0, 0>, <1, 1, 0>) colour(0, 0.8, 0);").astype(int)
    drawn = ink(px)
    assert drawn[58:63, 55:105].any(axis=0).all()        # the horizontal leg
    g = px[drawn]
    assert (g[:, 1] > g[:, 0] + 20).mean() > 0.8


def test_wireframe_draws_edges_only(gl):
    solid = ink(render(gl, FRONT + "cube(1);"))
    wire = ink(render(gl, FRONT + "cube(1) wireframe;"))
    assert wire.sum() < solid.sum() / 2
    assert not wire[55:65, 75:85].any()                  # hollow in the middle
    assert wire.any(axis=1)[48:72].sum() > 10            # its outline is there


def test_opacity_blends_with_what_is_behind(gl):
    px = render(gl, FRONT + "cube(1) colour(1, 0, 0) opacity(0.5);").astype(int)
    r, g, b = px[60, 80]
    assert r > 200 and 80 < g < 220 and 80 < b < 220
    # a transparent cube in front of a blue one shows the blue through it
    px = render(gl, FRONT + "cube(1) colour(0, 0, 1) translatez(-2); cube(1) colour(1, 0, 0) opacity(0.5);")
    r, g, b = px[60, 80].astype(int)
    assert r > 60 and b > 60 and g < 60


def test_lights_light_the_faces_they_face(gl):
    front = render(gl, FRONT + "dirlight(1) lookat(<0, 0, 1>, <0, 0, 0>); cube(1);").astype(int)
    behind = render(gl, FRONT + "dirlight(1) lookat(<0, 0, -1>, <0, 0, 0>); cube(1);").astype(int)
    assert front[60, 80].mean() > 180 and behind[60, 80].max() < 10   # no ambient light: black
    amb = render(gl, FRONT + "ambient(0.5); cube(1) colour(1, 1, 1);").astype(int)
    assert 184 < amb[60, 80].mean() < 191        # half the light, in linear light: 0.735 as sRGB
    point = render(gl, FRONT + "pointlight(1) translatez(3); cube(1);").astype(int)
    assert point[60, 80].mean() > 150
    tinted = render(gl, FRONT + "dirlight(1) lookat(<0, 0, 1>, <0, 0, 0>) colour(1, 0, 0); cube(1);")
    r, g, b = tinted[60, 80].astype(int)
    assert r > 150 and g < 10 and b < 10


def test_shininess_adds_a_highlight(gl):
    scene = FRONT + "pointlight(1) translate(1, 1, 4); sphere(1) colour(0.5, 0, 0){};"
    dull = render(gl, scene.format(""), size=(200, 150), fxaa=False).astype(int)
    shiny = render(gl, scene.format(" shininess(30)"), size=(200, 150), fxaa=False).astype(int)
    sphere = ink(dull)
    for _ in range(2):     # leave out the anti-aliased rim, where the sphere blends with the paper
        sphere = sphere & np.roll(sphere, 1, 0) & np.roll(sphere, -1, 0) & np.roll(sphere, 1, 1) & np.roll(sphere, -1, 1)
    assert sphere.sum() > 1000
    assert dull[sphere][:, 1].max() < 10        # a red surface without a highlight has no green
    assert shiny[sphere][:, 1].max() > 100      # a white highlight has


def test_background_option(gl):
    px = render(gl, FRONT + "cube(1);", background=(0, 0, 1)).astype(int)
    assert tuple(px[2, 2]) == (0, 0, 255)


def test_mirrored_and_scaled_instances_still_draw_solid(gl):
    for t in ("scale(-1, 1, 1)", "scale(1, 1, -1)", "scale(3, 0.5, 1)", "rotatey(180)"):
        drawn = ink(render(gl, FRONT + f"cube(1) {t} colour(1, 0, 0);"))
        assert drawn[55:65, 72:88].all(), t


def test_closed_and_open_surfaces(gl):
    # a polygon is seen from both sides; the inside of a closed cube is never seen
    front = ink(render(gl, FRONT + "polygon(<-1, -1, 0>, <1, -1, 0>, <1, 1, 0>, <-1, 1, 0>);"))
    back = ink(render(gl, FRONT + "polygon(<-1, -1, 0>, <-1, 1, 0>, <1, 1, 0>, <1, -1, 0>);"))
    assert front[60, 80] and back[60, 80]


def test_instances_share_geometry_and_the_layout_is_reused_between_frames(gl):
    spin = "rotatey({0 at 0 sec linear 360 at 1 sec})"
    lines = [f"cube(0.5){' ' + spin if i % 5 == 0 else ''} translate({i % 10}, 0, {i // 10});" for i in range(100)]
    k = charli.loads("def field\n" + "\n".join(lines) + "\nend;\nfield;\n")
    r = gl()
    a = r.render(k.goto_frame(0))
    assert r.stats == {"instances": 100, "draw_calls": 1, "geometries": 1, "layout_rebuilt": 1,
                       "shadow_casters": 1, "shadow_instances_drawn": 100, "still_map_drawn": 0,
                       "instances_placed": 100, "instances_uploaded": 100, "picture_instances_drawn": 100,
                       "kept_picture_drawn": 0,
                       "damaged_tiles": -1}
    b = r.render(k.goto_frame(3))
    assert r.stats["layout_rebuilt"] == 0 and r.stats["geometries"] == 1
    assert (a != b).any()     # the turning cubes moved


def test_changing_geometry_is_uploaded_and_old_buffers_dropped(gl):
    k = charli.loads("sphere({0.5 at 0 sec linear 1 at 1 sec});")
    r = gl()
    pictures = [r.render(k.goto_frame(f)) for f in (0, 12, 24)]
    assert all(ink(p).sum() > 0 for p in pictures)  # each frame's sphere is drawn
    assert r.stats["geometries"] <= 3


def test_a_primitive_type_the_renderer_does_not_accept_is_refused_by_name(gl):
    class Teapot(Primitive):
        """A teapot."""
        name = "teapot"

        def build(self, args, settings):
            return Geometry(np.zeros((3, 3)), faces=((0, 1, 2),))

    reg = Registry.default()
    reg.register(Teapot)
    k = charli.loads("teapot;", registry=reg)
    with pytest.raises(CharliError, match="cannot draw `teapot`"):
        gl().render(k.goto_frame(0))


def test_no_gl_context_names_the_debian_packages(monkeypatch):
    import moderngl

    from charli.render import gl as glmod

    def broken(**kw):
        raise Exception("eglGetDisplay failed")

    monkeypatch.setattr(moderngl, "create_standalone_context", broken)
    with pytest.raises(CharliError) as info:
        glmod.create_context()
    assert "libegl1" in str(info.value) and "libgl1-mesa-dri" in str(info.value)


def test_renderer_for_names(gl):
    from charli.render import renderer_for

    gl()  # skip unless gl works
    with renderer_for("gl", size=(32, 32)) as r:
        assert r.name == "gl" and r.render(charli.loads("cube;").goto_frame(0)).shape == (32, 32, 3)
    with pytest.raises(CharliError, match="unknown renderer"):
        renderer_for("vulkan")


def test_the_thesis_examples_render(gl):
    r = gl(size=(200, 150))
    for name in ("tree.charli", "body_fixed.charli", "body.charli", "hill.charli", "cube.charli"):
        try:
            k = example(name)
            px = r.render(k.goto_frame(0))
        except CharliError as err:
            if "cannot draw" in str(err) or "cast" in str(err):
                continue      # a type that needs a cast (casting arrives with another issue)
            raise
        assert ink(px).mean() > 0.02, name


def test_frames_laid_out_from_the_change_report_match_a_fresh_renderer(gl):
    # a patched update whose report names no geometry or attribute change reuses the layout
    cubes = "\n".join(f"    cube(0.8) translate({i - 4}, 0, 0);" for i in range(9))
    text = (f"def row\n{cubes}\n    cube(0.8) rotatey(time * 90) translate(0, 1.2, 0);\nend;\n"
            "camera(40) lookat(<0, 3, 12>, <0, 0, 0>);\nrow;\n")
    k = charli.loads(text)
    renderer = gl(size=(160, 96), samples=0)
    warm = []
    for f in (0, 6, 12, 18):
        r = k.goto_frame(f)
        warm.append(renderer.render(r))
        if f:
            assert r.changes.rebuilt is False and renderer.stats["layout_rebuilt"] == 0
    for f, picture in zip((0, 6, 12, 18), warm):
        fresh = gl(size=(160, 96), samples=0)
        assert np.array_equal(picture, fresh.render(charli.loads(text).goto_frame(f)))


def test_a_frame_gathered_in_small_chunks_is_the_picture_gathered_in_one(gl, monkeypatch):
    # the instance data, the depth order and the depth range are worked out a chunk of instances
    # at a time (charli.render.gl.CHUNK); chunks of 3 over 40 instances, some mirrored (so that
    # culling must be off for the batch) and some transparent (sorted far to near), draw the
    # same pixels as one chunk
    import charli.render.gl as glmod

    lines = []
    for i in range(40):
        mirror = " scale(-1, 1, 1)" if i == 17 else ""
        look = " opacity(0.5)" if i % 4 == 0 else ""
        lines.append(f"    cube(0.6){mirror} rotatey({i * 9}) translate({i % 8 - 3.5}, {i // 8 - 2}, {-(i % 5)})"
                     f" colour({i / 40}, 0.5, {1 - i / 40}){look};")
    text = "def field\n" + "\n".join(lines) + "\nend;\ncamera(50) lookat(<2, 3, 9>, <0, 0, -2>);\nfield;\n"
    def frame():
        r = gl(size=(160, 96))
        job = r.prepare(charli.loads(text).goto_frame(0))
        data = r._data[:job.total].copy()
        r.submit(job)
        return r.fetch(), data, [(b.transparent, first, k, cull, sp) for b, first, k, cull, sp, _ in job.draws], job.view

    whole, data, draws, view = frame()
    monkeypatch.setattr(glmod, "CHUNK", 3)
    chunked, data3, draws3, view3 = frame()
    assert ink(whole).mean() > 0.05
    assert draws == draws3 and draws[0][3] == 0      # the mirrored cube turns culling off
    assert (view.near, view.far) == (view3.near, view3.far)
    assert np.array_equal(data, data3)
    assert np.array_equal(whole, chunked)


def test_frames_in_flight_are_the_pictures_drawn_one_at_a_time(gl):
    # the render loop keeps two frames in flight and submits a frame's anti-aliasing with the next
    # frame: each picture is the one a lone render draws of that frame
    from charli.render.loop import pictures

    text = FRONT + "cube(1) rotatey({0 at 0 sec linear 90 at 5/24 sec}) colour(0.9, 0.3, 0.2);" \
                   "cube(0.5) translate({-2 at 0 sec linear 2 at 5/24 sec}, -1, 0);"
    flying = [px for _, px in pictures(charli.loads(text), gl(fxaa=True), range(6))]
    k, alone = charli.loads(text), gl(fxaa=True)
    one_by_one = [alone.render(k.goto_frame(f)) for f in range(6)]
    assert len(flying) == 6
    for a, b in zip(flying, one_by_one):
        assert np.array_equal(a, b)
    assert not np.array_equal(flying[0], flying[5])
