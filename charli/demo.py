"""`make demo`: the main job on the bundled example, as far as the project goes today.

Today: load the bundled animated H fractal, realise every frame of its four
seconds, and write the realisation of the middle frame (as a listing and as
canonical Charli) into `out/`. Rendering the animation into `out/` joins when
the renderers land.
"""

from __future__ import annotations

import sys
import time
from pathlib import Path

from .errors import CharliError
from .fileio import write_atomic
from .kernel.kernel import load

EXAMPLE = Path(__file__).resolve().parent.parent / "examples" / "thesis" / "h_animated.charli"
SECONDS = 4.0


def main(out_dir: str = "out") -> int:
    try:
        k = load(EXAMPLE)
        frames = int(SECONDS * k.fps) + 1
        start = time.perf_counter()
        records = 0
        for f in range(frames):
            records += len(k.goto_frame(f))
        elapsed = time.perf_counter() - start
        k.goto_frame(frames // 2)
    except CharliError as err:
        print(err.format(), file=sys.stderr)
        return 1
    out = Path(out_dir)
    out.mkdir(exist_ok=True)
    listing = out / "h_animated.frame48.listing"
    script = out / "h_animated.charli"
    write_atomic(listing, k.realisation.listing())
    write_atomic(script, k.to_script())
    lines = sum(1 for _ in k.realisation.primitives())
    print(f"realised {EXAMPLE.name}: {frames} frames, {records:,} records in {elapsed:.2f} s "
          f"({lines} lines a frame)")
    print(f"wrote the realisation of frame {frames // 2} to {listing}")
    print(f"wrote the scene description as canonical Charli to {script}")
    print("(rendering the animation to a video in out/ arrives with the renderer issue)")
    return 0


if __name__ == "__main__":
    sys.exit(main())
