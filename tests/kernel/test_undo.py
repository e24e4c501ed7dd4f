"""Undo and redo: after random sequences of every kind of edit, undoing all of them gives back the original
script and realisation, and redoing them the edited ones, step by step; a refused edit changes nothing."""

import random

import pytest
from hypothesis import event, given, settings, strategies as st

import charli
from charli.errors import CharliError
from charli.scene import description as D
from charli.scene import expr as E

from strategies import scripts
from helpers import snapshot

REGISTRY = charli.Registry.default()
STATEMENTS = ["sphere(0.5) translatex(time)", "cube(2) rotatey(30)", "polygon(<0, 0, 0>, <1, 0, 0>, <0, 1, 0>)",
              "translatey(0.25)", "colour(1, 0, 0)", "if (time > 0.5)\n cone(1, 2);\nend",
              "for j = 1 to 2\n cube(j / 4) translatex(j);\nend"]
VALUES = [0.5, -2, 3, "time * 2", "{ 0 at 0 sec linear 2 at 2 sec }", "1 + 1"]


def state(k, frame: int):
    try:
        k.goto_frame(frame)
        return k.to_script(), snapshot(k)
    except CharliError as err:
        return k.to_script(), ("error", err.message)


def items_of(node: D.Node) -> list:
    out = []

    def walk(its):
        for it in its:
            out.append(it)
            if isinstance(it, D.If):
                walk(it.then)
                walk(it.orelse or [])
            elif isinstance(it, D.For):
                walk(it.body)
    walk(node.items)
    return out


def numbers(item) -> list:
    """(index, modifier) of the plain-number arguments of an item and of its modifiers."""
    out = [(i, None) for i, a in enumerate(getattr(item, "args", None) or ()) if type(a) is E.Number]
    mods = [m for s in ([item] + ([item.cast] if getattr(item, "cast", None) else [])) for m in s.modifiers] \
        if isinstance(item, (D.PrimitiveItem, D.Instance)) else []
    for m, mod in enumerate(mods):
        out += [(i, m) for i, a in enumerate(mod.args or ()) if type(a) is E.Number]
    return out


def random_edit(k, rnd: random.Random) -> str:
    """Try one random edit of a random kind; returns its kind."""
    nodes = list(k.description.nodes())
    node = rnd.choice(nodes)
    its = items_of(node)
    item = rnd.choice(its) if its else None
    with_numbers = [it for it in its if numbers(it)]
    if with_numbers and rnd.random() < 0.5:  # often an item with numbers to set, animate or bind
        item = rnd.choice(with_numbers)
    kind = rnd.choice(["set", "set", "insert", "remove", "arg+", "arg-", "mod+", "mod-", "expr", "var+", "var-",
                       "def+", "def-", "number", "valuator", "group"])
    if kind == "set" and item is not None and numbers(item):
        i, m = rnd.choice(numbers(item))
        k.set_argument(item, i, rnd.choice(VALUES), modifier=m)
    elif kind == "insert":
        where = item if isinstance(item, (D.If, D.For)) and rnd.random() < 0.5 else node
        k.insert_item(where, rnd.randint(-1, 0), rnd.choice(STATEMENTS))
    elif kind == "remove" and item is not None:
        k.remove_item(item)
    elif kind == "arg+" and item is not None:
        k.insert_argument(item, -1, rnd.choice(["<1, 1, 0>", 0.5]))
    elif kind == "arg-" and item is not None and getattr(item, "args", None):
        k.remove_argument(item, rnd.randrange(len(item.args)))
    elif kind == "mod+" and isinstance(item, (D.PrimitiveItem, D.Instance)):
        k.insert_modifier(item, rnd.choice([0, -1]), rnd.choice(["scalexyz(0.5)", "opacity(0.5)", "rotatez(time)"]))
    elif kind == "mod-" and isinstance(item, (D.PrimitiveItem, D.Instance)) and item.modifiers:
        k.remove_modifier(item, rnd.randrange(len(item.modifiers)))
    elif kind == "expr":
        targets = [it for it in its if isinstance(it, (D.Assign, D.If, D.For))] + node.variables
        if node.parent is not None:
            targets.append(node)
        if targets:
            t = rnd.choice(targets)
            field = rnd.choice(["first", "last"]) if isinstance(t, D.For) else None
            value = rnd.choice([2, "1 + 1", "time > 0.5"]) if not isinstance(t, D.Node) else rnd.choice([1, 2, None])
            k.set_expression(t, value, field)
    elif kind == "var+":
        k.insert_variable(node, f"nv{rnd.randrange(100)}", rnd.choice([None, 1.5, "time"]))
    elif kind == "var-" and node.variables:
        k.remove_variable(rnd.choice(node.variables))
    elif kind == "def+":
        name = f"nd{rnd.randrange(100)}"
        with k.edits("define and use"):
            k.insert_definition(node, f"def {name}(a) cube(a) translatey(time); end")
            if rnd.random() < 0.7:
                k.insert_item(node, -1, f"{name}(0.5)")
    elif kind == "def-" and node.parent is not None:
        k.remove_definition(node)
    elif kind == "number" and item is not None and numbers(item):
        i, m = rnd.choice(numbers(item))
        k.replace_number(item, i, "{ 0 at 0 sec ease 1 at 1 sec }", modifier=m)
    elif kind == "valuator" and item is not None and numbers(item):
        i, m = rnd.choice(numbers(item))
        v = k.valuator(item, i, m)
        v.value = rnd.choice([0.25, 4, v.value + 1])
        k.refresh()
        v.release()
    elif kind == "group" and len(its) >= 2:
        with k.edits("two removals"):
            k.remove_item(its[0])
            k.remove_item(its[-1])
    return kind


