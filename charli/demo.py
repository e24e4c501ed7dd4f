"""`make demo`: the main job on the bundled example — render the animation to `out/`.

The bundled example is the animated H fractal of the thesis (figure 5.1): two
animated parameters, the branch angle and the shrink, animate every level of
the recursion at once. `make demo` renders its four seconds to
`out/h_animated.mp4`, with a poster frame `out/h_animated.png`, and says where.
"""

from __future__ import annotations

import sys
import time
from pathlib import Path

from .errors import CharliError
from .kernel.kernel import load
from .render import render
from .render.loop import animation_frames

EXAMPLE = Path(__file__).resolve().parent.parent / "examples" / "thesis" / "h_animated.charli"


def main(out_dir: str = "out") -> int:
    out = Path(out_dir)
    out.mkdir(exist_ok=True)
    video, poster = out / "h_animated.mp4", out / "h_animated.png"
    try:
        k = load(EXAMPLE)
        frames = animation_frames(k)
        start = time.perf_counter()
        result = render(k, str(video), frames=frames, size=(1280, 720), progress=None)
        elapsed = time.perf_counter() - start
        middle = frames[len(frames) // 2]
        render(k, str(poster), frames=range(middle, middle + 1), size=(1280, 720))
    except CharliError as err:
        print(err.format(), file=sys.stderr)
        return 1
    print(f"rendered {EXAMPLE.name}: {result.frames} frames at 1280x720 in {elapsed:.1f} s")
    print(f"  video:  {video}")
    print(f"  poster: {poster}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
