"""The front end in one call: source text in, a resolved scene description out.

parse (syntax tree) → resolve (scene description); every syntax and name error
of the file is collected and raised together.
"""

from __future__ import annotations

from .. import fileio
from ..errors import CharliErrors, ErrorList
from ..fileio import decode_text, read_error
from ..scene.description import Description
from ..types.assets import Assets
from .include import Includer, main_source
from .parser import parse
from .resolve import resolve


def read_description(text: str, filename: str, registry, *, include_dirs=(),
                     assets: Assets | None = None) -> Description:
    """Parse and resolve `text` against `registry` (the kernel's: `charli.Registry.default()` for
    the shipped types), reading the files it includes (`charli.lang.include`: relative to
    `filename`'s folder, then `CHARLI_PATH`, then `include_dirs`) through `assets`; raises the
    error, or `CharliErrors` when there are several."""
    assets = assets if assets is not None else Assets()
    source = main_source(text, filename)
    errors = ErrorList()  # (stops the run at its cap)
    tree = parse(source, errors)
    includer = Includer(source, include_dirs, assets)
    description = resolve(tree, source, registry, errors, consume=True, includer=includer)
    if errors:
        raise errors[0] if len(errors) == 1 else CharliErrors(errors)
    description.include_dirs = tuple(include_dirs)
    description.assets = assets
    return description


def read_text(path: str, assets: Assets | None = None) -> str:
    """A script file's text (UTF-8, a byte-order mark kept; `charli.fileio`), read through `assets`
    when given (the files a farm ships); CharliFileError when it cannot be read."""
    if assets is None:
        return fileio.read_text(path)
    try:
        data = assets.read(path)
    except OSError as exc:
        raise read_error(path, exc) from None
    return decode_text(data, path)


def read_file(path: str, registry, *, include_dirs=(), assets: Assets | None = None) -> Description:
    """`read_description` of a file's contents (UTF-8, a byte-order mark kept)."""
    assets = assets if assets is not None else Assets()
    return read_description(read_text(path, assets), path, registry, include_dirs=include_dirs, assets=assets)
