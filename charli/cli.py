"""The `charli` command: check and format scripts (more verbs join as the kernel grows).

Every failure caused by input is printed as a diagnostic (file:line:col, the
source line and a caret) with exit status 1; nothing prints a traceback.
"""

from __future__ import annotations

import sys

import click

from .errors import CharliError
from .fileio import write_atomic


def _report(err: CharliError) -> None:
    click.echo(err.format(), err=True)


@click.group(context_settings={"help_option_names": ["-h", "--help"]})
@click.version_option(package_name="charli")
def main() -> None:
    """Charli: an animation kernel and script language."""


@main.command()
@click.argument("files", nargs=-1, required=True, type=click.Path(dir_okay=False))
def check(files: tuple[str, ...]) -> None:
    """Check scripts; print every diagnostic. Exit 0 when all are clean, 1 otherwise."""
    from .lang.load import read_file

    bad = 0
    for path in files:
        try:
            read_file(path)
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
def fmt(files: tuple[str, ...], check_only: bool, write_back: bool) -> None:
    """Write scripts in canonical form, comments kept (to standard output by default)."""
    from .lang.load import read_file
    from .lang.writer import write

    if check_only and write_back:
        raise click.UsageError("--check and --write exclude each other")
    failed = changed = 0
    for path in files:
        try:
            description = read_file(path)
            with open(path, encoding="utf-8") as f:
                original = f.read()
            text = write(description)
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


if __name__ == "__main__":
    main()
