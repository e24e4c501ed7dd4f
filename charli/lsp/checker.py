"""Diagnostics of a script as it is typed: text and edits in, the errors of `charli check` out.

`check` is the checker of `charli check` (parse, then resolve, every error
collected). `IncrementalChecker` gives the same diagnostics after an edit
without checking the whole file again, so that a one-character change in a
10,000-statement file is answered in milliseconds (bench/lsp.py): a full
parse and resolve of such a file takes about a second.

How: the script's top level is cut after each top-level statement that
parsed (its `;`). The parser is at the start of a top-level statement at
each cut, and what it does from there depends only on the text after it, so
an edit between two cuts is checked by parsing the text between them alone
and resolving its statements in the script's scope — as long as the slice
ends with a statement that parsed right up to its end (else the next segment
joins the slice), and neither the edit nor the slice touches the
declarations (variables, controllers, definitions), whose change can alter
any statement: then the whole file is checked again.
"""

from __future__ import annotations

import bisect
from dataclasses import dataclass

from ..errors import MAX_ERRORS, CharliError, CharliErrors, CharliNameError, ErrorList, Source
from ..lang import syntax as S
from ..lang.lexer import tokenize
from ..lang.parser import Parser
from ..lang.resolve import Resolver, resolve, scope_for
from ..scene import description as D


@dataclass(frozen=True, slots=True)
class Diagnostic:
    """One error of a script: its span (character offsets), its message and hint."""

    start: int
    end: int
    message: str
    hint: str | None = None
    kind: str = "error"

    @classmethod
    def of(cls, err: CharliError, shift: int = 0) -> "Diagnostic":
        start = err.start if err.start is not None else 0
        end = err.end if err.end is not None else start
        return cls(start + shift, max(end, start) + shift, err.message, err.hint, type(err).__name__)


def _parse(source: Source, errors: ErrorList) -> tuple[S.Script | None, object]:
    """The syntax tree and tokens; no tree (or no tokens) when the run gave up (too many errors)."""
    try:
        tokens = tokenize(source, errors, plain=False)  # (every token: the cuts fall after `;` tokens)
    except CharliErrors:
        return None, None
    try:
        return Parser(tokens, errors).script(), tokens
    except CharliErrors:
        return None, tokens


def _token_end(tokens, j: int) -> int:
    return tokens.starts[j] + len(tokens.texts[j])


def _cuts(tree: S.Script, tokens) -> tuple[int, list[int]] | None:
    """(where the statements' region starts, the offset after each top-level statement's `;`), or
    None when a declaration stands after a statement (an error the slices cannot reproduce)."""
    body = tree.body
    stmts = body.stmts
    decl_starts = [x.start for x in (*body.vars, *body.controls, *body.defs)]
    starts = tokens.starts
    if stmts:
        if decl_starts and max(decl_starts) > stmts[0].start:
            return None
        j = bisect.bisect_left(starts, stmts[0].start)
        first = _token_end(tokens, j - 1) if j > 0 else 0
    else:  # no statement: only text added at the very end can be checked alone
        first = len(tokens.source.text) if decl_starts else 0
    cuts = []
    for st in stmts:
        j = bisect.bisect_left(starts, st.end)
        if tokens.kinds[j] != ";":
            return None
        cuts.append(starts[j] + 1)
    return first, cuts


_DECLARING = frozenset(("def", "var", "control", "include"))  # (`include` places declarations too)


