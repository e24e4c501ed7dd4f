"""The script a studio edits: its text as edited, its state on disk, saving, and changes from outside.

In: the path the studio was started with (and, with `allow_dir`, the names of
scripts beside it), the editor's text. Out: saves that lose nothing — an
atomic write, the previous version kept as `FILE~`; when the file changed on
disk since it was read or written (another editor, a `git checkout`), a save
is refused as a *conflict* and the user chooses: reload the disk's version,
keep both (theirs is written beside as `NAME.mine.charli` and the editor
takes the disk's), or overwrite (the disk's version becomes the backup).

What may be touched: the script itself, its backup and the keep-both copies
beside it; with `allow_dir`, other `.charli` scripts in the same folder,
by plain name (no separators, no `..`, no links out of the folder). Nothing
else is read or written.

The editor's text has `\\n` line ends (CodeMirror's); a file written with
`\\r\\n` is written back with them.
"""

from __future__ import annotations

import hashlib
import os
import threading
from dataclasses import dataclass

from ..errors import CharliFileError
from ..fileio import encode_text, write_atomic
from .protocol import ProtocolError, apply_changes

SUFFIX = ".charli"
MAX_SCRIPT = 16 * 1024 * 1024
MAX_COPIES = 100
MAX_LOG = 10_000   # the updates kept for pages that are behind (one further back takes the whole text)


@dataclass(frozen=True, slots=True)
class Update:
    """One accepted edit: the page (`client`) that made it, and its CodeMirror change set as JSON."""

    client: str
    changes: list


@dataclass(frozen=True, slots=True)
class Reset:
    """The buffer replaced from outside (a reload, another script opened): edits made before it
    cannot be rebased over it."""

    text: str
    reason: str


@dataclass(frozen=True, slots=True)
class Pushed:
    """What became of a push: "accepted", "behind" (based on an older version: the page rebases it over
    the updates it lacks and pushes again) or "refused" (it cannot be applied: `reason` says why)."""

    status: str
    version: int
    reason: str = ""


@dataclass(frozen=True, slots=True)
class DiskState:
    """What the file held when last read or written: its bytes' digest (None: no file), its text
    with `\\n` line ends, and the line end and byte-order mark it had."""

    digest: bytes | None
    text: str
    newline: str = "\n"
    bom: bool = False


@dataclass(frozen=True, slots=True)
class Outcome:
    """What a save or a resolution did: `status` is "saved", "conflict", "reloaded" or "unchanged";
    `text` the disk's text (conflict, reloaded); `copy` the keep-both copy written; `backup` the
    backup written."""

    status: str
    text: str | None = None
    copy: str | None = None
    backup: str | None = None
    version: int | None = None   # the buffer's version written (saved) or taken (reloaded)


def _digest(data: bytes | None) -> bytes | None:
    return None if data is None else hashlib.blake2b(data, digest_size=20).digest()


def _decode(data: bytes | None, path: str) -> DiskState:
    if data is None:
        return DiskState(None, "")
    bom = data.startswith(b"\xef\xbb\xbf")
    try:
        raw = data[3:].decode("utf-8") if bom else data.decode("utf-8")
    except UnicodeDecodeError as exc:
        raise CharliFileError(f"cannot read: it is not UTF-8 text ({exc.reason} at byte {exc.start})",
                              file=path) from None
    newline = "\r\n" if "\r\n" in raw else "\n"
    return DiskState(_digest(data), raw.replace("\r\n", "\n").replace("\r", "\n"), newline, bom)


