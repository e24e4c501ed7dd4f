"""The front end in one call: source text in, a resolved scene description out.

parse (syntax tree) → resolve (scene description); every syntax and name error
of the file is collected and raised together.
"""

from __future__ import annotations

from ..errors import CharliError, CharliErrors, CharliFileError
from ..scene.description import Description
from ..types.assets import Assets
from .include import Includer, main_source
from .parser import parse
from .resolve import resolve


def read_description(text: str, filename: str = "<string>", registry=None, *, include_dirs=(),
                     assets: Assets | None = None) -> Description:
    """Parse and resolve `text`, reading the files it includes (`charli.lang.include`: relative to
    `filename`'s folder, then `CHARLI_PATH`, then `include_dirs`) through `assets`; raises the
    error, or `CharliErrors` when there are several."""
    if registry is None:
        from ..kernel.registry import Registry

        registry = Registry.default()
    assets = assets if assets is not None else Assets()
    source = main_source(text, filename)
    errors: list[CharliError] = []
    tree = parse(source, errors)
    includer = Includer(source, include_dirs, assets)
    description = resolve(tree, source, registry, errors, consume=True, includer=includer)
    if errors:
        raise errors[0] if len(errors) == 1 else CharliErrors(errors)
    description.include_dirs = tuple(include_dirs)
    description.assets = assets
    return description


def read_text(path: str, assets: Assets | None = None) -> str:
    """A script file's text (UTF-8); CharliFileError when it cannot be read."""
    try:
        data = assets.read(path) if assets is not None else open(path, "rb").read()
        return data.decode("utf-8")
    except (OSError, UnicodeDecodeError) as exc:
        raise CharliFileError(f"cannot read {path}: {exc}", file=path) from None


def read_file(path: str, registry=None, *, include_dirs=(), assets: Assets | None = None) -> Description:
    """`read_description` of a file's contents (UTF-8)."""
    assets = assets if assets is not None else Assets()
    return read_description(read_text(path, assets), path, registry, include_dirs=include_dirs, assets=assets)
