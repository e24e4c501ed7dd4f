"""`make demo`: the main job on the bundled demo scene — render its animation and a poster to `out/`.

In: `examples/demo/tree.charli`, the thesis's tree growing (its recursion's depth animated) and
swaying on a hill (a grid cast to a mesh and pulled up) while a flock of boids (a controller)
circles it. Out: `out/tree.mp4` (its four seconds at 1280x720, in the default look: the key,
fill and rim rig, soft shadows, the shadow-catching ground) and the poster `out/tree.png` (the
grown tree at three and a half seconds); where they are is printed. The same scene path traced:

    charli render examples/demo/tree.charli -o out/tree_pbr.png --frames 84 --renderer mitsuba
"""

from __future__ import annotations

import sys
import time
from pathlib import Path

from .errors import CharliError
from .kernel.kernel import load
from .render import render
from .render.loop import animation_frames, hold_camera

EXAMPLE = Path(__file__).resolve().parent.parent / "examples" / "demo" / "tree.charli"
POSTER_SECONDS = 3.5


def main(out_dir: str = "out") -> int:
    out = Path(out_dir)
    out.mkdir(exist_ok=True)
    video, poster = out / "tree.mp4", out / "tree.png"
    try:
        k = load(EXAMPLE)
        frames = animation_frames(k)
        start = time.perf_counter()
        # one camera for the video and the poster: fitted over every frame
        camera = hold_camera(k, frames, (1280, 720), ground=True)
        result = render(k, str(video), frames=frames, size=(1280, 720), progress=None, camera=camera)
        elapsed = time.perf_counter() - start
        frame = min(round(POSTER_SECONDS * k.fps), frames[-1])
        render(k, str(poster), frames=range(frame, frame + 1), size=(1280, 720), camera=camera)
    except CharliError as err:
        print(err.format(), file=sys.stderr)
        return 1
    print(f"rendered {EXAMPLE.name}: {result.frames} frames at 1280x720 in {elapsed:.1f} s")
    print(f"  video:  {video}")
    print(f"  poster: {poster}")
    print(f"  path traced: charli render {EXAMPLE.relative_to(EXAMPLE.parents[2])} -o out/tree_pbr.png "
          f"--frames {frame} --renderer mitsuba   (pip install 'charli[pbr]')")
    return 0


if __name__ == "__main__":
    sys.exit(main())
