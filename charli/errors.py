"""Errors caused by input: every one is a `CharliError` with a position.

A diagnostic names the file, line and column, quotes the source line and puts
a caret under the offending span, so a user never sees a Python traceback::

    CharliError                 base; .file .line .column .end_column .message
    ├── CharliSyntaxError       the text is not Charli (expected versus found)
    ├── CharliNameError         an unknown or misused name ("did you mean ...?")
    ├── CharliArityError        wrong number or kind of arguments to a type
    ├── CharliEvaluationError   division by zero, NaN, wrong kind of value while traversing
    ├── CharliBudgetError       a realisation too large or nested too deep
    └── CharliFileError         a file that cannot be read or written

`CharliErrors` carries several diagnostics at once (the parser recovers and
reports every syntax and name error of a file in one run). A file's
diagnostics are collected into an `ErrorList`, which stops the run once it
holds `MAX_ERRORS` of them ("too many errors; stopping"), so the cost of a
file of junk is bounded by the cap, not by its length. A diagnostic is
formatted once, when first shown, and quotes at most a window of a long line.

Non-finite values (docs/robustness.md): a transform, geometry or attribute
value that becomes NaN or infinite is a `CharliEvaluationError` at the
statement that produced it, raised at the instant it happens and naming the
frame. Renderers, exporters and JSON output therefore never see one; values
too large for them (beyond `LARGEST`) are refused there with a positioned
error, never left to fail inside NumPy.
"""

from __future__ import annotations

import bisect
from array import array
from dataclasses import dataclass, field

MAX_ERRORS = 100
"""Diagnostics collected from one file before the run stops."""

LARGEST = 1e30
"""The largest coordinate renderers and exporters take: far beyond any scene's scale, small enough
that squaring it (lengths, normals, projections) stays finite in float64 and that it fits float32."""

MAX_TIME = 1e12
"""The farthest instant a kernel realises, in seconds either way (thirty thousand years): its frame
number is finite at any frame rate a kernel takes, and exact at up to a thousand frames a second."""

MAX_FPS = 1e6
"""The highest frame rate a kernel takes."""

MATH_ERRORS = (ArithmeticError, ValueError)
"""What Python's arithmetic and `math` functions raise on numbers outside their domain or range
(`math.fmod(inf, 1)`, `math.exp(1e308)`, `1 / 0`): compiled expressions and the helpers they call turn
these into a `CharliEvaluationError` (`charli.kernel.codegen`), never let them out."""


def math_reason(exc: BaseException) -> str:
    """What one of the `MATH_ERRORS` says, for a message: its text, else its class's name."""
    return str(exc) or type(exc).__name__

BOM = "\ufeff"
_WINDOW = 120  # columns of a long source line quoted around the caret


FILE_SHIFT = 40
"""Offsets into the n-th file of a load (the script is 0, its includes 1, 2, ...) start at n << 40,
so one offset names the file as well as the place, and the spans of statements read from an
included file point there (a file of up to a terabyte)."""


