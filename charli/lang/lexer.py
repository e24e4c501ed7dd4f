"""Lexer: Charli source text in, a token list and a comment list out.

One compiled regular expression finds every token with the white space
before it (`re.findall`, in C); stripping that white space gives the token,
the running sum of the lengths gives where each token ends and so where it
starts (numpy, in C), and a token's kind is read from its text by one
dictionary look-up. Only comments,
strings and bad characters, found by their first character, take a second,
Python-level pass. Scanning token by token with match objects was measured at
half this speed; tokens are kept in three parallel sequences
(kind, text, start offset) rather than as objects, since the parser indexes
them and a million token objects would cost more than the scanning itself.
The offsets are an array of machine ints, not int objects: a million ints
living as long as the parse, freed together after it, would leave the memory
they took strewn with the parse's survivors, held by the process yet too
fragmented to give back.

A token's kind is its own text for keywords and punctuation (`def`, `(`,
`<=`), else one of NAME, NUMBER, STRING; the list ends with an EOF token.

A plain statement right after a `;` — calls whose arguments are numbers,
`cube(0.8) translate(-50, 0, 3);`, most of a big script — is one STATEMENT
token, its whole text (the parser reads it without its tokens, which
would be most of a big script's tokens and their memory). Any other
statement, and one after a comment, is scanned token by token.
"""

from __future__ import annotations

import re
from array import array
from dataclasses import dataclass
from itertools import compress

import numpy as np

from ..errors import MAX_ERRORS, CharliSyntaxError, ErrorList, Source
from ..scene.expr import quote  # noqa: F401  (the inverse of unquote)

KEYWORDS = frozenset(
    "def end var control include limit if else for to cast prototype at sec frame time eq neq leq geq".split()
)

NAME, NUMBER, STRING, EOF, STATEMENT = "NAME", "NUMBER", "STRING", "EOF", "STATEMENT"

_WS = r"[ \t\r\n\f]*+"
_NUMBER = r"(?:[0-9]++(?:\.[0-9]*+)?+|\.[0-9]++)(?:[eE][+-]?+[0-9]++)?+"
_CALLEE = r"(?!(?:" + "|".join(sorted(KEYWORDS)) + r")(?![A-Za-z0-9_]))[A-Za-z_][A-Za-z0-9_]*+"
_ARG = rf"(?:-{_WS})?{_NUMBER}"
_CALL = rf"{_CALLEE}(?:{_WS}\({_WS}(?:{_ARG}{_WS}(?:,{_WS}{_ARG}{_WS})*+)?\))?+"
# a plain statement: calls with numbers for arguments and nothing else, right after a `;`
_PLAIN = rf"(?<=;){_WS}{_CALL}(?:{_WS}{_CALL})*+{_WS};"
# a token with the white space before it; the alternatives in order of preference (possessive
# quantifiers: nothing a token matched is given back)
_TOKEN = re.compile(
    _PLAIN + r"""|[ \t\r\n\f]*+(?:
      [A-Za-z_][A-Za-z0-9_]*+
    | (?:[0-9]++(?:\.[0-9]*+)?+|\.[0-9]++)(?:[eE][+-]?+[0-9]++)?+
    | [(),;{}]
    | //[^\n]*+|/\*(?:[^*]|\*(?!/))*+\*/
    | /\*
    | <=|>=|==|!=|[-+*/%^<>=!&|.\[\]]
    | "(?:[^"\\\n]|\\.)*+"
    | "[^\n]*+|[^ \t\r\n\f]
    )""",
    re.VERBOSE | re.DOTALL,
)
_TOKEN_ALONE = re.compile(_TOKEN.pattern[len(_PLAIN) + 1:], re.VERBOSE | re.DOTALL)  # (no plain statements)
_WHITE = " \t\r\n\f"
_LETTERS = frozenset("abcdefghijklmnopqrstuvwxyzABCDEFGHIJKLMNOPQRSTUVWXYZ_")
_STRING = re.compile(r'"(?:[^"\\\n]|\\.)*"', re.DOTALL)

# `<=`, `>=`, `==` and `!=` are accepted as spellings of `leq`, `geq`, `eq` and `neq`.
_OP_ALIAS = {"<=": "leq", ">=": "geq", "==": "eq", "!=": "neq"}
_AHEAD = 1 << 16  # texts longer than this are scanned as far as the cap's worth of bad characters first
_BAD_START = re.compile(r'[^A-Za-z0-9_ \t\r\n\f(),;{}/<>=!&|.\[\]\-+*%^"]')  # no token begins with these
_OTHER = "OTHER"  # a comment, a string, or a bad character: told apart in a second pass
_KIND = {k: k for k in KEYWORDS}
_KIND.update({op: op for op in "- + * / % ^ ( ) { } < > , ; = ! & | . [ ]".split()})
_KIND.update(_OP_ALIAS)
_KIND["/*"] = _OTHER
# the kind of any other token, by its first character
_FIRST = dict.fromkeys("0123456789.", NUMBER)
_FIRST.update(dict.fromkeys("abcdefghijklmnopqrstuvwxyzABCDEFGHIJKLMNOPQRSTUVWXYZ_", NAME))
_FEW = 64  # up to this many tokens are taken out one by one; more, by rebuilding the lists


