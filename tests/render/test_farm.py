"""The frame farm (charli.render.farm): the same frames as one process, bit for bit, on a Dask cluster
that may lose a worker."""

import hashlib
import logging
import os
import signal

import distributed
import numpy as np
import pytest
from click.testing import CliRunner
from PIL import Image

import charli
from charli.cli import main
from charli.render.farm import MAX_CHUNK, chunk_size, chunks, farm, farm_source, local_cluster_options
from charli.render.gl import GLRenderer
from charli.render.loop import hold_camera, pictures, render
from render_helpers import FIELD

# an animated recursive H (every level moves), a spinning mesh read from a file beside the script
# (the workers must find it there) and a sliding cube; no camera: the farm holds the same default
# camera as one process
SCENE = """\
var angle;
var shrink;
def H
    line( <-0.5,0,0>, <0.5,0,0> );
    H scalexyz( shrink ) rotatey( angle ) translatex( -0.5 );
    H scalexyz( shrink ) rotatey( -angle ) translatex( 0.5 );
    limit 6;
end;
angle = { 90 at 0 sec ease 45 at 1 sec ease 90 at 2 sec };
shrink = { 0.7 at 0 sec ease 0.55 at 1 sec ease 0.7 at 2 sec };
H;
mesh("tetra.obj") colour(0.2, 0.4, 1) rotatey({0 at 0 sec linear 360 at 2 sec}) translate(0, 0.3, -0.6);
cube(0.3) colour(1, 0.3, 0) translatex({-1 at 0 sec linear 1 at 1 sec});
"""
TETRA = "v 0 0.4 0\nv -0.3 0 0.2\nv 0.3 0 0.2\nv 0 0 -0.3\nf 1 2 3\nf 1 3 4\nf 1 4 2\nf 2 4 3\n"
SIZE = (96, 72)
FRAMES = range(0, 20)


@pytest.fixture
def scene(tmp_path):
    (tmp_path / "tetra.obj").write_text(TETRA)
    path = tmp_path / "scene.charli"
    path.write_text(SCENE)
    return str(path)


def pixels_hash(path):
    return hashlib.sha256(np.asarray(Image.open(path).convert("RGB")).tobytes()).hexdigest()


def single(scene, out, frames=FRAMES):
    """What one process renders: the reference."""
    render(charli.load(scene), out, frames=frames, size=SIZE)
    return out


def decoded(path):
    """A video's decoded pictures. (Its bytes are not compared: libx264 through PyAV writes other bytes,
    and slightly other pictures, for the same frames from run to run, in one process alone too,
    measured with the pictures handed to the encoder equal byte for byte.)"""
    import av

    with av.open(str(path)) as video:
        return [f.to_ndarray(format="rgb24").astype(np.int16) for f in video.decode(video=0)]


def pattern_hashes(pattern, frames=FRAMES):
    return [pixels_hash(pattern % f) for f in frames]


@pytest.fixture(scope="module")
def cluster():
    """Two single-threaded worker processes that import this charli (the one under test)."""
    here = os.path.dirname(os.path.dirname(charli.__file__))
    old = os.environ.get("PYTHONPATH")
    os.environ["PYTHONPATH"] = here + (os.pathsep + old if old else "")
    try:
        with distributed.LocalCluster(**{**local_cluster_options(2), "silence_logs": logging.CRITICAL}) as c, \
                distributed.Client(c) as client:
            assert set(client.run(lambda: __import__("charli").__file__).values()) == {charli.__file__}
            yield c.scheduler_address, client
    finally:
        if old is None:
            os.environ.pop("PYTHONPATH", None)
        else:
            os.environ["PYTHONPATH"] = old


# ------------------------------------------------------------------ chunks and sources
def test_chunks_are_contiguous_and_cover_the_frames():
    frames = range(5, 245)
    parts = chunks(frames, chunk_size(len(frames), 2))
    assert [len(p) for p in parts] == [30] * 8               # four chunks a worker
    assert [f for p in parts for f in p] == list(frames)
    assert chunk_size(10, 4) == 1 and chunk_size(1, 1) == 1
    assert chunk_size(1_000_000, 2) == MAX_CHUNK
    assert [list(p) for p in chunks(range(7), 3)] == [[0, 1, 2], [3, 4, 5], [6]]


def test_farm_source_is_the_file_or_the_kernels_script(scene):
    assert farm_source(scene) == SCENE
    k = charli.load(scene)
    assert farm_source(k) == k.to_script()
    with pytest.raises(charli.CharliError, match="cannot read"):
        farm_source(scene + ".missing")