@dataclass(frozen=True, slots=True)
class Source:
    """A script's text and name, with the line table that turns offsets into positions.

    `base` is where this file's offsets start (n << FILE_SHIFT for the n-th file
    of a load); `table` the list of every Source of that load, by n, shared by
    them all (None for a lone script), so that any of them can find the file an
    offset points into (`at`); `included_from` the (Source, start, end) of the
    `include` that first brought this file in.

    `bom`: the file began with a UTF-8 byte-order mark; it is not part of `text` (so columns
    count from the first character a reader sees), and writers put it back.
    """

    text: str
    filename: str = "<string>"
    line_starts: array = field(default_factory=lambda: array("q", [0]), compare=False, repr=False)
    base: int = field(default=0, compare=False)
    table: list | None = field(default=None, compare=False, repr=False)
    included_from: tuple | None = field(default=None, compare=False, repr=False)
    bom: bool = field(default=False, compare=False)

    @classmethod
    def of(cls, text: str, filename: str = "<string>", *, base: int = 0, table: list | None = None,
           included_from: tuple | None = None) -> "Source":
        bom = text.startswith(BOM)
        if bom:
            text = text[1:]
        # an array of machine ints: a tuple of Python ints would outweigh the text itself
        starts = array("q", [0])
        find = text.find
        i = find("\n")
        while i >= 0:
            starts.append(i + 1)
            i = find("\n", i + 1)
        return cls(text, filename, starts, base, table, included_from, bom)

    def at(self, offset: int | None) -> "Source":
        """The Source of the load that `offset` points into (this one for a lone script)."""
        if self.table is None or offset is None or offset < 0:
            return self
        n = offset >> FILE_SHIFT
        return self.table[n] if n < len(self.table) else self

    def move_to(self, text: str, line_starts: array) -> None:
        """Become the source of an edited text (`Kernel.update_source`), in place: what was compiled
        from the old text reports its errors against the new one, at spans the edit moved."""
        object.__setattr__(self, "text", text)
        object.__setattr__(self, "line_starts", line_starts)

    def position(self, offset: int) -> tuple[int, int]:
        """1-based (line, column) of a character offset."""
        offset = max(0, min(offset - self.base, len(self.text)))
        line = bisect.bisect_right(self.line_starts, offset) - 1
        return line + 1, offset - self.line_starts[line] + 1

    def line_span(self, line: int) -> tuple[int, int]:
        """(start, end) offsets of a 1-based line, without its newline."""
        starts = self.line_starts
        start = starts[line - 1]
        end = starts[line] - 1 if line < len(starts) else len(self.text)
        return start, end

    def line_text(self, line: int) -> str:
        start, end = self.line_span(line)
        return self.text[start:end]