class Session:
    """One script being edited: the buffer (`text`, `version`) and the disk state it is based on.

    `version` counts the entries of the edit log: each accepted update, and each reset (the buffer
    replaced from outside), makes one. Methods are safe to call from several threads (each
    connection's work runs in a worker thread).
    """

    def __init__(self, path: str | os.PathLike, allow_dir: bool = False, include_dirs=()) -> None:
        real = os.path.realpath(os.fspath(path))
        self.directory = os.path.dirname(real)
        if not os.path.isdir(self.directory):
            raise CharliFileError(f"cannot edit {os.fspath(path)}: no folder {self.directory}", file=os.fspath(path))
        if os.path.exists(real) and not os.path.isfile(real):
            raise CharliFileError(f"cannot edit {os.fspath(path)}: it is not a file", file=os.fspath(path))
        self.allow_dir = allow_dir
        self.include_dirs = tuple(include_dirs)  # where the script's `include`s look (--include-dir)
        self.lock = threading.RLock()
        self.path = real
        self.base = _decode(self._read(), real)
        self.text = self.base.text
        self.version = 0
        self.log: list[Update | Reset] = []   # log[i] made version log_base + i + 1
        self.log_base = 0

    # ---------------------------------------------------------------- paths
    @property
    def name(self) -> str:
        return os.path.basename(self.path)

    @property
    def backup_path(self) -> str:
        return self.path + "~"

    def sibling(self, name: str) -> str:
        """The path of a script beside this one, given by plain name (raises CharliFileError unless
        `allow_dir` is on and the name is a `.charli` file in the same folder)."""
        if not self.allow_dir:
            raise CharliFileError("this studio edits one script only (start it with --allow-dir to open "
                                  "the scripts beside it)")
        bad = (not name or name != os.path.basename(name) or "/" in name or "\\" in name or "\0" in name
               or name in (".", "..") or name.startswith(".") or not name.endswith(SUFFIX))
        if bad:
            raise CharliFileError(f"cannot open {name!r}: give the name of a {SUFFIX} script in this folder")
        path = os.path.join(self.directory, name)
        real = os.path.realpath(path)
        if os.path.dirname(real) != self.directory:
            raise CharliFileError(f"cannot open {name!r}: it leads out of this folder")
        return real

    def scripts(self) -> list[str]:
        """The scripts beside this one that may be opened (with `allow_dir`), by name."""
        if not self.allow_dir:
            return []
        names = []
        for entry in sorted(os.listdir(self.directory)):
            try:
                if self.sibling(entry) and os.path.isfile(os.path.join(self.directory, entry)):
                    names.append(entry)
            except CharliFileError:
                continue
        return names

    def _copy_path(self) -> str:
        stem = self.name[:-len(SUFFIX)] if self.name.endswith(SUFFIX) else self.name
        for n in range(1, MAX_COPIES + 1):
            path = os.path.join(self.directory, f"{stem}.mine{'' if n == 1 else n}{SUFFIX}")
            if not os.path.lexists(path):
                return path
        raise CharliFileError(f"cannot keep both: {MAX_COPIES} copies of {self.name} are there already")

    # ---------------------------------------------------------------- disk
    def _read(self, path: str | None = None) -> bytes | None:
        path = path or self.path
        try:
            if os.path.getsize(path) > MAX_SCRIPT:
                raise CharliFileError(f"cannot read: larger than {MAX_SCRIPT // (1024 * 1024)} MB", file=path)
            with open(path, "rb") as f:
                return f.read()
        except FileNotFoundError:
            return None
        except OSError as exc:
            raise CharliFileError(f"cannot read: {exc.strerror or exc}", file=path) from None

    def _encoded(self, text: str, like: DiskState) -> bytes:
        """The buffer as the file's bytes (its newlines, its byte-order mark); a character UTF-8 cannot
        hold (a lone surrogate) is an error naming its line and column, and nothing is written."""
        body = encode_text(text, self.path)
        if like.newline != "\n":
            body = body.replace(b"\n", like.newline.encode("ascii"))
        return b"\xef\xbb\xbf" + body if like.bom else body

    @property
    def dirty(self) -> bool:
        """Whether the buffer differs from what the file held when last read or written."""
        return self.text != self.base.text

    def push(self, version: int, updates: list[tuple[str, list]]) -> Pushed:
        """Apply a page's updates ((client, change set) pairs) if they are based on the current version."""
        with self.lock:
            if version != self.version:
                if 0 <= version < self.version:
                    return Pushed("behind", self.version)
                return Pushed("refused", self.version, f"an edit based on version {version}, which this "
                                                       f"studio never had (it is at {self.version})")
            text = self.text
            try:
                for _, changes in updates:
                    text = apply_changes(text, changes)
            except ProtocolError as err:
                return Pushed("refused", self.version, f"an edit that does not fit the script: {err.message}")
            if self.too_large(text):
                return Pushed("refused", self.version,
                              f"the script would be larger than {MAX_SCRIPT // (1024 * 1024)} MB, the most "
                              "the studio reads: that edit was not made")
            self.text = text
            for client, changes in updates:
                self._append(Update(client, changes))
            return Pushed("accepted", self.version)

    def too_large(self, text: str) -> bool:
        """Whether the file written for `text` would be larger than the studio reads (MAX_SCRIPT)."""
        if 5 * len(text) + 3 <= MAX_SCRIPT:   # UTF-8 takes at most 4 bytes, a CRLF line end one more
            return False
        return len(self._encoded(text, self.base)) > MAX_SCRIPT

    def edit(self, text: str, client: str = "") -> int:
        """Replace the whole buffer, as one update of the log (for the API and tests); its new version."""
        with self.lock:
            if self.too_large(text):
                raise CharliFileError(f"the script would be larger than {MAX_SCRIPT // (1024 * 1024)} MB")
            old = self.text
            changes = [[len(old.encode("utf-16-le", "surrogatepass")) // 2, *text.split("\n")]] if old or text else []
            self.text = text
            self._append(Update(client, changes))
            return self.version

    def _append(self, entry: Update | Reset) -> None:
        self.log.append(entry)
        self.version += 1
        if len(self.log) > MAX_LOG:
            drop = len(self.log) - MAX_LOG
            del self.log[:drop]
            self.log_base += drop

    def _reset(self, text: str, reason: str) -> None:
        self.text = text
        self._append(Reset(text, reason))

    def since(self, version: int) -> tuple[list[Update | Reset] | None, int]:
        """The log entries after `version` (None when they are no longer kept), and the current version."""
        with self.lock:
            if version < self.log_base or version > self.version:
                return None, self.version
            return self.log[version - self.log_base:], self.version

    def disk_change(self) -> DiskState | None:
        """The file's state when it changed on disk since last read or written, else None."""
        with self.lock:
            data = self._read()
            if _digest(data) == self.base.digest:
                return None
            return _decode(data, self.path)

    # ---------------------------------------------------------------- saving and resolving
    def save(self) -> Outcome:
        """Write the buffer (atomically, the previous version kept as FILE~), unless the file changed
        on disk meanwhile: then a conflict, with the disk's text, and nothing written."""
        with self.lock:
            data = self._read()
            if _digest(data) != self.base.digest:
                return Outcome("conflict", text=_decode(data, self.path).text)
            return self._write(data)

    def _write(self, previous: bytes | None) -> Outcome:
        like = self.base if self.base.digest is not None else DiskState(None, "")
        data = self._encoded(self.text, like)  # (a buffer that cannot be written touches no file)
        backup = None
        if previous is not None:
            write_atomic(self.backup_path, previous)
            backup = self.backup_path
        write_atomic(self.path, data)
        self.base = DiskState(_digest(data), self.text, like.newline, like.bom)
        return Outcome("saved", backup=backup, version=self.version)

    def resolve(self, action: str) -> Outcome:
        """After a conflict or a change on disk: "reload" (the buffer takes the disk's text),
        "keep-both" (the buffer is written beside as NAME.mine.charli, then reloaded) or "overwrite"
        (the buffer is written; the disk's version becomes the backup)."""
        with self.lock:
            if action == "overwrite":
                return self._write(self._read())
            copy = None
            if action == "keep-both":
                copy = self._copy_path()
                write_atomic(copy, self._encoded(self.text, self.base))
            elif action != "reload":
                raise CharliFileError(f"no such resolution {action!r}")
            self.base = _decode(self._read(), self.path)
            reason = (f"your version was kept as {os.path.basename(copy)}; reloaded {self.name}" if copy
                      else f"reloaded {self.name}")
            self._reset(self.base.text, reason)
            return Outcome("reloaded", text=self.text, copy=copy, version=self.version)

    def take_disk(self, state: DiskState) -> None:
        """Follow a change on disk (the buffer was clean): the buffer becomes the disk's text."""
        with self.lock:
            self.base = state
            self._reset(state.text, f"{self.name} changed on disk: reloaded")

    def switch(self, name: str) -> Outcome:
        """Edit another script beside this one (`allow_dir`); refused while the buffer has unsaved edits."""
        with self.lock:
            path = self.sibling(name)
            if self.dirty:
                raise CharliFileError(f"save {self.name} first: it has unsaved edits")
            if not os.path.isfile(path):
                raise CharliFileError(f"cannot open {name!r}: no such script")
            self.base = _decode(self._read(path), path)
            self.path = path
            self._reset(self.base.text, f"opened {self.name}")
            return Outcome("reloaded", text=self.text)
