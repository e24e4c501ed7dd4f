"""The lexer: every token is the text at its offset, and only white space, comments and reported
bad characters lie between tokens."""

from __future__ import annotations

from hypothesis import example, given, settings
from hypothesis import strategies as st


from charli.errors import CharliError, Source
from charli.lang import syntax as S
from charli.scene import description as D, expr as E
from charli.lang.lexer import EOF, KEYWORDS, NAME, NUMBER, STATEMENT, STRING, tokenize
from charli.lang.parser import Parser

from strategies import scripts

PIECES = st.sampled_from(
    list('az_Z09.eE+-*/%^(){}<>,;=!&|[]"\\ \t\n\r\f@#é\x0b\xa0\u2003')
    + ["def", "end", "at", "frame", "//", "/*", "*/", "<=", ">=", "==", "!=", "1.5e3", ".5", '"x"', '"a\\"b"'])


@settings(max_examples=2000, deadline=None)
@given(st.lists(PIECES, max_size=60).map("".join))
@example(";a;a;")   # a plain statement right after another
def test_tokens_are_the_text_at_their_offsets(text):
    errors: list = []
    tokens = tokenize(Source.of(text), errors)
    kinds, texts, starts = tokens.kinds, tokens.texts, list(tokens.starts)
    assert len(kinds) == len(texts) == len(starts) and kinds[-1] == EOF and starts[-1] == len(text)
    covered = []
    for n, (k, t, s) in enumerate(zip(kinds[:-1], texts[:-1], starts[:-1])):
        assert text[s:s + len(t)] == t and t
        if k == STATEMENT:  # a plain statement, whole, right after a `;` (one ending a statement too)
            assert t[-1] == ";" and n > 0 and texts[n - 1][-1] == ";"
            assert set(text[starts[n - 1] + len(texts[n - 1]):s]) <= set(" \t\r\n\f")  # only white space between
        elif k == NAME:
            assert t not in KEYWORDS and (t[0].isalpha() or t[0] == "_")
        elif k == NUMBER:
            assert t[0].isdigit() or t[0] == "."
        elif k == STRING:
            assert t[0] == t[-1] == '"' and len(t) >= 2
        else:
            assert k in KEYWORDS or k in {"leq", "geq", "eq", "neq"} or k == t
        covered.append((s, s + len(t)))
    for c in tokens.comments:
        assert text[c.start:c.end] == c.text and c.text[:2] in ("//", "/*")
        covered.append((c.start, c.end))
    bad = {e.start for e in errors}
    for e in errors:  # an unterminated string is skipped to the end of its line
        if "unterminated string" in e.message:
            eol = text.find("\n", e.start)
            covered.append((e.start, len(text) if eol < 0 else eol))
    covered.sort()
    pos = 0
    for s, e in covered:
        gap = text[pos:s]
        assert all(ch in " \t\r\n\f" or pos + i in bad for i, ch in enumerate(gap)), (text, gap)
        assert s >= pos
        pos = e
    unclosed = any("unterminated comment" in e.message for e in errors)
    assert unclosed or all(ch in " \t\r\n\f" or pos + i in bad for i, ch in enumerate(text[pos:]))


def test_bad_characters_are_reported_in_order_and_skipped():
    errors: list = []
    tokens = tokenize(Source.of("cube(1) @ # translate(1, 2, 3);\x0b"), errors)
    assert [e.message for e in errors] == ["unexpected character '@'", "unexpected character '#'",
                                           "unexpected character '\\x0b'"]
    assert tokens.kinds[:6] == [NAME, "(", NUMBER, ")", NAME, "("]


def dump(x):
    """A syntax tree as nested tuples, spans and comments included."""
    if isinstance(x, list):
        return [dump(y) for y in x]
    cls = type(x)
    if cls.__module__ not in (S.__name__, E.__name__, D.__name__):  # (D: the comments)
        return x.hex() if isinstance(x, float) else x
    names = [n for c in cls.__mro__ for n in getattr(c, "__slots__", ())]
    return (cls.__name__, *(dump(getattr(x, n)) for n in dict.fromkeys(names) if hasattr(x, n)))


def parsed(text: str, plain: bool):
    source = Source.of(text, "t.charli")
    errors: list = []
    try:
        tree = Parser(tokenize(source, errors, plain=plain), errors).script()
    except CharliError as err:
        return "raised", str(err), [e.format() for e in errors]
    return dump(tree), [e.format() for e in errors]


PLAIN_PIECES = st.sampled_from(
    ["cube", "translate", "H", "if", "end", "def", "x", "for", "else", "var", "limit", "(", ")", "1", "0.5",
     "-", "- ", "1e999", ".5", "3.", ",", ", ", ";", ";\n", " ", "\n", "// c\n", "/* b */", "{", "}", "at",
     "sec", "=", "cast", "to", "mesh", "<", ">", '"s"', "i"])


@settings(max_examples=1500, deadline=None)
@given(st.one_of(st.lists(PLAIN_PIECES, max_size=50).map(lambda ps: "def f\n" + "".join(ps) + "\nend;\nf;\n"),
                 scripts()))
def test_a_plain_statement_parses_as_its_tokens_do(text):
    """Reading a plain statement whole gives the tree, spans, comments and errors its tokens give."""
    assert parsed(text, plain=True) == parsed(text, plain=False)