@dataclass(frozen=True, slots=True)
class Comment:
    """A comment as written (`// ...` or `/* ... */`) and where it stands."""

    text: str
    start: int
    end: int


@dataclass(slots=True)
class Tokens:
    """The scanned source: parallel lists of token kinds, texts and start offsets."""

    source: Source
    kinds: list[str]
    texts: list[str]
    starts: array
    comments: list[Comment]


def tokenize(source: Source, errors: list | None = None, start: int = 0, end: int | None = None,
             plain: bool = True) -> Tokens:
    """Scan `source` (or its text from `start` to `end`, offsets counted in the whole text); bad
    characters are reported into `errors` (or raised) and skipped. `plain`: a plain statement after a
    `;` is one STATEMENT token (see the module's docstring).

    `errors` should be an `ErrorList`, which stops the scan at its cap: a line of junk costs the
    cap's worth of diagnostics, not one a character (the text up to just past the cap's worth of
    bad characters is scanned first; only when that does not reach the cap is the rest scanned).
    """
    text = source.text
    end = len(text) if end is None else end
    if isinstance(errors, ErrorList) and end - start > _AHEAD:
        cut = _past_bad(text, start, end)
        if cut is not None:
            before = len(errors)
            _scan(source, errors, start, cut, plain)   # raises CharliErrors at the cap
            del errors[before:]                          # (fewer: some were in comments or strings)
    return _scan(source, errors, start, end, plain)


def _past_bad(text: str, start: int, end: int) -> int | None:
    """Just past the first MAX_ERRORS + 1 characters that no token begins with, or None when there
    are not that many."""
    found = None
    for k, m in enumerate(_BAD_START.finditer(text, start, end)):
        if k == MAX_ERRORS:
            found = m.end()
            break
    return found


def _scan(source: Source, errors, start: int, end: int, plain: bool) -> Tokens:
    text = source.text
    matches = (_TOKEN if plain else _TOKEN_ALONE).findall(text, start, end)  # tokens with white space before
    texts = list(map(str.lstrip, matches))  # (a token that is not stripped is the same object)
    if "" in texts:  # a bad character that str.lstrip takes for white space (\v, \x1c, ...)
        texts = [m.lstrip(_WHITE) for m in matches]
    base = source.base  # an included file's offsets start at its base (`charli.errors.FILE_SHIFT`)
    ends = np.cumsum(np.fromiter(map(len, matches), np.int64, len(matches))) + (start + base)
    del matches
    starts = array("q")
    starts.frombytes((ends - np.fromiter(map(len, texts), np.int64, len(texts))).tobytes())
    del ends
    kind, first = _KIND.get, _FIRST.get
    letters = _LETTERS
    kinds = [kind(t) or (STATEMENT if t[-1] == ";" and t[0] in letters else first(t[0], _OTHER))
             for t in texts]
    comments: list[Comment] = []
    others = []
    find = kinds.index
    try:
        i = find(_OTHER)
        while True:
            others.append(i)
            i = find(_OTHER, i + 1)
    except ValueError:
        pass
    if others:
        drop = _other(source, others, kinds, texts, starts, comments, errors)
        if len(drop) <= _FEW:
            for i in reversed(drop):
                del kinds[i], texts[i], starts[i]
        elif drop:
            keep = np.ones(len(kinds), dtype=bool)
            keep[drop] = False
            kinds, texts = list(compress(kinds, keep.tolist())), list(compress(texts, keep.tolist()))
            kept = np.frombuffer(starts, dtype=np.int64)[keep]
            starts = array("q")
            starts.frombytes(kept.tobytes())
    kinds.append(EOF)
    texts.append("")
    starts.append(end + base)
    return Tokens(source, kinds, texts, starts, comments)


def _other(source: Source, others: list[int], kinds: list, texts: list, starts: array, comments: list,
           errors) -> list[int]:
    """Comments set aside, strings told from unterminated ones, bad characters reported: the indices of
    the tokens the parser does not see."""
    drop = []
    for i in others:
        t = texts[i]
        start = starts[i]
        c = t[0]
        if c == '"' and _STRING.fullmatch(t):
            kinds[i] = STRING
            continue
        drop.append(i)
        if c == "/" and t != "/*":
            comments.append(Comment(t, start, start + len(t)))
            continue
        if c == "/":
            err = CharliSyntaxError("unterminated comment: `/*` has no closing `*/`", source, start, start + 2)
        elif c == '"':
            err = CharliSyntaxError("unterminated string: a string must end with `\"` on its line",
                                    source, start, start + 1)
        else:
            err = CharliSyntaxError(f"unexpected character {t!r}", source, start, start + 1)
        if errors is None:
            raise err
        errors.append(err)
        if t == "/*":  # the rest of the file would be the comment
            drop.extend(range(i + 1, len(kinds)))
            break
    return drop


def unquote(token: str) -> str:
    """The value of a string token: quotes removed, `\\"` and `\\\\` resolved."""
    body = token[1:-1]
    if "\\" not in body:
        return body
    return re.sub(r"\\(.)", r"\1", body)
