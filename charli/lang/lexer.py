"""Lexer: Charli source text in, a token list and a comment list out.

One compiled regular expression reads a token together with the white space
before it, so the scanning loop runs once per token and never per blank.
Tokens are kept in three parallel sequences (kind, text, start offset) rather
than as objects: the parser indexes them, and building a million token objects
would cost more than the scanning itself (see bench/parse.py). The offsets are
an array of machine ints, not int objects: a million ints living as long as
the parse, freed together after it, would leave the memory they took strewn
with the parse's survivors, held by the process yet too fragmented to give
back.

A token's kind is its own text for keywords and punctuation (`def`, `(`,
`<=`), else one of NAME, NUMBER, STRING; the list ends with an EOF token.
"""

from __future__ import annotations

import re
from array import array
from dataclasses import dataclass

from ..errors import CharliSyntaxError, ErrorList, Source

KEYWORDS = frozenset(
    "def end var control limit if else for to cast prototype at sec frame time eq neq leq geq".split()
)

NAME, NUMBER, STRING, EOF = "NAME", "NUMBER", "STRING", "EOF"

_TOKEN = re.compile(
    r"""[ \t\r\n\f]*(?:
      (?P<NUMBER>(?:[0-9]+(?:\.[0-9]*)?|\.[0-9]+)(?:[eE][+-]?[0-9]+)?)
    | (?P<NAME>[A-Za-z_][A-Za-z0-9_]*)
    | (?P<COMMENT>//[^\n]*|/\*(?:[^*]|\*(?!/))*\*/)
    | (?P<UNCLOSED>/\*)
    | (?P<OP><=|>=|==|!=|[-+*/%^(){}<>,;=!&|.\[\]])
    | (?P<STRING>"(?:[^"\\\n]|\\.)*")
    | (?P<END>\Z)
    | (?P<BAD>"[^\n]*|.)
    )""",
    re.VERBOSE | re.DOTALL,
)

# `<=`, `>=`, `==` and `!=` are accepted as spellings of `leq`, `geq`, `eq` and `neq`.
_OP_ALIAS = {"<=": "leq", ">=": "geq", "==": "eq", "!=": "neq"}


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


def tokenize(source: Source, errors: list | None = None) -> Tokens:
    """Scan `source`; bad characters are reported into `errors` (or raised) and skipped.

    `errors` should be an `ErrorList`, which stops the scan at its cap: a line of junk costs the
    cap's worth of diagnostics, not one a character.
    """
    text = source.text
    kinds: list[str] = []
    texts: list[str] = []
    starts: list[int] = []
    comments: list[Comment] = []
    add_kind, add_text, add_start = kinds.append, texts.append, starts.append
    keywords = KEYWORDS
    names: dict[str, str] = {}  # one string object per distinct name, shared by the whole tree
    for m in _TOKEN.finditer(text):
        group = m.lastgroup
        value = m.group(group)
        start = m.start(group)
        if group == "NAME":
            value = names.setdefault(value, value)
            add_kind(value if value in keywords else NAME)
        elif group == "NUMBER" or group == "STRING":
            add_kind(group)
        elif group == "OP":
            add_kind(_OP_ALIAS.get(value, value))
        elif group == "COMMENT":
            comments.append(Comment(value, start, m.end(group)))
            continue
        elif group == "END":
            break
        else:  # BAD or UNCLOSED
            if group == "UNCLOSED":
                err = CharliSyntaxError("unterminated comment: `/*` has no closing `*/`", source, start, start + 2)
            elif value[0] == '"':
                err = CharliSyntaxError("unterminated string: a string must end with `\"` on its line",
                                        source, start, start + 1)
            else:
                err = CharliSyntaxError(f"unexpected character {value!r}", source, start, start + 1)
            if errors is None:
                raise err
            errors.append(err)
            if group == "UNCLOSED":  # the rest of the file would be the comment
                break
            continue
        add_text(value)
        add_start(start)
    kinds.append(EOF)
    texts.append("")
    starts.append(len(text))
    # the offsets as machine ints (the parser makes an int object only for an offset it reads), and
    # their objects freed before the parse begins
    return Tokens(source, kinds, texts, array("q", starts), comments)


def unquote(token: str) -> str:
    """The value of a string token: quotes removed, `\\"` and `\\\\` resolved."""
    body = token[1:-1]
    if "\\" not in body:
        return body
    return re.sub(r"\\(.)", r"\1", body)


def quote(value: str) -> str:
    """A string literal for `value` (the inverse of `unquote`)."""
    return '"' + value.replace("\\", "\\\\").replace('"', '\\"') + '"'
