"""The incremental checker gives the diagnostics a full check gives, after any edit."""

from hypothesis import given, settings, strategies as st

import charli
from charli.lsp.checker import IncrementalChecker, check

REG = charli.Registry.default()

BASE = """var a = 1;
control sparks = particles("", 10);
def box(s)
    cube(s) rotatey(a * 3);
end;
box(1) translate(1, 2, 3);
for i = 1 to 3 box(i) translatex(i); end;
if (a = 1) sphere(0.5); else cone(1, 2); end;
a = a + 1;
cube { 0 at 0 sec ease 1 at 1 sec } ;
box(2) colour(1, 0, 0) /* ; a comment */ ;
prototype cube(1);
line(<0, 0, 0>, <1, 1, 1>);
"""

PIECES = ["", ";", "(", ")", "{", "}", "x", "1", " ", "\n", "end", "def q", "var b;", "/*", "*/", '"', "box",
          "cube(1);", "if 1", "for i = 1 to 2", "<1,2,3>", "at 1 sec", ",", "limit", "a = 2;", "sparks.x[1]"]


def full(text):
    return check(text, "t.charli", REG)


@settings(max_examples=300, deadline=None)
@given(st.lists(st.tuples(st.integers(0, 10_000), st.integers(0, 6), st.sampled_from(PIECES)), min_size=1,
                max_size=6))
def test_incremental_diagnostics_equal_a_full_check(edits):
    checker = IncrementalChecker(BASE, "t.charli", REG)
    text = BASE
    for pos, length, new in edits:
        start = pos % (len(text) + 1)
        end = min(len(text), start + length)
        text = text[:start] + new + text[end:]
        got = checker.replace(start, end, new)
        assert checker.text == text
        assert got == full(text)


def test_a_one_character_edit_in_a_statement_is_checked_alone():
    lines = ["def box(s) cube(s); end;"] + [f"box({i}) translatex({i});" for i in range(2000)]
    text = "\n".join(lines) + "\n"
    checker = IncrementalChecker(text, "t.charli", REG)
    at = text.index("box(1000)") + 4
    diagnostics = checker.replace(at, at + 1, "x")      # box(x000): x is unknown
    assert (checker.full_checks, checker.slice_checks) == (1, 1)
    assert [d.message for d in diagnostics] == ["unknown variable `x000`"]
    assert diagnostics[0].start == at
    checker.replace(at, at + 1, "1")
    assert checker.diagnostics == [] and checker.full_checks == 1
    defs = text.index("cube(s)")
    checker.replace(defs, defs + 4, "sphere")           # a definition changed: everything again
    assert checker.full_checks == 2 and checker.diagnostics == []


def test_check_reports_what_charli_check_reports():
    text = "cube(1;\nsphre(2);\nbox;\n"
    try:
        charli.loads(text)
    except charli.CharliError as err:
        errors = getattr(err, "errors", [err])
    assert [(d.message, d.start) for d in full(text)] == [(e.message, e.start) for e in errors]
