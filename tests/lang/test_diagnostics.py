"""Diagnostics cost what the cap allows, not what the input is: at most 100, each formatted once,
each quoting a window of its line."""

import pickle

import pytest

import charli
from charli.errors import MAX_ERRORS, CharliErrors


def errors_of(text: str) -> CharliErrors:
    with pytest.raises(CharliErrors) as info:
        charli.loads(text)
    return info.value


@pytest.mark.parametrize("text", [
    "@" * 100_000,                          # the lexer's
    "cube(1) ) ;\n" * 1000,                 # the parser's
    "nosuch(1);\n" * 1000,                  # the resolver's
    "@ nosuch(1);\n" * 1000,                # all of them
])
def test_a_file_of_junk_stops_after_the_cap_and_says_so(text):
    err = errors_of(text)
    assert len(err.errors) == MAX_ERRORS == 100
    assert err.stopped
    assert err.format().endswith("\ntoo many errors; stopping")


def test_a_file_with_as_many_errors_as_the_cap_reports_them_all_without_stopping():
    err = errors_of("nosuch(1);\n" * MAX_ERRORS)
    assert len(err.errors) == MAX_ERRORS and not err.stopped
    assert "stopping" not in err.format()


def test_a_long_line_is_quoted_in_a_window_around_the_caret():
    text = "cube(1); " * 10_000 + "@;"
    with pytest.raises(charli.CharliError) as info:
        charli.loads(text)
    lines = info.value.format().splitlines()
    assert lines[0] == f"<string>:1:{len(text) - 1}: error: unexpected character '@'"
    assert len(lines[1]) < 200 and lines[1].strip().startswith("...")
    assert lines[1].index("@") == lines[2].index("^")


def test_a_diagnostic_is_formatted_once_and_again_only_when_its_frame_is_set():
    k = charli.loads("cube(1 / (frame - 2));")
    with pytest.raises(charli.CharliError) as info:
        k.goto_frame(2)
    err = info.value
    text = err.format()
    assert err.format() is text and str(err) is text
    assert "(at frame 2)" in text


def test_an_error_keeps_its_position_when_pickled():
    with pytest.raises(charli.CharliError) as info:
        charli.loads("cube(1);\nnosuch(2);", "a.charli")
    again = pickle.loads(pickle.dumps(info.value))
    assert (again.file, again.line, again.column, again.message) == ("a.charli", 2, 1, info.value.message)
    assert again.format() == info.value.format()


def test_bad_characters_in_comments_and_strings_of_a_long_file_are_not_errors():
    """A long file is first scanned only as far as the cap's worth of characters no token begins
    with; those inside a comment or a string are no errors, and the whole file is then read."""
    text = "/* " + "@" * 150 + " */\n" + "cube(1);\n" * 10_000 + "cube(1) @;\n" * 3
    with pytest.raises(CharliErrors) as err:
        charli.loads(text)
    assert [e.message for e in err.value.errors] == ["unexpected character '@'"] * 3
    assert not err.value.stopped
