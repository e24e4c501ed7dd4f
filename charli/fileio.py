"""Reading scripts and writing files: a path in, text out; data in, a file replaced atomically.

Reading: UTF-8 text, a byte-order mark kept at the front of the text (`Source.of`
takes it off and remembers it, so writers put it back). Writing: a temp file beside
the target, then a rename, so a reader never sees a half-written file and an error
(or Ctrl-C) part way leaves the previous version untouched and no temp file behind.
A symlink is written through: its target is replaced, the link stays a link.
Every message names the path once (as the diagnostic's file).
"""

from __future__ import annotations

import os
import tempfile
from contextlib import contextmanager
from pathlib import Path

from .errors import CharliFileError, Source


def _reason(exc: OSError) -> str:
    return exc.strerror or str(exc)


def read_text(path: str | os.PathLike) -> str:
    """The text of a UTF-8 file (a byte-order mark kept as its first character); a file that cannot
    be read, or bytes that are not UTF-8, are a `CharliFileError` (the latter at its line and column)."""
    path = os.fspath(path)
    try:
        with open(path, "rb") as f:
            data = f.read()
    except OSError as exc:
        raise read_error(path, exc) from None
    return decode_text(data, path)


def read_error(path: str, exc: OSError) -> CharliFileError:
    """The error of a file that cannot be read, naming the path once."""
    what = "it is a folder" if isinstance(exc, IsADirectoryError) else _reason(exc)
    return CharliFileError(f"cannot read: {what}", file=path)


def decode_text(data: bytes, path: str) -> str:
    """A file's bytes as UTF-8 text; bytes that are not UTF-8 are a `CharliFileError` at their line
    and column."""
    try:
        return data.decode("utf-8")
    except UnicodeDecodeError as exc:
        shown = Source.of(data.decode("utf-8", errors="replace"), path)
        offset = len(data[:exc.start].decode("utf-8", errors="replace"))
        if shown.bom:
            offset -= 1
        raise CharliFileError(f"cannot read: the file is not UTF-8 text (byte 0x{data[exc.start]:02x})",
                              shown, offset, offset + 1) from None


def write_target(path: str | os.PathLike) -> Path:
    """The file a write of `path` replaces: the end of a chain of symlinks (the link itself stays)."""
    p = Path(path)
    return Path(os.path.realpath(p)) if p.is_symlink() else p


@contextmanager
def atomic_path(path: str | os.PathLike, suffix: str = ".tmp"):
    """A temporary path beside `path` to write to (for libraries that write files themselves);
    it replaces `path` (a symlink's target) when the block ends normally and is removed when
    anything fails, Ctrl-C included."""
    shown = os.fspath(path)
    target = write_target(path)
    directory = target.parent if str(target.parent) else Path(".")
    try:
        fd, tmp = tempfile.mkstemp(prefix=f".{target.name}.", suffix=suffix, dir=directory)
    except OSError as exc:
        raise CharliFileError(f"cannot write: {_reason(exc)}", file=shown) from None
    try:
        os.close(fd)
        yield tmp
        # keep the mode of the file replaced; a new file is readable by all (mkstemp makes it 0600)
        os.chmod(tmp, target.stat().st_mode & 0o7777 if target.exists() else 0o644)
        os.replace(tmp, target)
    except BaseException as exc:
        try:
            os.unlink(tmp)
        except OSError:
            pass
        if isinstance(exc, OSError):
            raise CharliFileError(f"cannot write: {_reason(exc)}", file=shown) from None
        raise


def write_atomic(path: str | os.PathLike, data: str | bytes) -> None:
    """Replace `path` with `data` (text is written as UTF-8), all or nothing.

    Text that UTF-8 cannot hold (a lone surrogate) is a `CharliFileError` naming the character, its
    line and its column, and nothing is written.
    """
    if isinstance(data, str):
        data = encode_text(data, os.fspath(path))
    with atomic_path(path) as tmp:
        with open(tmp, "wb") as f:
            f.write(data)
            f.flush()
            os.fsync(f.fileno())


def encode_text(text: str, filename: str = "<string>") -> bytes:
    """`text` as UTF-8; a character UTF-8 cannot hold is a `CharliFileError` whose one line names it,
    its line and its column (the studio shows it as it is)."""
    try:
        return text.encode("utf-8")
    except UnicodeEncodeError as exc:
        source = Source.of(text, filename)
        line, column = source.position(exc.start - (1 if source.bom else 0))
        raise CharliFileError(f"cannot write: the character U+{ord(text[exc.start]):04X} at line {line}, "
                              f"column {column} (a lone surrogate) cannot be written as UTF-8",
                              file=filename) from None
