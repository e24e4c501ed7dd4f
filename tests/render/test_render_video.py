"""Video, GIF and PNG outputs of the render loop: they decode to the right frames, and are atomic."""


import av
import numpy as np
import pytest
from PIL import Image

import charli
from charli.errors import CharliError
from charli.render.base import Renderer
from charli.render.loop import animation_frames, parse_frames, render
from charli.render.video import GifSink, output_kind

# a cube crossing the picture in one second: every frame differs
MOVING = "camera(45) lookat(<0, 0, 6>, <0, 0, 0>); cube(1) colour(1, 0.3, 0) translatex({-2 at 0 sec linear 2 at 1 sec});"


class Stripes(Renderer):
    """A renderer without GL: a vertical bar whose position is the frame's time."""

    name = "stripes"
    accepts = frozenset({"cube", "camera", "line"})

    def __init__(self, size=(64, 48), fail_at=None):
        super().__init__(size)
        self.fail_at = fail_at
        self.calls = 0
        self.closed = False
        self.camera = object()   # has its own: the loop need not hold one

    def render(self, realisation):
        self.calls += 1
        if self.fail_at is not None and self.calls > self.fail_at:
            raise KeyboardInterrupt
        w, h = self.size
        px = np.full((h, w, 3), 255, np.uint8)
        x = int((self.calls * 7) % w)
        px[:, x:x + 4] = (200, 20, 20)
        return px

    def close(self):
        self.closed = True


def frames_of(path):
    with av.open(str(path)) as c:
        stream = c.streams.video[0]
        frames = [f.to_ndarray(format="rgb24") for f in c.decode(stream)]
        return stream.codec_context.name, frames, stream.average_rate


def listing(folder):
    return sorted(p.name for p in folder.iterdir())


@pytest.mark.parametrize("ext, codec", [(".mp4", "h264"), (".webm", "vp9")])
def test_video_decodes_to_the_right_frame_count_and_size(gl, tmp_path, ext, codec):
    k = charli.loads(MOVING)
    out = tmp_path / f"clip{ext}"
    result = render(k, out, frames=range(0, 12), size=(96, 64))
    name, frames, rate = frames_of(out)
    assert name == codec and len(frames) == 12 == result.frames
    assert frames[0].shape == (64, 96, 3)
    assert rate == 24
    assert listing(tmp_path) == [out.name]
    # the orange cube moves right
    xs = [np.nonzero((f[..., 0].astype(int) - f[..., 2]) > 100)[1].mean() for f in (frames[0], frames[-1])]
    assert xs[1] > xs[0] + 10


def test_fps_sets_the_kernel_and_the_video(gl, tmp_path):
    k = charli.loads(MOVING)
    out = tmp_path / "a.mp4"
    render(k, out, size=(64, 48), fps=10)
    _, frames, rate = frames_of(out)
    assert rate == 10 and len(frames) == 11        # 0 to 1 second at 10 frames a second


def test_gif(gl, tmp_path):
    k = charli.loads(MOVING)
    out = tmp_path / "a.gif"
    render(k, out, frames=range(0, 8), size=(80, 60))
    with Image.open(out) as im:
        assert im.n_frames == 8 and im.size == (80, 60)
        assert im.info.get("loop") == 0
    assert listing(tmp_path) == ["a.gif"]


def test_gif_frame_times_do_not_drift():
    sink = GifSink("x.gif", 24, (4, 4))
    sink.frames = 24
    d = sink.durations()
    assert sum(d) == 1000 and set(d) <= {40, 50}


def test_png_sequence_is_named_by_frame_number(gl, tmp_path):
    k = charli.loads(MOVING)
    result = render(k, str(tmp_path / "frames" / "%04d.png"), frames=range(3, 7), size=(64, 48))
    assert listing(tmp_path / "frames") == ["0003.png", "0004.png", "0005.png", "0006.png"]
    assert result.files[0].endswith("0003.png")
    with Image.open(tmp_path / "frames" / "0005.png") as im:
        assert im.size == (64, 48) and im.mode == "RGB"


def test_one_png(gl, tmp_path):
    k = charli.loads(MOVING)
    out = tmp_path / "poster.png"
    render(k, out, frames=range(12, 13), size=(64, 48))
    with Image.open(out) as im:
        assert im.size == (64, 48)
    with pytest.raises(CharliError, match="holds one picture"):
        render(k, out, frames=range(0, 3), size=(64, 48))


def test_svg_output_uses_the_svg_renderer(tmp_path):
    k = charli.loads("line(<0, 0, 0>, <1, 0, 0>);")
    out = tmp_path / "a.svg"
    render(k, out, size=(64, 48))
    assert out.read_text().startswith("<svg")
    with pytest.raises(CharliError, match="svg renderer"):
        render(k, out, renderer="gl")


def test_odd_sizes_are_refused_for_yuv420_video(tmp_path):
    k = charli.loads("cube;")
    with pytest.raises(CharliError, match="even width and height") as info:
        render(k, tmp_path / "a.mp4", renderer=Stripes(size=(65, 48)))
    assert "66x48" in str(info.value)
    assert listing(tmp_path) == []


