"""The editing cursor: moving through the description as a tree, and every edit made there showing in the next
realisation (through the incremental update) and in to_script()."""

from pathlib import Path

import pytest

import charli
from charli.errors import CharliError
from charli.scene import description as D

from helpers import snapshot

BODY = (Path(__file__).resolve().parents[2] / "examples" / "thesis" / "body.charli").read_text()
SCENE = """var n = 2;
def post(h)
    cube(1) scale(0.2, h, 0.2);
end;
post(1);
if (n > 1)
    sphere(0.5) translatey(2);
end;
for i = 1 to n
    post(i) translatex(i);
end;
"""


def agrees(k, time: float | None = None) -> None:
    """The kernel's realisation (updated incrementally) equals a fresh load of its script."""
    k.goto_time(k.time if time is None else time)
    fresh = charli.loads(k.to_script())
    fresh.goto_time(k.time)
    assert snapshot(k) == snapshot(fresh)


def prims(k):
    return [(r.name, r.params) for r in k.realisation if r.kind == "primitive"]


def test_moving_through_the_body():
    k = charli.loads(BODY)
    c = k.cursor()
    assert c.node is k.node() and c.item is None
    with pytest.raises(CharliError):
        c.parent()
    c.first_child()
    assert (c.node, c.item) == (k.node("body"), None)
    c.first_child().first_child()
    assert c.path == "body/upper_body/torso"
    assert [c.next().path for _ in range(2)] == ["body/upper_body/head", "body/upper_body/arm"]
    c.next()  # past the last definition: the first statement of upper_body's body
    assert c.node is k.node("body/upper_body") and c.item is k.node("body/upper_body").items[0]
    c.previous()
    assert c.path == "body/upper_body/arm" and c.item is None
    c.first_child().next()  # arm: lower_arm, then arm's own statements
    assert c.item is k.node("body/upper_body/arm").items[0]
    with pytest.raises(CharliError):
        c.first_child()  # a primitive statement has no children
    c.next()
    with pytest.raises(CharliError):
        c.next()
    assert c.item is k.node("body/upper_body/arm").items[1]  # a refused move leaves the cursor where it was
    c.parent()
    assert c.path == "body/upper_body/arm" and c.item is None
    c.parent().parent().parent()
    assert c.node is k.node() and [p for p in c.children()] == [(k.node("body"), None), (k.node(), k.node().items[0])]
    c.goto("body/lower_body/leg")
    assert c.path == "body/lower_body/leg"
    c.goto(k.node("body/lower_body").items[1])
    assert c.node is k.node("body/lower_body")
    with pytest.raises(CharliError):
        c.goto(42)


def test_moving_into_if_and_for_bodies():
    k = charli.loads(SCENE)
    if_item, for_item = k.node().items[1], k.node().items[2]
    c = k.cursor(item=if_item)
    assert [it for _, it in c.children()] == if_item.then
    c.first_child()
    assert c.item is if_item.then[0]
    with pytest.raises(CharliError):
        c.next()
    c.parent()
    assert c.item is if_item
    c.next().first_child()
    assert c.item is for_item.body[0]
    c.parent().parent()
    assert c.item is None and c.node is k.node()


def test_inserting_statements_where_the_cursor_is():
    k = charli.loads(SCENE)
    k.goto_frame(0)
    c = k.cursor()
    first = c.insert("torus(1, 0.1)")  # no current item: at the head of the body
    assert c.item is first and k.node().items[0] is first
    after = c.insert("cone(1, 2) colour(1, 0, 0)")
    assert k.node().items[1] is after
    agrees(k)
    assert prims(k)[:2] == [("torus", (1.0, 0.1)), ("cone", (1.0, 2.0))]
    c.goto(k.node().items[3])  # the `if`
    c.insert("cylinder(0.1, 3)", inside=True)
    c.parent()
    c.insert("cube(0.1)", inside=True, branch="else")  # makes the else branch
    assert "else\n    cube(0.1);\nend;" in k.to_script()
    c.goto(k.node().items[4]).first_child()  # inside the `for`
    c.insert("sphere(i / 10)")
    agrees(k)
    assert [p for p in prims(k) if p[0] == "sphere"][1:] == [("sphere", (0.1,)), ("sphere", (0.2,))]
    assert "    post(i) translatex(i);\n    sphere(i / 10);\n" in k.to_script()
    for bad in ["cube(", "nosuch(1)", "prototype cube(1)"]:
        with pytest.raises(CharliError):
            c.insert(bad)
    c.goto("post").insert("prototype cube(1)")
    with pytest.raises(CharliError):
        c.insert("prototype sphere(1)")  # one prototype a definition
    agrees(k)