class CharliError(Exception):
    """An error caused by input, with its position in a script when it has one."""

    kind = "error"

    def __init__(
        self,
        message: str,
        source: Source | None = None,
        start: int | None = None,
        end: int | None = None,
        *,
        hint: str | None = None,
        frame: int | None = None,
        file: str | None = None,
    ) -> None:
        self.message = message
        self.source = source
        self.start = start
        self.end = end if end is not None else (start + 1 if start is not None else None)
        self.hint = hint
        self.frame = frame
        if source is not None and start is not None:
            source = source.at(start)   # an offset into an included file: that file
            self.source = source
        self.file = file if file is not None else (source.filename if source else None)
        self._formatted: tuple | None = None
        if source is not None and start is not None:
            self.line, self.column = source.position(start)
            end_line, end_col = source.position(max(self.end, start + 1))
            if end_line != self.line:
                line_start, line_end = source.line_span(self.line)
                end_col = line_end - line_start + 1
            self.end_column = end_col
        else:
            self.line = self.column = self.end_column = None
        super().__init__(message)

    def located(self, source: Source, start: int, end: int, frame: int | None = None) -> "CharliError":
        """A copy of this error placed at a span (for errors raised below the traversal)."""
        return type(self)(self.message, source, start, end, hint=self.hint,
                          frame=frame if frame is not None else self.frame)

    def placed(self, source: Source, start: int, end: int) -> "CharliError":
        """This error if it has a position already, else a copy of it placed at a span: how a statement
        places what the code below it raised without one (`raise err.placed(...) from None`)."""
        return self if self.source is not None else self.located(source, start, end)

    def format(self) -> str:
        """`file:line:col: error: message`, the source line, and a caret under the span.

        Made once (again only if the frame is set afterwards); a line longer than the window is
        quoted around the caret, so a diagnostic costs the same on a line of ten million characters.
        """
        key = (self.frame, self.file)
        if self._formatted is not None and self._formatted[0] == key:
            return self._formatted[1]
        text = self.headline()
        if self.source is not None and self.line is not None:
            quoted, caret = self.quote()
            text += f"\n    {quoted}\n    {caret}"
        if self.hint:
            text += f"\n  hint: {self.hint}"
        text += self.include_chain()
        self._formatted = (key, text)
        return text

    def headline(self) -> str:
        """The first line of the diagnostic: `file:line:col: error: message (at frame N)`."""
        where = self.file or "<input>"
        if self.line is not None:
            where += f":{self.line}:{self.column}"
        text = f"{where}: error: {self.message}"
        if self.frame is not None:
            text += f" (at frame {self.frame})"
        return text

    def include_chain(self) -> str:
        """`  included from main.charli:3:1` lines: the includes that brought the erring file in."""
        lines, src, seen = [], self.source, 0
        while src is not None and src.included_from is not None and seen < 100:
            by, start, _ = src.included_from
            line, column = by.position(start)
            lines.append(f"\n  included from {by.filename}:{line}:{column}")
            src, seen = by, seen + 1
        return "".join(lines)

    def quote(self) -> tuple[str, str]:
        """(the source line, or a window of it around the span; the caret line under the span)."""
        line_start, line_end = self.source.line_span(self.line)
        col = self.column - 1
        width = max(1, (self.end_column or self.column + 1) - self.column)
        lo, hi = 0, line_end - line_start
        if hi > _WINDOW:
            lo = max(0, col - _WINDOW // 3)
            hi = min(hi, lo + _WINDOW)
            width = max(1, min(width, hi - col))
        text = self.source.text[line_start + lo:line_start + hi]
        prefix = "..." if lo > 0 else ""
        suffix = "..." if line_start + hi < line_end else ""
        return prefix + text + suffix, " " * (len(prefix) + col - lo) + "^" * width

    def __str__(self) -> str:
        return self.format()

    def __reduce__(self):
        # (pickled whole, position included: the frame farm sends errors between processes)
        return _rebuild, (type(self), dict(self.__dict__))


def _rebuild(cls, state: dict) -> CharliError:
    err = cls.__new__(cls)
    Exception.__init__(err, state.get("message"))
    err.__dict__.update(state)
    return err


class CharliSyntaxError(CharliError):
    """The text does not follow the grammar."""


class CharliNameError(CharliError):
    """A name that is unknown where it stands, or used as the wrong kind of thing."""


class CharliArityError(CharliError):
    """A call with the wrong number or kind of arguments."""


class CharliEvaluationError(CharliError):
    """An expression that cannot be evaluated: division by zero, NaN, wrong kind of value."""


class CharliBudgetError(CharliError):
    """A realisation larger than `max_records`, or nested deeper than `max_depth`."""


class CharliFileError(CharliError):
    """A file that cannot be read, parsed or written."""


class CharliErrors(CharliError):
    """Several diagnostics of one file, reported together; `.errors` lists them in order.

    `stopped`: the run stopped at `MAX_ERRORS` diagnostics; the text says so on its last line.
    """

    def __init__(self, errors: list[CharliError], stopped: bool = False) -> None:
        self.errors = sorted(errors, key=lambda e: (e.line or 0, e.column or 0))
        self.stopped = stopped
        first = self.errors[0]
        self.message = first.message
        self.source, self.start, self.end = first.source, first.start, first.end
        self.hint, self.frame, self.file = first.hint, first.frame, first.file
        self.line, self.column, self.end_column = first.line, first.column, first.end_column
        self._formatted = None
        Exception.__init__(self, self.message)

    def format(self) -> str:
        text = "\n".join(e.format() for e in self.errors)
        return text + "\ntoo many errors; stopping" if self.stopped else text


class ErrorList(list):
    """The diagnostics of one run: one more than `MAX_ERRORS` stops the run with the first ones."""

    def append(self, err: CharliError) -> None:
        if len(self) >= MAX_ERRORS:
            raise CharliErrors(list(self), stopped=True)
        super().append(err)


def did_you_mean(name: str, candidates) -> str | None:
    """A hint naming the closest known name, when one is close enough."""
    import difflib

    close = difflib.get_close_matches(name, list(candidates), n=1, cutoff=0.7)
    return f"did you mean `{close[0]}`?" if close else None