def test_unknown_outputs_are_refused():
    for name in ("a.avi", "frames/%04d.jpg", "noext"):
        with pytest.raises(CharliError):
            output_kind(name)
    assert output_kind("f/%03d.png") == "sequence"


@pytest.mark.parametrize("name", ["a.mp4", "a.webm", "a.gif", "a.png", "seq/%03d.png"])
def test_ctrl_c_from_a_progress_callback_leaves_no_half_written_file(tmp_path, name):
    k = charli.loads(MOVING)
    out = tmp_path / name
    if not out.name.startswith("%"):
        out.parent.mkdir(exist_ok=True)
    existing = not is_seq(name)
    if existing:
        out.write_bytes(b"the previous version")

    def stop(frame, done, total):
        if done == (1 if name == "a.png" else 3):
            raise KeyboardInterrupt

    r = Stripes()
    with pytest.raises(KeyboardInterrupt):
        render(k, out, frames=range(0, 1) if name == "a.png" else range(0, 10), renderer=r, on_frame=stop)
    if existing:
        assert out.read_bytes() == b"the previous version"       # untouched
        assert listing(tmp_path) == [out.name]                   # no temporary file
    else:
        # the frames written are complete PNGs; nothing half-written, no temporary files
        files = listing(tmp_path / "seq")
        assert files == ["000.png", "001.png", "002.png"]
        for f in files:
            with Image.open(tmp_path / "seq" / f) as im:
                im.load()


def is_seq(name):
    return "%" in name


@pytest.mark.parametrize("name", ["a.mp4", "a.gif"])
def test_ctrl_c_inside_the_renderer_leaves_nothing(tmp_path, name):
    k = charli.loads(MOVING)
    r = Stripes(fail_at=4)
    with pytest.raises(KeyboardInterrupt):
        render(k, tmp_path / name, frames=range(0, 10), renderer=r)
    assert listing(tmp_path) == []
    assert not r.closed       # a renderer passed in is the caller's to close


def test_a_renderer_made_by_the_loop_is_closed(tmp_path, monkeypatch):
    made = []

    def fake(name, **options):
        r = Stripes(size=options["size"])
        made.append(r)
        return r

    monkeypatch.setattr("charli.render.loop.renderer_for", fake)
    render(charli.loads("cube;"), tmp_path / "a.gif", size=(32, 32))
    assert made and made[0].closed


def test_the_animation_length_is_the_last_cue():
    assert animation_frames(charli.loads("cube;")) == range(0, 1)
    assert animation_frames(charli.loads("cube rotatey({0 at 0 sec linear 360 at 4 sec});")) == range(0, 97)
    assert animation_frames(charli.loads("cube rotatey({0 at 0 sec linear 360 at 100/24 sec});")) == range(0, 101)
    assert animation_frames(charli.loads("cube translatex({0 at frame 0 ease 1 at frame 30});")) == range(0, 31)
    k = charli.loads("var a; a = {0 at 1 sec step 2 at 2.5 sec}; cube translatex(a);", fps=10)
    assert animation_frames(k) == range(0, 26)
    # cues inside if, for and nested definitions count; a cue timed by a variable does not
    text = """var t = 9;
    def m if (1) cube translatex({0 at 0 sec linear 1 at 3 sec}); end; end;
    for i = 1 to 2 cube translatey({0 at 0 sec linear 1 at t sec}); end;
    m;
    """
    assert animation_frames(charli.loads(text)) == range(0, 73)
    assert animation_frames(example_h()) == range(0, 97)


def example_h():
    from render_helpers import example

    return example("h_animated.charli")


def test_parse_frames():
    d = range(0, 97)
    assert parse_frames("10:20", d) == range(10, 21)
    assert parse_frames("5", d) == range(5, 6)
    assert parse_frames("90:", d) == range(90, 97)
    assert parse_frames(":3", d) == range(0, 4)
    for bad in ("a:b", "5:2", "1:2:3"):
        with pytest.raises(CharliError):
            parse_frames(bad, d)


def test_a_scene_without_a_camera_keeps_one_camera_for_the_whole_run(gl, tmp_path):
    # a cube moving right: with the camera held, it moves on screen (a camera refit every frame
    # would follow it and keep it in the middle)
    k = charli.loads("cube(1) colour(1, 0, 0) translatex({-3 at 0 sec linear 3 at 1 sec});")
    out = tmp_path / "a.mp4"
    render(k, out, size=(128, 64))
    _, frames, _ = frames_of(out)
    xs = [np.nonzero((f[..., 0].astype(int) - f[..., 2]) > 100)[1].mean() for f in (frames[0], frames[-1])]
    assert xs[1] > xs[0] + 40


def test_progress_bar_when_asked(gl, tmp_path, capsys):
    k = charli.loads(MOVING)
    render(k, tmp_path / "a.gif", frames=range(0, 3), size=(32, 32), progress=True)
    err = capsys.readouterr().err
    assert "3/3" in err and "a.gif" in err
    render(k, tmp_path / "b.gif", frames=range(0, 3), size=(32, 32))
    assert capsys.readouterr().err == ""
