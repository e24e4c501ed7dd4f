"""`charli export FILE -o OUT [--frames A:B] [--fps N] [--size WxH]`: a click command for the main group.

    from charli.cli.export import export_command
    main.add_command(export_command)      # as `charli export`
"""

from __future__ import annotations

import os
import sys

import click

from .params import FPS
from ..errors import CharliError

_FORMATS = "; ".join(f"{s} {d}" for s, d in (
    (".glb/.gltf", "glTF 2.0 with animation"), (".usda/.usdc/.usd", "USD with time samples"),
    (".obj", "OBJ+MTL, a file per frame"), (".rib", "RenderMan RIB"), (".pov", "POV-Ray, a file per frame")))


@click.command("export")
@click.argument("file", type=click.Path(dir_okay=False))
@click.option("-o", "--output", required=True, metavar="OUT", help=f"The file to write, by its suffix: {_FORMATS}.")
@click.option("--frames", "frames_text", default=None, metavar="A:B",
              help="Frames A to B, both included; also A, A: or :B. Default: the whole animation, "
                   "frame 0 to its last cue (frame 0 alone for a static scene).")
@click.option("--fps", type=FPS, default=None, help="Frames per second of the kernel (default 24).")
@click.option("--size", "size_text", default=None, metavar="WxH",
              help="Picture size for the RIB and POV-Ray cameras and line widths (default 1280x720); "
                   "the aspect ratio of USD cameras.")
@click.option("--include-dir", "include_dirs", multiple=True, metavar="DIR", type=click.Path(file_okay=False),
              help="Also look for included files in DIR (after the script's folder and CHARLI_PATH).")
def export_command(file: str, output: str, frames_text: str | None, fps: float | None,
                   size_text: str | None, include_dirs: tuple[str, ...]) -> None:
    """Export FILE's animated scene to OUT for another tool: glTF, USD, OBJ, RIB or POV-Ray."""
    from ..export import export, exporter_for
    from ..kernel.animation import animation_frames, parse_frames

    try:
        exporter_for(output)
        options = {}
        if size_text is not None:
            from ..render.base import parse_size

            size = parse_size(size_text)
            options = {"size": size, "aspect": size[0] / size[1]}
        from ..kernel.kernel import load

        k = load(file, include_dirs=include_dirs, **({} if fps is None else {"fps": fps}))
        frames = parse_frames(frames_text, animation_frames(k)) if frames_text is not None else None
        files = export(k, output, frames=frames, **options)
    except CharliError as err:
        click.echo(err.format(), err=True)
        sys.exit(1)
    except KeyboardInterrupt:
        click.echo(f"interrupted: {output} was not finished (the files written so far are whole)", err=True)
        sys.exit(130)
    n = len(files)
    if n <= 2:
        click.echo(f"wrote {', '.join(files)}")
    else:
        click.echo(f"wrote {n} files: {files[0]} … {files[-1]} (in {os.path.dirname(files[0]) or '.'})")
