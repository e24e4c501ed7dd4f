"""The `charli` command: check, fmt, realise, render, export, bake, studio, doc and lsp.

Every failure caused by input is printed as a diagnostic (file:line:col, the
source line and a caret) with exit status 1; nothing prints a traceback.
"""

from __future__ import annotations

import sys

import click

from .params import FPS, FRAME, RENDERER, TIME
from ..errors import CharliError, CharliEvaluationError, did_you_mean
from ..fileio import read_text, write_atomic


def _report(err: CharliError) -> None:
    click.echo(err.format(), err=True)


def include_dir_option(f):
    """`--include-dir DIR` (repeatable): where `include` looks after the script's folder and CHARLI_PATH."""
    return click.option("--include-dir", "include_dirs", multiple=True, metavar="DIR",
                        type=click.Path(file_okay=False),
                        help="Also look for included files in DIR (after the script's folder and "
                             "CHARLI_PATH); may be given more than once.")(f)


@click.group(context_settings={"help_option_names": ["-h", "--help"]})
@click.version_option(package_name="charli")
def main() -> None:
    """Charli: an animation kernel and script language."""


@main.command()
@click.argument("files", nargs=-1, required=True, type=click.Path(dir_okay=False))
@include_dir_option
@click.option("--shallow", is_flag=True,
              help="Only read each script (its syntax and names). By default each is also compiled and "
                   "realised at frame 0, within the kernel's budgets, as `charli realise` does.")
def check(files: tuple[str, ...], shallow: bool, include_dirs: tuple[str, ...]) -> None:
    """Check scripts; print every diagnostic. Exit 0 when all are clean, 1 otherwise.

    A script `check` passes loads and realises: the check compiles it and realises frame 0 (errors
    of evaluation, budgets and controllers at that instant included), unless --shallow.
    """
    bad = 0
    for path in files:
        try:
            if shallow:
                from ..kernel.registry import Registry
                from ..lang.load import read_file

                read_file(path, Registry.default(), include_dirs=include_dirs)
            else:
                _kernel(path, include_dirs=include_dirs).goto_frame(0)
        except CharliError as err:
            _report(err)
            bad += 1
    if bad:
        click.echo(f"{bad} of {len(files)} file{'s' if len(files) != 1 else ''} with errors", err=True)
        sys.exit(1)
    click.echo(f"{len(files)} file{'s' if len(files) != 1 else ''} ok")


@main.command()
@click.argument("files", nargs=-1, required=True, type=click.Path(dir_okay=False))
@click.option("--check", "check_only", is_flag=True, help="Exit 1 if a file is not canonically formatted.")
@click.option("--write", "write_back", is_flag=True, help="Rewrite files in place (atomically).")
@include_dir_option
def fmt(files: tuple[str, ...], check_only: bool, write_back: bool, include_dirs: tuple[str, ...]) -> None:
    """Write scripts in canonical form, comments kept, `include`s kept as written (to standard
    output by default)."""
    from ..kernel.registry import Registry
    from ..lang.load import read_description
    from ..lang.writer import write

    if check_only and write_back:
        raise click.UsageError("--check and --write exclude each other")
    failed = changed = 0
    for path in files:
        try:
            original = read_text(path)
            text = write(read_description(original, path, Registry.default(), include_dirs=include_dirs))
        except CharliError as err:
            _report(err)
            failed += 1
            continue
        if check_only:
            if text != original:
                click.echo(f"would reformat {path}")
                changed += 1
        elif write_back:
            if text != original:
                try:
                    write_atomic(path, text)
                except CharliError as err:
                    _report(err)
                    failed += 1
                    continue
                click.echo(f"reformatted {path}")
        else:
            click.echo(text, nl=False)
    if failed or (check_only and changed):
        sys.exit(1)


def _kernel(path: str, fps: float | None = None, include_dirs=()):
    from ..kernel.kernel import load

    options = {} if fps is None else {"fps": fps}
    return load(path, include_dirs=include_dirs, **options)


def _json_value(v):
    if isinstance(v, tuple):
        return [_json_value(x) for x in v]
    return v


@main.command()
@click.argument("file", type=click.Path(dir_okay=False))
@click.option("--frame", "frame", type=FRAME, default=None, help="Realise this frame.")
@click.option("--time", "time_", type=TIME, default=None, help="Realise this time, in seconds.")
@click.option("--fps", type=FPS, default=None, help="Frames per second (default 24).")
@click.option("--json", "as_json", is_flag=True, help="Print a JSON document instead of the listing.")
@include_dir_option
def realise(file: str, frame: int | None, time_: float | None, fps: float | None, as_json: bool,
            include_dirs: tuple[str, ...]) -> None:
    """Print the scene realisation of FILE at one instant (frame 0 by default)."""
    if frame is not None and time_ is not None:
        raise click.UsageError("give --frame or --time, not both")
    try:
        k = _kernel(file, fps, include_dirs)
        r = k.goto_time(time_) if time_ is not None else k.goto_frame(frame or 0)
    except CharliError as err:
        _report(err)
        sys.exit(1)
    if not as_json:
        click.echo(r.listing(), nl=False)
        return
    try:
        click.echo(_realisation_json(file, k, r))
    except CharliError as err:
        _report(err)
        sys.exit(1)