def test_refused_without_a_cluster_or_for_one_picture(scene, tmp_path):
    k = charli.load(scene)
    with pytest.raises(charli.CharliError, match="give one of them"):
        farm(k, str(tmp_path / "a.mp4"))
    with pytest.raises(charli.CharliError, match="one picture"):
        farm(k, str(tmp_path / "a.png"), workers=1)
    with pytest.raises(charli.CharliError, match="at least one frame"):
        farm(k, str(tmp_path / "a.mp4"), workers=1, chunk=0)
    result = CliRunner().invoke(main, ["render", scene, "-o", str(tmp_path / "a.mp4"), "--workers", "2",
                                       "--scheduler", "tcp://127.0.0.1:1"])
    assert result.exit_code == 2 and "not both" in result.output


# ------------------------------------------------------------------ the same frames as one process
def test_frames_identical_to_one_process(gl, scene, tmp_path, cluster):
    address, _ = cluster
    reference = pattern_hashes(single(scene, str(tmp_path / "one" / "%03d.png")))
    assert len(set(reference)) == len(FRAMES)                  # every frame differs: the scene moves
    pattern = str(tmp_path / "farm" / "%03d.png")
    result = farm(charli.load(scene), pattern, scheduler=address, frames=FRAMES, size=SIZE, chunk=3,
                  source=farm_source(scene))
    assert pattern_hashes(pattern) == reference
    assert sorted(os.listdir(tmp_path / "farm")) == sorted(os.path.basename(pattern % f) for f in FRAMES)
    assert [r.frames for r in result.reports] == chunks(FRAMES, 3)
    assert len({r.pid for r in result.reports}) == 2            # both workers took chunks
    assert sum(r.cold for r in result.reports) == 2             # each loaded the script once


def test_a_script_with_controllers_is_baked_and_renders_the_same_frames(gl, tmp_path, cluster):
    from pathlib import Path

    address, _ = cluster
    cup = Path(__file__).parents[2] / "examples" / "motion" / "cup.charli"
    frames = range(40, 56)                                    # the hand takes the cup at frame 48
    reference = pattern_hashes(single(str(cup), str(tmp_path / "one" / "%03d.png"), frames), frames)
    k = charli.load(cup)
    text = farm_source(k, frames)
    assert "\ncontrol carry" in "\n" + cup.read_text() and "\ncontrol carry" not in text and "carry." not in text
    pattern = str(tmp_path / "farm" / "%03d.png")
    farm(k, pattern, scheduler=address, frames=frames, size=SIZE, chunk=4, source=text)
    assert pattern_hashes(pattern, frames) == reference       # chunks independent: no controller runs there


def test_video_assembled_in_frame_order(gl, scene, tmp_path, cluster):
    address, _ = cluster
    one = single(scene, str(tmp_path / "one.mp4"))
    out = tmp_path / "farm.mp4"
    result = farm(charli.load(scene), str(out), scheduler=address, frames=FRAMES, size=SIZE, chunk=4)
    assert result.files == [str(out)] and result.frames == len(FRAMES)
    farm_frames, one_frames = decoded(out), decoded(one)
    assert len(farm_frames) == len(one_frames) == len(FRAMES)
    # in frame order: each of the farm's pictures is, of one process's, nearest the one of its frame
    for i, picture in enumerate(farm_frames):
        distance = [np.abs(picture - other).mean() for other in one_frames]
        assert int(np.argmin(distance)) == i and distance[i] < 1.0, (i, distance[i])
    assert sorted(os.listdir(tmp_path)) == ["farm.mp4", "one.mp4", "scene.charli", "tetra.obj"]


