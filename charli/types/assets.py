"""The files a scene reads besides its script: paths in, bytes and parsed meshes out.

One `Assets` per kernel (no global cache): the included scripts and the mesh
files (`mesh("bunny.obj")`) are read through it, so that

- every file read is known by its absolute path with its contents
  (`files`), which is what the frame farm ships to its workers, so a worker
  on another machine needs none of the scene's folders;
- files given beforehand (`shipped`, the farm's worker side) are read from
  memory, not from disk;
- a parsed mesh is kept by path and content hash (SHA-256): building the
  same mesh again, or another `mesh` of the same file, parses it once, and
  a file whose contents changed on disk is parsed again.
"""

from __future__ import annotations

import hashlib
import os
from typing import Any, Callable


class Assets:
    """The files one scene has read (or was given), and the meshes parsed from them."""

    def __init__(self, shipped: dict[str, bytes] | None = None) -> None:
        self.shipped: dict[str, bytes] = dict(shipped or {})
        self.files: dict[str, bytes] = {}
        self._parsed: dict[tuple[str, str, str], Any] = {}
        self.parses = 0

    def exists(self, path: str) -> bool:
        path = os.path.abspath(path)
        return path in self.shipped or os.path.isfile(path)

    def read(self, path: str) -> bytes:
        """The contents of a file (shipped ones first); raises OSError when it cannot be read."""
        path = os.path.abspath(path)
        data = self.shipped.get(path)
        if data is None:
            with open(path, "rb") as f:
                data = f.read()
        self.files[path] = data
        return data

    def parsed(self, path: str, parse: Callable[[bytes, str], Any], part: str = "") -> Any:
        """`parse(contents, path)` of a file, kept by its path, the hash of its contents and
        `part` (which of its parts `parse` reads)."""
        data = self.read(path)
        key = (os.path.abspath(path), hashlib.sha256(data).hexdigest(), part)
        hit = self._parsed.get(key)
        if hit is None:
            hit = self._parsed[key] = parse(data, path)
            self.parses += 1
        return hit