def _realisation_json(file: str, k, r) -> str:
    """`realise --json`: the records, world matrices, cameras, lights and stats (never a NaN or an
    infinity: JSON has none, DESIGN.md §8)."""
    import json

    attrs = r.attributes()
    world = r.world
    out, p = [], 0
    for rec in r:
        entry = {"kind": rec.kind}
        if rec.kind not in ("push", "pop"):
            entry["name"] = rec.name
            entry["params"] = [_json_value(x) for x in rec.params]
        if rec.kind == "transform":
            entry["matrix"] = _finite(rec.matrix, rec, k)
        elif rec.kind == "attribute":
            entry["value"] = _json_value(rec.value)
        elif rec.kind == "primitive":
            entry["role"] = rec.role
            entry["world_matrix"] = world[p].tolist()
            entry["attributes"] = {k: _json_value(v) for k, v in attrs[p].items()}
            p += 1
        out.append(entry)
    placed = lambda xs: [{"name": x.name, "params": [_json_value(v) for v in x.params],  # noqa: E731
                          "world_matrix": x.world_matrix.tolist()} for x in xs]
    doc = {"file": file, "time": k.time, "frame": k.frame, "fps": k.fps, "records": out,
           "cameras": placed(r.cameras), "lights": placed(r.lights), "stats": k.stats}
    return json.dumps(doc, indent=1, allow_nan=False)


def _finite(matrix, rec, k) -> list:
    """A transform record's matrix as lists, refused at its statement when it is not finite (a
    type registered by a plug-in may make one; the shipped ones are refused where they are made)."""
    import numpy as np

    if not np.isfinite(matrix).all():
        item = rec.item
        raise CharliEvaluationError(f"the matrix of `{rec.name}` is not finite", k.description.source,
                                    item.start, item.end, frame=k.frame)
    return matrix.tolist()


@main.command()
@click.argument("file", type=click.Path(dir_okay=False))
@click.option("-o", "--output", required=True,
              help="OUT: .mp4, .webm, .gif, .png (one frame), .svg (svg renderer, one frame) "
                   "or a PNG pattern such as frames/%04d.png.")
@click.option("--frames", "frames_text", default=None, metavar="A:B",
              help="Frames A to B, both included; also A, A: or :B. Default: the whole animation, "
                   "frame 0 to its last cue (frame 0 alone for a static scene).")
@click.option("--fps", type=FPS, default=None, help="Frames per second of the kernel and the output (default 24).")
@click.option("--size", "size_text", default="1280x720", show_default=True, metavar="WxH",
              help="Picture size in pixels.")
@click.option("--renderer", type=RENDERER, default=None,
              help="gl (default; svg for .svg outputs), svg (line drawings), pov (POV-Ray) or mitsuba "
                   "(path traced by Mitsuba 3: pip install 'charli[pbr]').")
@click.option("--background", default=None, metavar="COLOUR", help="r,g,b from 0 to 1, or #rrggbb (default white).")
@click.option("--samples", type=click.IntRange(0, 64), default=None,
              help="Multisample anti-aliasing samples of the gl renderer (default 0: FXAA instead).")
@click.option("--spp", type=click.IntRange(1), default=None,
              help="Samples per pixel of the mitsuba renderer (default 64).")
@click.option("--shadows/--no-shadows", default=None, help="Shadows of the gl renderer (default on; a path tracer always has them).")
@click.option("--ground/--no-ground", default=None,
              help="A ground under the scene that only catches shadows (gl; default on).")
@click.option("--ssao/--no-ssao", default=None, help="Screen-space ambient occlusion (gl; default off).")
@click.option("--camera-fit", type=click.Choice(["animation", "frame"]), default="animation", show_default=True,
              help="With no camera in the scene: fit the default camera to the scene over every frame "
                   "rendered (animation), or to each frame alone (frame).")
@click.option("--progress/--no-progress", default=None,
              help="Show a progress bar (default: when standard error is a terminal).")
@click.option("--workers", type=click.IntRange(1), default=None, metavar="N",
              help="Render on a frame farm: a local Dask cluster of N worker processes.")
@click.option("--scheduler", default=None, metavar="tcp://HOST:PORT",
              help="Render on the frame farm of an existing Dask cluster (see docs/farm.md).")
@click.option("--chunk", type=click.IntRange(1), default=None, metavar="FRAMES",
              help="Frames per farm task (default: about four chunks a worker).")
