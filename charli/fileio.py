"""Writing files atomically: a temp file beside the target, then a rename.

A reader never sees a half-written file, and an error (or Ctrl-C) part way
leaves the previous version untouched.
"""

from __future__ import annotations

import os
import tempfile
from contextlib import contextmanager
from pathlib import Path

from .errors import CharliFileError


@contextmanager
def atomic_path(path: str | os.PathLike, suffix: str = ".tmp"):
    """A temporary path beside `path` to write to (for libraries that write files themselves);
    it replaces `path` when the block ends normally and is removed when it fails."""
    target = Path(path)
    directory = target.parent if str(target.parent) else Path(".")
    try:
        fd, tmp = tempfile.mkstemp(prefix=f".{target.name}.", suffix=suffix, dir=directory)
        os.close(fd)
    except OSError as exc:
        raise CharliFileError(f"cannot write {target}: {exc.strerror or exc}", file=str(target)) from None
    try:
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
            raise CharliFileError(f"cannot write {target}: {exc.strerror or exc}", file=str(target)) from None
        raise


def write_atomic(path: str | os.PathLike, data: str | bytes) -> None:
    """Replace `path` with `data` (text is written as UTF-8), all or nothing."""
    mode = "wb" if isinstance(data, bytes) else "w"
    with atomic_path(path) as tmp:
        with open(tmp, mode, **({} if mode == "wb" else {"encoding": "utf-8", "newline": ""})) as f:
            f.write(data)
            f.flush()
            os.fsync(f.fileno())
