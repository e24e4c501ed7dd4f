"""Character offsets and LSP positions: a text in, (line, UTF-16 column) and back out.

The Language Server Protocol counts columns in UTF-16 code units by default;
Python strings count code points. For ASCII text the two agree and the
conversion is a subtraction.
"""

from __future__ import annotations

import bisect

from ..errors import Source


class Lines:
    """The line table of one text."""

    def __init__(self, text: str) -> None:
        self.text = text
        self.starts = Source.of(text).line_starts
        self.ascii = text.isascii()

    def position(self, offset: int) -> tuple[int, int]:
        """0-based (line, UTF-16 column) of a character offset."""
        offset = max(0, min(offset, len(self.text)))
        line = bisect.bisect_right(self.starts, offset) - 1
        start = self.starts[line]
        if self.ascii:
            return line, offset - start
        return line, len(self.text[start:offset].encode("utf-16-le")) // 2

    def offset(self, line: int, character: int) -> int:
        """The character offset of a 0-based (line, UTF-16 column), clamped to the text."""
        if line >= len(self.starts):
            return len(self.text)
        start = self.starts[max(0, line)]
        end = self.starts[line + 1] - 1 if line + 1 < len(self.starts) else len(self.text)
        if self.ascii:
            return min(start + max(0, character), end)
        units = 0
        i = start
        while i < end and units < character:
            units += 2 if ord(self.text[i]) > 0xFFFF else 1
            i += 1
        return i
