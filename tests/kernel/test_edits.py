"""Edits through the kernel: each shows in the next realisation and in to_script(), and
invalidates only what it touches."""

import random

from hypothesis import given, settings, strategies as st

import charli
from charli.errors import CharliError
from charli.scene import description as D

from strategies import scripts
from helpers import snapshot

REGISTRY = charli.Registry.default()
FIELD = "def field\n" + "".join(f"    cube(1) translate({i}, 0, 0);\n" for i in range(30)) + "end;\nfield;\nsphere(1);\n"


def test_set_argument_changes_the_realisation_and_the_script():
    k = charli.loads(FIELD)
    k.goto_frame(0)
    field = k.node("field")
    k.set_argument(field.items[3], 0, 2.5)
    k.goto_frame(0)
    assert [r.params for r in k.realisation if r.name == "cube"][3] == (2.5,)
    assert "    cube(2.5) translate(3, 0, 0);" in k.to_script()
    assert k.stats["records_rebuilt"] == 1  # the edited statement is compiled afresh: its cube written in place


def test_an_edit_compiles_only_the_statements_it_touches():
    k = charli.loads(FIELD)
    k.goto_frame(0)
    assert k.stats["programs_compiled"] == 1 and k.stats["statements_compiled"] == 32
    field = k.node("field")
    k.set_argument(field.items[3], 0, 2.5)
    k.remove_item(field.items[7])
    k.goto_frame(0)
    assert k.stats["programs_compiled"] == 0 and k.stats["statements_compiled"] == 1  # the edited one only
    assert [r.params for r in k.realisation if r.name == "cube"][3] == (2.5,)
    assert k.stats["records_rebuilt"] == 2


def test_an_edit_leaves_other_models_cached():
    k = charli.loads(FIELD)
    k.goto_frame(0)
    k.set_argument(k.node().items[1], 0, 3)  # the sphere, outside `field`
    k.goto_frame(0)
    assert k.stats["instances"] == 0 and k.stats["records_rebuilt"] == 1
    assert k.stats["subtrees_skipped"] >= 1


def test_set_argument_to_an_interpolation_animates_it():
    k = charli.loads(FIELD)
    cube = k.node("field").items[0]
    k.set_argument(cube, 0, "{ 1 at 0 sec linear 3 at 2 sec }", modifier=None)
    k.set_argument(cube, 1, "time * 10", modifier=0)
    k.goto_time(1)
    assert [r.params for r in k.realisation if r.name == "cube"][0] == (2.0,)
    assert [r.params for r in k.realisation if r.name == "translate"][0] == (0.0, 10.0, 0.0)
    assert "cube({ 1 at 0 sec linear 3 at 2 sec }) translate(0, time * 10, 0);" in k.to_script()


def test_insert_and_remove_items():
    k = charli.loads(FIELD)
    k.goto_frame(0)
    item = k.insert_item("field", 0, "cone(1, 2) colour(1, 0, 0)")
    k.goto_frame(0)
    assert [r.name for r in k.realisation if r.kind == "primitive"][:2] == ["cone", "cube"]
    k.remove_item(item)
    k.remove_item(k.node().items[1])
    k.goto_frame(0)
    names = [r.name for r in k.realisation if r.kind == "primitive"]
    assert names == ["cube"] * 30
    assert "sphere" not in k.to_script() and "cone" not in k.to_script()


def test_bad_edits_are_charli_errors_and_change_nothing():
    k = charli.loads(FIELD)
    before = k.to_script()
    cube = k.node("field").items[0]
    for bad in [lambda: k.set_argument(cube, 0, "<1, 2, 3>"), lambda: k.set_argument(cube, 5, 1),
                lambda: k.set_argument(cube, 0, "nosuch + 1"), lambda: k.insert_item("field", 0, "cube(1"),
                lambda: k.insert_item("nosuch", 0, "cube(1)")]:
        try:
            bad()
        except CharliError:
            pass
        else:
            raise AssertionError("accepted a bad edit")
    assert k.to_script() == before


def _numeric_items(node: D.Node):
    out = []

    def walk(items):
        for it in items:
            if isinstance(it, (D.PrimitiveItem, D.TransformItem, D.AttributeItem)) and it.args:
                for i, p in enumerate(it.type.params[:len(it.args)]):
                    if p.kind == "number" and not p.variadic:
                        out.append((it, i))
            elif isinstance(it, D.If):
                walk(it.then)
                walk(it.orelse or [])
            elif isinstance(it, D.For):
                walk(it.body)
    walk(node.items)
    return out


@settings(max_examples=40)
@given(scripts(), st.randoms(use_true_random=False), st.lists(st.integers(0, 60), min_size=2, max_size=4))
def test_after_edits_the_realisation_equals_a_fresh_load_of_the_edited_script(text, rnd: random.Random, frames):
    k = charli.loads(text, "gen.charli", registry=REGISTRY, max_records=200_000)
    for f in frames:
        try:
            k.goto_frame(f)
        except CharliError:
            return
        nodes = list(k.description.nodes())
        node = rnd.choice(nodes)
        action = rnd.choice(["number", "track", "remove", "insert"])
        targets = _numeric_items(node)
        if action in ("number", "track") and targets:
            item, i = rnd.choice(targets)
            value = rnd.choice([0.5, -2, 3]) if action == "number" else "{ 0 at 0 sec linear 2 at 2 sec }"
            k.set_argument(item, i, value)
        elif action == "remove" and node.items:
            victim = rnd.choice(node.items)
            if not isinstance(victim, D.Prototype):
                k.remove_item(victim)
        else:
            k.insert_item(node, rnd.randint(0, len(node.items)), "sphere(0.5) translatex(time)")
        try:
            k.goto_frame(f + 1)
            got = snapshot(k)
        except CharliError as err:
            got = ("error", err.message)
        fresh = charli.loads(k.to_script(), "gen.charli", registry=REGISTRY, max_records=200_000)
        try:
            fresh.goto_frame(f + 1)
            want = snapshot(fresh)
        except CharliError as err:
            want = ("error", err.message)
        assert got == want


def test_animating_a_model_regroups_the_items_that_instance_it():
    # found by the property test: the script's body kept `m4;` in a static run after m4 became animated
    text = "def m2\n    var v = { 0 at 0 sec linear 0 at 1 sec };\n    cube(0);\nend;\ndef m4\n    cube(0);\nend;\nm2;\nm4;\n"
    k = charli.loads(text)
    k.goto_frame(0)
    k.set_argument(k.node("m4").items[0], 0, "{ 0 at 0 sec linear 2 at 2 sec }")
    k.goto_frame(1)
    k.goto_frame(2)
    assert [r.params for r in k.realisation if r.name == "cube"][1] == (2 / 24,)


def test_animating_a_model_regroups_a_block_of_an_edited_body_that_instances_it():
    # the script's body, edited in the same update, must not keep its `if`'s body as compiled before,
    # with `m;` in a static run
    text = "def m\n    translate(0, -1, 0);\nend;\ncube(1);\nif (1)\n    m;\nend;\ncube(time);\n"
    k = charli.loads(text)
    k.goto_frame(0)
    k.set_argument(k.node().items[0], 0, 2)
    k.set_argument(k.node("m").items[0], 0, "time")
    for f in (1, 2):
        k.goto_frame(f)
        assert [r.params for r in k.realisation if r.name == "translate"] == [(f / 24, -1.0, 0.0)]