@settings(max_examples=60, deadline=None)
@given(scripts(), st.randoms(use_true_random=False), st.integers(0, 48), st.integers(1, 8))
def test_undo_all_gives_the_original_and_redo_all_the_edited(text, rnd: random.Random, frame, n_edits):
    k = charli.loads(text, "gen.charli", registry=REGISTRY, max_records=200_000)
    states = [state(k, frame)]
    for _ in range(n_edits):
        before, steps = k.to_script(), len(k.history())
        try:
            kind = random_edit(k, rnd)
        except CharliError:
            kind = "refused"
            if len(k.history()) == steps:
                assert k.to_script() == before  # a refused edit changes nothing
        if len(k.history()) > steps:
            states.append(state(k, frame))
            event(kind)
    assert len(k.history()) == len(states) - 1
    for want in reversed(states[:-1]):
        assert k.undo()
        assert state(k, frame) == want
    assert not k.undo() and not k.can_undo
    for want in states[1:]:
        assert k.redo()
        assert state(k, frame) == want
    assert not k.redo()
    # and the redone kernel still agrees with a fresh load of its script
    fresh = charli.loads(k.to_script(), "gen.charli", registry=REGISTRY, max_records=200_000)
    assert state(fresh, frame) == states[-1]


def test_undo_brings_back_the_same_item_and_a_new_edit_clears_redo():
    k = charli.loads("cube(1);\nsphere(2);\n")
    cube, sphere = k.node().items
    k.remove_item(cube)
    k.undo()
    assert k.node().items[0] is cube
    k.set_argument(sphere, 0, 3)
    k.undo()
    assert k.can_redo
    k.insert_item("", -1, "cone(1, 1)")
    assert not k.can_redo and k.history() == ["insert statement"]


def test_a_group_of_edits_is_one_step():
    k = charli.loads("cube(1);\nsphere(2);\n")
    before = k.to_script()
    with k.edits("rearrange"):
        k.insert_item("", 0, "cone(1, 1)")
        k.set_argument(k.node().items[2], 0, 5)
        k.remove_item(k.node().items[1])
    assert k.history() == ["rearrange"]
    edited = k.to_script()
    assert edited == "cone(1, 1);\nsphere(5);\n"
    k.undo()
    assert k.to_script() == before
    k.redo()
    assert k.to_script() == edited
    with pytest.raises(CharliError):
        with k.edits():
            k.undo()


def test_undo_during_a_drag_takes_back_the_drag():
    k = charli.loads("cube(1) translatex(2);\n")
    k.goto_frame(0)
    v = k.valuator(k.node().items[0], 0, modifier=0)
    v.value = 9
    k.refresh()
    assert k.undo()
    assert v.released and k.to_script() == "cube(1) translatex(2);\n"
    k.refresh()
    assert [r.params for r in k.realisation if r.name == "translatex"] == [(2.0,)]
    k.redo()
    assert k.to_script() == "cube(1) translatex(9);\n"


def test_undo_follows_the_incremental_update():
    text = "def field\n" + "".join(f"    cube(1) translate({i}, 0, 0);\n" for i in range(40)) + "end;\nfield;\n"
    k = charli.loads(text)
    k.goto_frame(0)
    k.set_argument(k.node("field").items[7], 0, 2)
    k.refresh()
    k.undo()
    k.refresh()
    assert k.stats["programs_compiled"] == 0  # recompiled in place: only the edited statement compiled afresh
    assert k.stats["statements_compiled"] == 1
    assert k.stats["records_rebuilt"] == 1  # its cube (written in place: its translate stands)
    assert [r.params for r in k.realisation if r.name == "cube"][7] == (1.0,)


def test_undo_remembers_a_bounded_number_of_steps():
    k = charli.loads("cube(1);\n")
    k.undo_limit = 5
    for i in range(8):
        k.set_argument(k.node().items[0], 0, i + 2)
    assert len(k.history()) == 5
    while k.undo():
        pass
    assert k.to_script() == "cube(4);\n"  # back to the oldest step remembered


def test_undoing_the_removal_of_a_recursive_instance_realises_it_again():
    """Removing a model's only instance makes it a leaf; undoing makes it recurse again. Its caller is
    compiled with it, and must see it as it is now whatever order the two are compiled in (the order
    of a set: several kernels are tried; before the fix about half of them realised nothing)."""
    text = "def m1\n    m1 translatex(0) cast to mesh;\n    limit 3;\nend;\nm1;\n"
    for n in range(20):
        k = charli.loads(text, f"f{n}.charli", max_records=200_000 + n)
        k.goto_frame(0)
        before = [(r.kind, r.name) for r in k.realisation.records]
        item = next(it for it in k.node("m1").items if getattr(it, "name", "") == "m1")
        k.remove_item(item)
        k.goto_frame(0)
        k.undo()
        k.goto_frame(0)
        assert [(r.kind, r.name) for r in k.realisation.records] == before, n