def test_removing_statements_moves_the_cursor():
    k = charli.loads(SCENE)
    k.goto_frame(0)
    top = k.node().items
    c = k.cursor(item=top[0])
    c.remove()
    assert c.item is top[0] and type(c.item) is D.If  # the next sibling
    c.first_child().remove()  # the only statement of the `if`: up to the `if`
    assert type(c.item) is D.If and c.item.then == []
    c.goto(top[-1])
    c.remove()
    assert c.item is top[-1]  # the last statement: the previous one
    agrees(k)
    assert prims(k) == []
    assert k.to_script().endswith("if (n > 1)\nend;\n")


def test_definitions_inserted_and_removed():
    k = charli.loads(SCENE)
    k.goto_frame(0)
    c = k.cursor()
    leg = c.insert_definition("def leg(h)\n    cube(0.3) scale(1, h, 1);\n    limit 1;\nend")
    assert c.node is leg and leg.parent is k.node() and k.node().definitions[-1] is leg
    c.insert("sphere(h)")  # into the new definition's body
    c.goto("").insert("leg(4) translatex(-3)")
    agrees(k)
    assert k.stats["programs_compiled"] == 1  # a new set of models: compiled afresh
    assert ("sphere", (4.0,)) in prims(k)
    assert "def leg(h)\n    sphere(h);\n    cube(0.3) scale(1, h, 1);\n    limit 1;\nend;" in k.to_script()
    with pytest.raises(CharliError, match="still used"):
        k.cursor("leg").remove()
    with pytest.raises(CharliError):
        c.insert_definition("def post end")  # the name is taken
    with pytest.raises(CharliError):
        c.insert_definition("def sphere cube(1); end")  # sphere is used in this body: it would change meaning
    k.remove_item(k.node().items[0])
    c = k.cursor("leg")
    c.remove()
    assert c.node is k.node() and "leg" not in k.to_script()
    agrees(k)


def test_variables_inserted_set_and_removed_through_the_incremental_update():
    k = charli.loads(SCENE)
    k.goto_frame(0)
    c = k.cursor("post")
    w = c.insert_variable("w", "h / 4")
    c.first_child().set_argument(0, "w * 2", modifier=0)
    agrees(k)
    assert k.stats["programs_compiled"] == 0  # compiled incrementally
    assert [r.params for r in k.realisation if r.name == "scale"][0] == (0.5, 1.0, 0.2)
    assert "def post(h)\n    var w = h / 4;\n" in k.to_script()
    c.set_variable("w", 0.1)
    agrees(k)
    assert [r.params for r in k.realisation if r.name == "scale"][0] == (0.2, 1.0, 0.2)
    with pytest.raises(CharliError, match="still used"):
        c.remove_variable("w")
    c.set_argument(0, 0.2, modifier=0)
    c.remove_variable("w")
    assert w not in k.node("post").variables
    with pytest.raises(CharliError):
        c.insert_variable("h")  # a parameter's name
    with pytest.raises(CharliError):
        c.insert_variable("2x")
    root = k.cursor()
    root.insert_variable("m", "n + 1")
    with pytest.raises(CharliError):
        k.insert_variable("", "early", "m", index=0)  # its initialiser would read a later variable
    with pytest.raises(CharliError):
        root.set_variable("n", "m")
    agrees(k)


def test_parameter_lists():
    k = charli.loads("def m(a) cube(a); end;\npolygon(<0, 0, 0>, <1, 0, 0>, <0, 1, 0>);\ncube(2) translate(1, 2, 3);\n"
                     "m(1);\n")
    poly, cube, ref = k.node().items
    c = k.cursor(item=poly)
    c.insert_argument(-1, (-1, 1, 0))
    c.insert_argument(1, "<0.5, -0.5, 0>")
    agrees(k)
    assert len(k.realisation.prims[0].params) == 5 and k.realisation.prims[0].name == "polygon"
    c.remove_argument(0)
    assert "\npolygon(<0.5, -0.5, 0>, <1, 0, 0>, <0, 1, 0>, <-1, 1, 0>);\n" in k.to_script()
    c.goto(cube).set_argument(1, "time * 2", modifier=0)
    c.remove_argument(0)  # cube's size has a default
    assert "cube() translate(1, time * 2, 3);" in k.to_script()
    agrees(k, time=0.5)
    assert k.realisation.prims[1].params == (1.0,)
    for bad in [lambda: c.remove_argument(0, modifier=0), lambda: c.insert_argument(0, 3, modifier=0),
                lambda: c.insert_argument(3, 1), lambda: c.set_argument(0, "<1, 2, 3>", modifier=0),
                lambda: c.goto(ref).insert_argument(0, 2), lambda: c.goto(ref).remove_argument(0)]:
        with pytest.raises(CharliError):
            bad()
    c.goto(ref).set_argument(0, 3)
    agrees(k)
    assert k.realisation.prims[-1].params == (3.0,)