class IncrementalChecker:
    """The diagnostics of one document, kept up to date through its edits.

    `full_checks` and `slice_checks` count how each update was done (the
    tests assert them; `bench/lsp.py` times them).
    """

    def __init__(self, text: str, filename: str, registry) -> None:
        self.filename = filename
        self.registry = registry
        self.full_checks = 0
        self.slice_checks = 0
        self._full(text)

    # -------------------------------------------------------------------- results
    @property
    def diagnostics(self) -> list[Diagnostic]:
        out = list(self.head)
        for segment in self.segments:
            out.extend(segment)
        return out

    # -------------------------------------------------------------------- checking
    def _full(self, text: str) -> None:
        self.full_checks += 1
        self.text = text
        source = Source.of(text, self.filename)
        errors = ErrorList()  # (as `charli check`: the first MAX_ERRORS, then it stops)
        tree, tokens = _parse(source, errors)
        try:
            self.description = resolve(tree, source, self.registry, errors) if tree is not None else None
        except CharliErrors:
            tree = self.description = None
        diagnostics = sorted((Diagnostic.of(e) for e in errors), key=lambda d: (d.start, d.end))
        cuts = _cuts(tree, tokens) if tree is not None else None
        if cuts is None:  # no slicing: every update is a full check
            self.first, self.cuts, self.scope = None, [], None
            self.head, self.segments = diagnostics, []
            return
        self.first, self.cuts = cuts
        self.scope = scope_for(self.description.root)
        bounds = [self.first, *self.cuts]
        self.head = [d for d in diagnostics if d.start < self.first]
        self.segments = [[] for _ in bounds]  # segment i: [bounds[i], bounds[i + 1]); the last runs to the end
        for d in diagnostics:
            if d.start >= self.first:
                self.segments[bisect.bisect_right(bounds, d.start) - 1].append(d)

    def replace(self, start: int, end: int, new: str) -> list[Diagnostic]:
        """Apply one edit (characters start..end of the current text become `new`); the diagnostics."""
        text = self.text[:start] + new + self.text[end:]
        if self.first is None or start < self.first or (start == self.first and not self.cuts):
            self._full(text)
            return self.diagnostics
        bounds = [self.first, *self.cuts]
        delta = len(new) - (end - start)
        i0 = bisect.bisect_right(bounds, start) - 1
        i1 = bisect.bisect_right(bounds, max(start, end - 1)) - 1
        while True:
            lo = bounds[i0]
            hi = bounds[i1 + 1] + delta if i1 + 1 < len(bounds) else len(text)
            result = self._slice(text, lo, hi, tail=i1 + 1 >= len(bounds))
            if result is not None:
                break
            if i1 + 1 >= len(bounds):  # the tail would not slice: the declarations are involved
                self._full(text)
                return self.diagnostics
            i1 += 1
        new_cuts, new_diagnostics = result
        self.slice_checks += 1
        self.text = text
        after = [c + delta for c in self.cuts[i1:]]  # bounds[i1 + 1:] are cuts[i1:]
        self.cuts = self.cuts[:i0] + new_cuts + after
        pieces: list[list[Diagnostic]] = [[] for _ in range(len(new_cuts) + 1)]
        inner = [lo, *new_cuts]
        for d in new_diagnostics:
            pieces[bisect.bisect_right(inner, d.start) - 1].append(d)
        shifted = [[Diagnostic(d.start + delta, d.end + delta, d.message, d.hint, d.kind) for d in seg]
                   if delta else seg for seg in self.segments[i1 + 1:]]
        self.segments = self.segments[:i0] + pieces + shifted
        if sum(map(len, self.segments)) + len(self.head) >= MAX_ERRORS:  # a full parse would give up
            self._full(text)
        return self.diagnostics

    def _slice(self, text: str, lo: int, hi: int, tail: bool):
        """Check text[lo:hi] as top-level statements: (its cuts, its diagnostics), or None when the
        slice does not stand alone (a declaration in it, or its last statement runs past its end)."""
        piece = text[lo:hi]
        source = Source.of(piece, self.filename)
        errors = ErrorList()
        tree, tokens = _parse(source, errors)
        if tree is None:
            return None
        body = tree.body
        if not _DECLARING.isdisjoint(tokens.kinds):  # a declaration, even a broken one: its errors
            return None                              # depend on what stands before it
        stmts = body.stmts
        if not tail and not (stmts and _ends_at(tokens, stmts[-1], len(piece))):
            return None
        resolver = Resolver(source, self.registry, errors)
        try:
            items = resolver.stmts(stmts, self.scope, top=True)
            resolver.check_model_arguments()
            for item in items:
                if isinstance(item, D.Prototype):
                    resolver.error(CharliNameError, "a prototype stands in for a model: write it inside a "
                                   "definition", item.start, item.end)
        except CharliErrors:  # (more than the cap in the slice alone: a full check says which)
            return None
        cuts = []
        for st in stmts:
            j = bisect.bisect_left(tokens.starts, st.end)
            cuts.append(lo + tokens.starts[j] + 1)
        diagnostics = sorted((Diagnostic.of(e, lo) for e in errors), key=lambda d: (d.start, d.end))
        return cuts, diagnostics


def _ends_at(tokens, stmt, length: int) -> bool:
    """Whether the statement's `;` is the last token of the slice, ending at `length`."""
    j = bisect.bisect_left(tokens.starts, stmt.end)
    return tokens.kinds[j] == ";" and tokens.starts[j] + 1 == length


def check(text: str, filename: str, registry) -> list[Diagnostic]:
    """Every diagnostic of a script, as `charli check` finds them, in the order of the text."""
    return IncrementalChecker(text, filename, registry).diagnostics
