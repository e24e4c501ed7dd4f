"""What a script of a million numbers needs of the front end, checked on small ones: numbers
written alike share one value, a number keeps its span without an end of its own, and the scan
keeps no int object a token."""

import copy
import pickle

import pytest

import charli
from charli.errors import Source
from charli.lang.lexer import tokenize
from charli.lang.load import read_description
from charli.lang.writer import write
from charli.scene import expr as E

REGISTRY = charli.Registry.default()

FIELD = "def field\n" + "".join(f"    cube(0.8) translate({i % 3 - 1}, -0.5, -{i % 2});\n" for i in range(12)) \
        + "end;\nfield;\n"


def numbers(description):
    items = description.root.definitions[0].items
    return [(item.args[0], *item.modifiers[0].args) for item in items]


def test_numbers_written_alike_share_one_value():
    rows = numbers(read_description(FIELD, "<string>", REGISTRY))
    assert len({id(row[0].value) for row in rows}) == 1          # every 0.8
    assert len({id(row[2].value) for row in rows}) == 1          # every -0.5, negated once
    assert len({id(row[1].value) for row in rows}) == 3          # -1, 0 and 1
    assert len({id(row[0]) for row in rows}) == 12               # the nodes are each their own (spans)
    assert [row[0].start for row in rows[:2]] == [FIELD.index("0.8"), FIELD.index("0.8", 20)]


def test_a_shared_value_keeps_its_sign_and_an_edit_changes_one_statement():
    d = read_description("cube(0) translate(-0, 0, -0);\ncube(0);\n", "<string>", REGISTRY)
    first, second = d.root.items
    x, y, z = first.modifiers[0].args
    assert str(x.value) == "-0.0" and str(y.value) == "0.0" and str(z.value) == "-0.0"
    assert str(first.args[0].value) == str(second.args[0].value) == "0.0"
    k = charli.loads(FIELD)
    field = k.node("field")
    k.set_argument(field.items[4], 0, 2.5)
    assert [item.args[0].value for item in field.items] == [0.8] * 4 + [2.5] + [0.8] * 7
    assert [r.params[0] for r in k.goto_frame(0) if r.name == "cube"] == [0.8] * 4 + [2.5] + [0.8] * 7


def test_a_number_keeps_its_span_as_a_start_and_a_length():
    n = E.Number(2.5, 1000, 1003)
    assert (n.start, n.end) == (1000, 1003) and n == E.Number(2.5) and n != E.Number(2.0)
    assert n._length is (1003 - 1000)                             # a shared small int, not an end of its own
    n.end = 1010
    assert (n.start, n.end) == (1000, 1010)
    for back in (copy.deepcopy(n), pickle.loads(pickle.dumps(n))):
        assert (back.value, back.start, back.end) == (2.5, 1000, 1010)
    with pytest.raises(TypeError):
        hash(n)                                                   # as the other expression nodes
    d = read_description("cube(12.25) translatex(-3);\n", "<string>", REGISTRY)
    size, x = d.root.items[0].args[0], d.root.items[0].modifiers[0].args[0]
    assert (size.start, size.end, x.start, x.end) == (5, 10, 23, 25)
    assert write(d) == "cube(12.25) translatex(-3);\n"


def test_the_scan_keeps_its_offsets_as_machine_ints():
    tokens = tokenize(Source.of(FIELD))
    assert not isinstance(tokens.starts, list) and tokens.starts.itemsize == 8
    assert list(tokens.starts[:4]) == [0, 4, 14, 18]   # def, field, cube, (


def test_a_too_large_number_is_reported_each_time():
    with pytest.raises(charli.CharliErrors) as info:
        read_description("cube(1e999);\ncube(1e999);\n", "<string>", REGISTRY)
    assert [e.line for e in info.value.errors] == [1, 2]


def test_arguments_that_resolve_to_themselves_keep_the_trees_list_and_others_make_their_own():
    from charli.lang.parser import parse
    from charli.lang.resolve import resolve

    source = Source.of("var x = 1;\ncube(0.5) translate(1, 2, 3);\ncube(x) translate(x, 2, 3);\n")
    tree = parse(source)
    d = resolve(tree, source, charli.Registry.default(), [])
    (literal, named), (s1, s2) = d.root.items, tree.body.stmts
    assert literal.args is s1.head.args and literal.modifiers[0].args is s1.modifiers[0].args
    assert named.args is not s2.head.args and type(s2.head.args[0]) is E.Name   # the tree left as it was
    assert [type(a).__name__ for a in named.modifiers[0].args] == ["VarRef", "Number", "Number"]
    assert named.modifiers[0].args[1] is s2.modifiers[0].args[1]


def test_resolving_may_consume_the_tree_one_statement_at_a_time():
    from charli.lang.parser import parse
    from charli.lang.resolve import resolve

    text = "def f\n    cube(1);\n    if (1) sphere(1); end;\nend;\nf translatex(2);\n"
    kept, consumed = parse(Source.of(text)), parse(Source.of(text))
    registry = charli.Registry.default()
    a = resolve(kept, Source.of(text), registry, [])
    b = resolve(consumed, Source.of(text), registry, [], consume=True)
    assert a == b == read_description(text, "<string>", REGISTRY)
    assert all(st is not None for st in kept.body.stmts + kept.body.defs[0].body.stmts)
    assert consumed.body.stmts == [None] and consumed.body.defs[0].body.stmts == [None, None]