def test_modifiers_including_operations_after_a_cast():
    k = charli.loads("grid(4, 4, 4) cast to mesh select(<0, 0, 0>) range(2) pull(1);\ncube(1) translatex(1);\n")
    k.goto_frame(0)
    hill, cube = k.node().items
    c = k.cursor(item=cube)
    c.insert_modifier(0, "scale(2, 1, 1) colour(1, 0, 0)")
    c.remove_modifier(2)
    assert "cube(1) scale(2, 1, 1) colour(1, 0, 0);" in k.to_script()
    c.goto(hill).set_argument(0, 2.5, modifier=2)  # pull, after the cast
    c.insert_modifier(-1, "smooth(1)")
    c.insert_modifier(0, "rotatey(45)")  # before the cast
    assert k.to_script().startswith("grid(4, 4, 4) rotatey(45) cast to mesh select(<0, 0, 0>) range(2) pull(2.5) "
                                    "smooth(1);")
    agrees(k)
    with pytest.raises(CharliError):
        c.insert_modifier(0, "pull(1)")  # an operation on a mesh, before the cast to mesh
    with pytest.raises(CharliError):
        c.goto(cube).insert_modifier(0, "pull(1)")
    with pytest.raises(CharliError):
        c.insert_modifier(0, "sphere(1)")


def test_expressions_and_limits():
    k = charli.loads("var s = 1;\ndef h\n    line(<-0.5, 0, 0>, <0.5, 0, 0>);\n    h translatex(-0.5) scalexyz(0.7);\n"
                     "    h translatex(0.5) scalexyz(0.7);\n    limit 2;\nend;\nh;\ns = 2;\n"
                     "if (s > 1)\n    cube(s);\nend;\nfor i = 1 to 2\n    sphere(i);\nend;\n")
    k.goto_frame(0)
    assert k.realisation.count("primitive", "line") == 3
    c = k.cursor("h")
    c.set_expression(4)  # the node's limit
    agrees(k)
    assert k.realisation.count("primitive", "line") == 15
    c.set_expression("{ 1 at 0 sec step 3 at 1 sec }")
    agrees(k, time=1)
    assert k.realisation.count("primitive", "line") == 7
    _, assign, if_item, for_item = k.node().items
    c.goto(assign).set_expression("s + 5")
    c.goto(if_item).set_expression("s > 10")
    c.goto(for_item).set_expression(0, field="first")
    c.set_expression("s - 3", field="last")
    agrees(k)
    assert [p for p in prims(k) if p[0] != "line"] == [("sphere", (0.0,)), ("sphere", (1.0,)), ("sphere", (2.0,)),
                                                       ("sphere", (3.0,))]
    assert "for i = 0 to s - 3\n" in k.to_script() and "if (s > 10)\n" in k.to_script()
    for bad in [lambda: c.set_expression(1), lambda: c.set_expression(1, field="step"),
                lambda: c.goto("h").set_expression("s"), lambda: c.goto(assign).set_expression(None),
                lambda: c.goto("").set_expression(3)]:
        with pytest.raises(CharliError):
            bad()
    c.goto("h").set_expression(None)
    agrees(k)
    assert k.realisation.count("primitive", "line") == 1 and "limit" not in k.to_script()


