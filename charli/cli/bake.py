"""`charli bake FILE -o OUT`: run a script's controllers and write the captures into the script."""

from __future__ import annotations

import sys

import click

from .params import FPS, NON_NEGATIVE
from ..errors import CharliError
from ..fileio import write_atomic


@click.command("bake")
@click.argument("file", type=click.Path(dir_okay=False))
@click.option("-o", "--output", required=True, type=click.Path(dir_okay=False),
              help="The baked script to write (atomically); may be FILE itself.")
@click.option("--frames", "frames_text", default=None, metavar="A:B",
              help="Frames to bake, both included (default: the animation's frames, as `render` takes them).")
@click.option("--fps", type=FPS, default=None, help="Frames per second (default 24).")
@click.option("--tolerance", type=NON_NEGATIVE, default=None,
              help="Largest difference from a captured value, in the channel's units (default 1e-4; "
                   "0 keeps every frame where the motion bends).")
@click.option("--exact", is_flag=True,
              help="A cue at every frame where a value changes: every frame exactly as captured.")
@click.option("--include-dir", "include_dirs", multiple=True, metavar="DIR", type=click.Path(file_okay=False),
              help="Also look for included files in DIR (after the script's folder and CHARLI_PATH).")
def bake_command(file: str, output: str, frames_text: str | None, fps: float | None,
                 tolerance: float | None, exact: bool, include_dirs: tuple[str, ...]) -> None:
    """Run the controllers of FILE and write a script with their motion as editable keyframes."""
    from ..kernel.kernel import load
    from ..kernel.animation import animation_frames, parse_frames
    from ..motion.bake import TOLERANCE, bake

    try:
        k = load(file, include_dirs=include_dirs, **({} if fps is None else {"fps": fps}))
        default = animation_frames(k)
        frames = parse_frames(frames_text, default) if frames_text else default
        text, report = bake(k, frames, TOLERANCE if tolerance is None else tolerance, exact=exact)
        write_atomic(output, text)
    except CharliError as err:
        click.echo(err.format(), err=True)
        sys.exit(1)
    if not report.controllers:
        click.echo(f"{file} declares no controller: wrote it unchanged to {output}")
        return
    click.echo(f"baked {', '.join(report.controllers)} over frames 0 to {frames.stop - 1}: "
               f"{report.reads} channel read{'s' if report.reads != 1 else ''} became {report.tracks} "
               f"track{'s' if report.tracks != 1 else ''} with {report.cues} cues "
               f"(largest error {report.max_error:.3g}); wrote {output}")
