"""Property: whatever the input, the front end raises nothing but CharliError (a hang is caught by
the fuzzer's slice, tests/fuzz: each case in a child process with a CPU limit)."""

from hypothesis import given, strategies as st

from charli.errors import CharliError
from charli.kernel.registry import Registry
from charli.lang.load import read_description

from strategies import scripts

REGISTRY = Registry.default()
ALPHABET = st.sampled_from(list("abcdefxyz_019.<>(){},;=+-*/%^!&|\"\\ \n\t") +
                           ["def ", "end", "var ", "limit ", "if ", "else ", "for ", " to ", "cast ",
                            "prototype ", " at ", " sec", "frame ", "time", "//", "/*", "*/", "cube",
                            "H", "rotatey", "sin", "linear", "ease"])


def front_end(text: str) -> None:
    try:
        read_description(text, "fuzz.charli", REGISTRY)
    except CharliError as err:
        err.format()  # formatting a diagnostic must not fail either


@given(st.lists(ALPHABET, max_size=200).map("".join))
def test_random_token_soup_raises_only_charli_errors(text):
    front_end(text)


@given(st.text(max_size=300))
def test_random_text_raises_only_charli_errors(text):
    front_end(text)


@given(scripts(), st.data())
def test_mutated_scripts_raise_only_charli_errors(text, data):
    for _ in range(data.draw(st.integers(1, 4))):
        i = data.draw(st.integers(0, len(text)))
        j = data.draw(st.integers(i, min(len(text), i + 8)))
        text = text[:i] + data.draw(st.lists(ALPHABET, max_size=3).map("".join)) + text[j:]
    front_end(text)


def test_deep_nesting_is_an_error_not_a_crash():
    for text in ["x = " + "(" * 5000 + "1" + ")" * 5000 + ";",
                 "x = " + "-" * 5000 + "1;",
                 "if 1 " * 3000 + "cube(1);" + " end;" * 3000,
                 "def a " * 3000 + "cube(1);" + " end;" * 3000,
                 "translatex(" + "{ " * 2000 + "1 at 0 sec linear 2 at 1 sec }" * 1 + ");"]:
        front_end(text)
