"""The front end in one call: source text in, a resolved scene description out.

parse (syntax tree) → resolve (scene description); every syntax and name error
of the file is collected and raised together.
"""

from __future__ import annotations

from ..errors import CharliErrors, ErrorList, Source
from ..scene.description import Description
from .parser import parse
from .resolve import resolve


def read_description(text: str, filename: str = "<string>", registry=None) -> Description:
    """Parse and resolve `text`; raises the error, or `CharliErrors` when there are several."""
    if registry is None:
        from ..kernel.registry import Registry

        registry = Registry.default()
    source = Source.of(text, filename)
    errors = ErrorList()  # (stops the run at its cap)
    tree = parse(source, errors)
    description = resolve(tree, source, registry, errors, consume=True)
    if errors:
        raise errors[0] if len(errors) == 1 else CharliErrors(errors)
    return description


def read_file(path: str, registry=None) -> Description:
    """`read_description` of a file's contents (UTF-8, a byte-order mark kept)."""
    from ..fileio import read_text

    return read_description(read_text(path), path, registry)
