"""The studio's automatic framing (and *Frame all*) follows the rule `charli render` follows: the
scene's extent over its whole animation, so what moves stays in the picture (issue 19)."""

import math

import numpy as np

from charli.studio.view import SceneView

MOVING = "cube(1);\nsphere(0.5) translatex({0 at 0 sec linear 12 at 2 sec});\n"


def _view(tmp_path, text, frame=0):
    view = SceneView(str(tmp_path / "s.charli"))
    assert view.load(text) == []
    view.frame = frame
    return view


def _inside(framing, point, aspect):
    """Whether a world point lies inside the framing's view (its vertical and horizontal angles)."""
    eye, target, up = (np.asarray(framing[k], float) for k in ("eye", "target", "up"))
    forward = (target - eye) / np.linalg.norm(target - eye)
    right = np.cross(forward, up)
    right /= np.linalg.norm(right)
    d = np.asarray(point, float) - eye
    z = d @ forward
    half = math.radians(framing["fov"]) / 2
    return z > 0 and abs(d @ up) / z <= math.tan(half) and abs(d @ right) / z <= math.tan(half) * aspect


def test_the_framing_holds_where_a_moving_object_goes(tmp_path):
    view = _view(tmp_path, MOVING)
    framing = view.framing(1.5)
    assert _inside(framing, (12.5, 0, 0), 1.5) and _inside(framing, (-0.5, 0, 0), 1.5)
    # the frame shown alone (the same scene, still) would leave the sphere's end point out
    still = _view(tmp_path, "cube(1);\nsphere(0.5);\n").framing(1.5)
    assert not _inside(still, (12.5, 0, 0), 1.5)


def test_framing_leaves_the_live_kernel_at_its_frame(tmp_path):
    view = _view(tmp_path, MOVING)
    before = view.kernel.frame
    view.framing(1.5)
    assert view.kernel.frame == before


def test_a_still_scene_is_framed_as_it_is_shown(tmp_path):
    view = _view(tmp_path, "cube(1) translatex(3);\n")
    framing = view.framing(1.0)
    assert _inside(framing, (3.5, 0.5, 0.5), 1.0) and _inside(framing, (2.5, -0.5, -0.5), 1.0)


def test_the_framing_names_the_box_it_was_fitted_to(tmp_path):
    """The page fits its shadows and its cut-off check to the box over the animation, not to the
    frame it shows (else playing would ask for a new framing at every frame)."""
    box = _view(tmp_path, MOVING).framing(1.5)["box"]
    assert np.allclose(box[0], (-0.5, -0.5, -0.5)) and np.allclose(box[1], (12.5, 0.5, 0.5))


def test_a_second_framing_of_the_same_text_runs_no_sweep(tmp_path):
    """The sweep through the animation is made once per text: a second *Frame all* answers at
    once, and an edit makes a new one."""
    view = _view(tmp_path, MOVING)
    k = view.kernel
    view.framing(1.5)
    calls = []
    real = k.goto_frame
    k.goto_frame = lambda n: calls.append(n) or real(n)   # (counting the frames the kernel is taken to)
    view.framing(1.0)
    assert calls == []
    assert view.load(MOVING.replace("12 at", "20 at")) == []
    far = view.framing(1.5)
    assert calls and np.allclose(far["box"][1], (20.5, 0.5, 0.5))