def test_kept_still_shadow_maps_give_one_process_bytes(gl, tmp_path, cluster):
    # a field of posts of which three move: one process keeps the still casters' shadow map (the gl
    # renderer's default) from its second frame on; each chunk draws its first frame's map whole
    address, _ = cluster
    scene = tmp_path / "field.charli"
    scene.write_text(FIELD)
    frames = range(0, 11)
    k = charli.load(str(scene))
    with GLRenderer(size=SIZE, camera=hold_camera(k, frames, SIZE, ground=True)) as r:
        drawn = []
        for _ in pictures(k, r, frames):
            drawn.append(r.stats["shadow_instances_drawn"])
    assert min(drawn) < 39                                     # the still map was kept
    one = str(tmp_path / "one.gif")
    render(charli.load(str(scene)), one, frames=frames, size=SIZE)
    reference = pattern_hashes(single(str(scene), str(tmp_path / "one" / "%03d.png"), frames), frames)
    pattern = str(tmp_path / "farm" / "%03d.png")
    farm(charli.load(str(scene)), pattern, scheduler=address, frames=frames, size=SIZE, chunk=3)
    assert pattern_hashes(pattern, frames) == reference
    out = tmp_path / "farm.gif"
    farm(charli.load(str(scene)), str(out), scheduler=address, frames=frames, size=SIZE, chunk=4)
    assert out.read_bytes() == open(one, "rb").read()


def test_cli_workers_gif_identical_to_one_process(gl, scene, tmp_path):
    one = single(scene, str(tmp_path / "one.gif"))
    out = tmp_path / "farm.gif"
    result = CliRunner().invoke(main, ["render", scene, "-o", str(out), "--frames", "0:19", "--size", "96x72",
                                       "--workers", "2", "--chunk", "5"], catch_exceptions=False)
    assert result.exit_code == 0, result.output
    assert f"wrote {out}: 20 frames" in result.output
    assert out.read_bytes() == open(one, "rb").read()


def test_script_error_on_a_worker_is_its_diagnostic(gl, tmp_path, cluster):
    address, _ = cluster
    path = tmp_path / "bad.charli"
    # the size is 0 exactly at frame 5; the client's default camera looks at frames 0, 6 and 11 only
    path.write_text("cube(1 / {1 at frame 0 linear -1 at frame 10});\n")
    with pytest.raises(charli.CharliError) as err:
        farm(charli.load(str(path)), str(tmp_path / "bad.mp4"), scheduler=address, frames=range(12),
             size=SIZE, chunk=4)
    text = err.value.format()
    assert "bad.charli:1:" in text and "frame 5" in text
    assert sorted(os.listdir(tmp_path)) == ["bad.charli"]       # no video, no frames left


# ------------------------------------------------------------------ a worker killed mid-render
def test_render_survives_a_killed_worker(gl, scene, tmp_path, cluster):
    address, client = cluster
    frames = range(0, 40)
    reference = pattern_hashes(single(scene, str(tmp_path / "one" / "%03d.png"), frames), frames)
    pids = sorted(client.run(os.getpid).values())
    killed = []

    def kill_once(frame, done, total):
        if not killed:          # both workers hold a chunk now: kill one mid-chunk
            os.kill(pids[0], signal.SIGKILL)
            killed.append(pids[0])

    pattern = str(tmp_path / "farm" / "%03d.png")
    result = farm(charli.load(scene), pattern, scheduler=address, frames=frames, size=SIZE, chunk=10,
                  on_frame=kill_once)
    assert killed
    assert result.runs > len(result.reports) == 4              # the killed worker's chunk ran again
    assert pattern_hashes(pattern, frames) == reference
    assert sorted(os.listdir(tmp_path / "farm")) == [f"{f:03d}.png" for f in frames]   # no temporary files


def test_included_scripts_and_mesh_files_travel_with_the_job(gl, tmp_path, cluster):
    """The workers read the scene's included script and mesh file from the job: they are gone from
    the disk by the time the chunks run."""
    address, _ = cluster
    (tmp_path / "parts").mkdir()
    (tmp_path / "parts" / "tetra.obj").write_text(TETRA)
    (tmp_path / "parts" / "parts.charli").write_text(
        'def spinner\n    mesh("parts/tetra.obj") rotatey({0 at 0 sec linear 360 at 2 sec});\nend;\n')
    path = tmp_path / "scene.charli"
    path.write_text('include "parts/parts.charli";\nspinner colour(0.2, 0.4, 1);\ncube(0.3) translatex(1);\n')
    frames = range(0, 6)
    reference = pattern_hashes(single(str(path), str(tmp_path / "one" / "%03d.png"), frames), frames)
    kernel = charli.load(path)
    kernel.goto_frame(0)
    (tmp_path / "parts" / "tetra.obj").unlink()
    (tmp_path / "parts" / "parts.charli").unlink()
    pattern = str(tmp_path / "farm" / "%03d.png")
    farm(kernel, pattern, scheduler=address, frames=frames, size=SIZE, chunk=2, source=path.read_text())
    assert pattern_hashes(pattern, frames) == reference
