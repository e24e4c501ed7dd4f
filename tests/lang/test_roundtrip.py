"""Property: the writer and the parser are inverse on scene descriptions.

For every description d: parse(write(d)) == d and write(parse(write(d))) == write(d).
Descriptions are drawn as random valid scripts (tests/strategies.py) and parsed.
"""


from hypothesis import given

from charli.kernel.registry import Registry
from charli.lang.load import read_description
from charli.lang.writer import write

from strategies import scripts

REGISTRY = Registry.default()


@given(scripts())
def test_written_description_parses_back_to_itself(text):
    d = read_description(text, "generated.charli", REGISTRY)
    written = write(d)
    again = read_description(written, "written.charli", REGISTRY)
    assert again == d
    assert write(again) == written


@given(scripts(animated=False))
def test_formatting_is_idempotent_on_static_scripts(text):
    once = write(read_description(text, "a.charli", REGISTRY))
    assert write(read_description(once, "b.charli", REGISTRY)) == once


def test_equality_sees_a_changed_number():
    a = read_description("cube(1) translatex(2);", "<string>", REGISTRY)
    b = read_description("cube(1) translatex(3);", "<string>", REGISTRY)
    assert a != b
    assert a == read_description("cube( 1 )\n   translatex( 2 ) ;", "<string>", REGISTRY)


def test_equality_sees_a_changed_comment():
    a = read_description("// one\ncube(1);", "<string>", REGISTRY)
    b = read_description("// two\ncube(1);", "<string>", REGISTRY)
    assert a != b
