"""`make demo`: the main job on the bundled example, as far as the project goes today.

Today that is the front end: read the bundled animated H fractal, check it,
and write its scene description back as canonical Charli source into `out/`.
Rendering the animation into `out/` joins when the kernel and renderers land.
"""

from __future__ import annotations

import sys
from pathlib import Path

from .errors import CharliError
from .fileio import write_atomic
from .lang.load import read_file
from .lang.writer import write

EXAMPLE = Path(__file__).resolve().parent.parent / "examples" / "thesis" / "h_animated.charli"


def main(out_dir: str = "out") -> int:
    try:
        description = read_file(str(EXAMPLE))
    except CharliError as err:
        print(err.format(), file=sys.stderr)
        return 1
    nodes = list(description.nodes())
    out = Path(out_dir)
    out.mkdir(exist_ok=True)
    target = out / EXAMPLE.name
    write_atomic(target, write(description))
    print(f"checked {EXAMPLE.relative_to(Path.cwd()) if EXAMPLE.is_relative_to(Path.cwd()) else EXAMPLE}: "
          f"{len(nodes) - 1} definition(s), {sum(len(n.items) for n in nodes)} item(s), no errors")
    print(f"wrote its scene description as canonical Charli to {target}")
    print("(rendering the animation to out/ arrives with the kernel and renderer issues)")
    return 0


if __name__ == "__main__":
    sys.exit(main())