@include_dir_option
def render(file: str, output: str, frames_text: str | None, fps: float | None, size_text: str,
           renderer: str | None, background: str | None, samples: int | None, spp: int | None,
           shadows: bool | None, ground: bool | None, ssao: bool | None, camera_fit: str, progress: bool | None,
           workers: int | None, scheduler: str | None, chunk: int | None, include_dirs: tuple[str, ...]) -> None:
    """Render FILE into OUT: a video, a GIF, PNG frames or one picture (on a farm with --workers
    or --scheduler)."""
    from ..render.base import DEFAULT_BACKGROUND, check_colour, parse_size
    from ..kernel.animation import animation_frames, parse_frames
    from ..render.loop import render as render_frames

    if workers is not None and scheduler is not None:
        raise click.UsageError("give --workers or --scheduler, not both")
    if chunk is not None and workers is None and scheduler is None:
        raise click.UsageError("--chunk is for farm renders: give --workers or --scheduler too")
    try:
        size = parse_size(size_text)
        bg = check_colour(background, "background") if background is not None else DEFAULT_BACKGROUND
        k = _kernel(file, fps, include_dirs)
        frames = parse_frames(frames_text, animation_frames(k)) if frames_text is not None else None
        options = {}
        if renderer in (None, "gl") and not output.lower().endswith(".svg"):
            switches = {"samples": samples, "shadows": shadows, "ground": ground, "ssao": ssao}
            options = {k: v for k, v in switches.items() if v is not None}
        elif renderer == "mitsuba":
            options = {k: v for k, v in {"spp": spp}.items() if v is not None}
        if workers is not None or scheduler is not None:
            from ..render.farm import farm, farm_source

            result = farm(k, output, workers=workers, scheduler=scheduler, frames=frames, renderer=renderer,
                          size=size, background=bg, chunk=chunk, progress=progress, camera_fit=camera_fit,
                          source=farm_source(k if k.description.root.controls else file, frames),
                          **options)
        else:
            result = render_frames(k, output, frames=frames, renderer=renderer, size=size, background=bg,
                                   progress=progress, camera_fit=camera_fit, **options)
    except CharliError as err:
        _report(err)
        sys.exit(1)
    except KeyboardInterrupt:
        what = ("the frames written so far are complete, none is half-written" if "%" in output
                else f"{output} was not written")
        click.echo(f"interrupted: {what}", err=True)
        sys.exit(130)
    click.echo(f"wrote {output}: {result.frames} frame{'s' if result.frames != 1 else ''} "
               f"in {result.seconds:.2f} s ({result.fps:.1f} frames/s)")


@main.command()
@click.argument("file", type=click.Path(dir_okay=False))
@click.option("--port", type=click.IntRange(0, 65535), default=0, show_default=True,
              help="Port to listen on (0: a free one).")
@click.option("--host", default=None, metavar="H", help="Listen on H instead of 127.0.0.1.")
@click.option("--allow-dir", is_flag=True, help="Also let the page open the .charli scripts beside FILE, "
              "and edit the files it includes from there (others open read-only).")
@click.option("--no-token", is_flag=True,
              help="Serve without the token printed in the URL: every user of this machine can then edit FILE.")
@include_dir_option
def studio(file: str, port: int, host: str | None, allow_dir: bool, no_token: bool,
           include_dirs: tuple[str, ...]) -> None:
    """Edit FILE in the web studio: script and scene side by side. Prints the URL to open (with the token
    every request needs)."""
    from ..studio.server import serve

    try:
        serve(file, host=host, port=port, allow_dir=allow_dir, token=not no_token, include_dirs=include_dirs)
    except CharliError as err:
        _report(err)
        sys.exit(1)
    except KeyboardInterrupt:
        pass


@main.command()
@click.argument("name", nargs=-1)
def doc(name: tuple[str, ...]) -> None:
    """The language reference: every name a script can use, or the entry of NAME (`charli doc cube`,
    `charli doc cube to mesh`)."""
    from rich.console import Console

    from ..reference import entries, lookup
    from ..reference.terminal import entry, listing

    try:
        found = entries()
    except CharliError as err:  # a plug-in that fails to load
        _report(err)
        sys.exit(1)
    console = Console()
    if not name:
        console.print(listing(found))
        return
    wanted = " ".join(name)
    hits = lookup(found, wanted)
    if not hits:
        hint = did_you_mean(wanted, [e.name for e in found])
        click.echo(f"no entry `{wanted}` in the language reference" + (f" ({hint})" if hint else ""), err=True)
        sys.exit(1)
    for e in hits:
        console.print(entry(e))


@main.command()
def lsp() -> None:
    """The language server: speaks the Language Server Protocol over standard input and output (for
    editors; needs the lsp extra, `pip install charli[lsp]`)."""
    try:
        from ..lsp.server import main as serve
    except ImportError as exc:
        click.echo(f"charli lsp needs pygls and lsprotocol: pip install 'charli[lsp]' ({exc})", err=True)
        sys.exit(1)
    serve()


from .export import export_command  # noqa: E402

main.add_command(export_command)

from .bake import bake_command  # noqa: E402

main.add_command(bake_command)