def test_replacing_a_number_by_an_interpolation_and_by_a_valuator():
    k = charli.loads("cube(1) rotatey(30) translate(0, 1, 0);\n")
    c = k.cursor(item=k.node().items[0])
    c.replace_number(0, "{ 0 at 0 sec ease 90 at 2 sec }", modifier=0)
    c.replace_number(1, "{ 1 at 0 sec linear 3 at 2 sec }", modifier=1)
    assert k.to_script() == ("cube(1) rotatey({ 0 at 0 sec ease 90 at 2 sec }) "
                             "translate(0, { 1 at 0 sec linear 3 at 2 sec }, 0);\n")
    agrees(k, time=1)
    assert [r.params for r in k.realisation if r.kind == "transform"] == [(0.0, 2.0, 0.0), (45.0,)]
    v = c.valuator(0, modifier=0, cue=1)
    v.value = 180
    k.refresh()
    assert [r.params for r in k.realisation if r.name == "rotatey"] == [(90.0,)]
    v.release()
    assert "rotatey({ 0 at 0 sec ease 180 at 2 sec })" in k.to_script()
    with pytest.raises(CharliError):
        c.replace_number(0, "{ 0 at 0 sec linear 1 at 1 sec }", modifier=0)  # an interpolation, not a number
    with pytest.raises(CharliError):
        c.replace_number(0, "<1, 2, 3>", modifier=0, cue=0)


def test_the_cursor_survives_undo():
    k = charli.loads(SCENE)
    c = k.cursor()
    new = c.insert("torus(1, 0.2)")
    assert c.item is new
    k.undo()
    assert c.item is None and c.node is k.node()
    k.redo()
    c.goto(new)
    d = c.insert_definition("def extra cube(1); end")
    k.undo()
    assert c.node is k.node() and c.item is None
    assert d not in k.node().definitions


def test_the_statements_instances_are_found_for_highlighting():
    k = charli.loads(BODY)
    arm_ref = k.node("body/upper_body").items[2]
    found = k.instances_of(arm_ref)
    paths = k.realisation.instance_paths()
    assert len(found) == 3 and {paths[i] for i in found} == {"body/upper_body/arm", "body/upper_body/arm/lower_arm"}
    hand = k.node("body/upper_body/arm/lower_arm").items[1]
    assert [paths[i] for i in k.instances_of(hand)] == ["body/upper_body/arm/lower_arm",
                                                       "body/upper_body/arm#2/lower_arm"]
    c = k.cursor()
    c.select(k.pick((-0.65, 0.75, 5), (0, 0, -1))[0])
    assert c.item is hand and c.node is k.node("body/upper_body/arm/lower_arm")


def test_junk_given_to_the_editing_api_raises_only_charli_errors():
    from hypothesis import given, settings, strategies as st

    k = charli.loads(SCENE)
    post = k.node("post")
    junk = st.sampled_from([None, 0, -1, 7, 1.5, True, "", "x", "cube(", "{", (1, 2), [], {}, object(),
                            post, post.items[0], k.node().items[1], k.node().variables[0],
                            D.Node("stray"), float("nan")])
    calls = [k.set_argument, k.insert_argument, k.remove_argument, k.replace_number, k.set_expression,
             k.insert_item, k.remove_item, k.insert_modifier, k.remove_modifier, k.append_operation,
             k.insert_definition, k.remove_definition, k.insert_variable, k.remove_variable, k.valuator,
             k.variable, k.node, k.cursor, k.instances_of, lambda *a: k.pick(*a[:2]),
             lambda *a: k.cursor().goto(*a[:2]), lambda *a: k.cursor().select(*a[:1])]

    @settings(max_examples=300, deadline=None)
    @given(st.sampled_from(calls), st.lists(junk, min_size=0, max_size=4))
    def run(call, args):
        try:
            call(*args)
        except CharliError:
            pass
        except TypeError as err:  # only a wrong number of Python arguments may be a TypeError
            assert "argument" in str(err) and ("positional" in str(err) or "missing" in str(err)), err
        for v in k.valuators:
            v.release()
        k.to_script()

    run()


def test_a_new_name_may_not_repeat_a_controllers():
    script = (Path(__file__).resolve().parents[2] / "examples" / "motion" / "glider.charli").read_text()
    k = charli.loads(script)
    for bad in [lambda: k.insert_variable("", "glider"), lambda: k.insert_definition("", "def glider cube(1); end")]:
        with pytest.raises(CharliError, match="already declared"):
            bad()
    k.insert_variable("", "span", 0.2)
    k.set_argument(k.node("plane").items[1], 0, "span", modifier=0)
    k.goto_frame(3)
    assert [r.params[0] for r in k.realisation if r.name == "scale"][0] == 0.2
    assert k.to_script().startswith("var span = 0.2;\n")
