"""The description's walks (charli.scene.description): every item of a body in text order, and
every expression written in a node or a description with the thing it is written in."""

from hypothesis import HealthCheck, given, settings

import charli
from charli.scene import description as D
from charli.scene import expr as E
from charli.scene.expr import walk_expr
from strategies import scripts

SCRIPT = """var speed = 2;
control s = particles("", 10, 10, 1);
def m(n)
    prototype cube(1) scale(1, n, 1);
    cube(n) translatex(1);
    if n > 1
        for i = 1 to n
            sphere(i / 10) translatey(i);
        end;
    else
        cone(1, 2);
    end;
    limit 2;
end;
m(speed);
"""


def kinds(items) -> list[str]:
    return [type(it).__name__ if type(it) in (D.If, D.For, D.Prototype) else it.name for it in items]


def test_walk_items_visits_each_body_in_text_order_each_item_before_those_inside_it():
    m = charli.loads(SCRIPT).description.root.definition("m")
    assert kinds(m.walk_items()) == ["Prototype", "cube", "cube", "If", "For", "sphere", "cone"]
    assert [it.start for it in m.walk_items()] == sorted(it.start for it in m.walk_items())


def test_walk_items_takes_a_body_nested_deeper_than_the_python_stack():
    inner: list = [D.Assign("x", None, E.Number(1.0))]
    for _ in range(20_000):
        inner = [D.If(E.Number(1.0), inner)]
    walked = list(D.walk_items(inner))
    assert len(walked) == 20_001 and type(walked[-1]) is D.Assign


def test_exprs_names_where_each_expression_is_written():
    d = charli.loads(SCRIPT).description
    found = [(n.name, type(where).__name__, E.write_expr(e)) for n, where, e in d.exprs()]
    assert found == [
        (None, "Variable", "2"),
        (None, "Control", '""'), (None, "Control", "10"), (None, "Control", "10"), (None, "Control", "1"),
        (None, "Instance", "speed"),
        ("m", "Node", "2"),
        ("m", "PrimitiveItem", "1"), ("m", "PrimitiveItem", "1"), ("m", "PrimitiveItem", "n"),
        ("m", "PrimitiveItem", "1"),
        ("m", "PrimitiveItem", "n"), ("m", "PrimitiveItem", "1"),
        ("m", "If", "n > 1"),
        ("m", "For", "1"), ("m", "For", "n"),
        ("m", "PrimitiveItem", "i / 10"), ("m", "PrimitiveItem", "i"),
        ("m", "PrimitiveItem", "1"), ("m", "PrimitiveItem", "2"),
    ]


def _by_hand(items, out):
    """The recursion into `if` and `for` bodies that the walks replace."""
    for it in items:
        out.append(it)
        if type(it) is D.If:
            _by_hand(it.then, out)
            _by_hand(it.orelse or (), out)
        elif type(it) is D.For:
            _by_hand(it.body, out)
        elif type(it) is D.Prototype:
            out.append(it.item)
    return out


@settings(max_examples=60, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(scripts())
def test_the_walks_visit_what_a_recursion_into_every_body_visits(text):
    d = charli.loads(text).description
    for node in d.nodes():
        walked = list(node.walk_items())
        assert [id(it) for it in walked] == [id(it) for it in _by_hand(node.items, [])]
        starts = [it.start for it in walked if it.start >= 0]
        assert starts == sorted(starts)
    everything = [e for _, _, e in d.exprs()]
    ids = {id(x) for e in everything for x in walk_expr(e)}
    for node in d.nodes():   # every item's expressions are among them, a prototype's included
        for it in node.walk_items():
            for e in D.item_exprs(it):
                assert all(id(x) in ids for x in walk_expr(e))
