"""What a million records need of the kernel, checked on small scenes: small records, caches made
only when needed, the attributes of a scene without attribute records found without a walk, the
collector paused during a traversal."""

import gc
import pickle
import sys

import numpy as np
import pytest

import charli
from charli.kernel.realisation import ATTRIBUTE, POP, PRIMITIVE, PUSH, TRANSFORM, Record
from charli.kernel.registry import Builtin
from charli.kernel.fragments import Instant, RunKey
from charli.kernel.traverse import Traversal


def walked_attributes(r):
    """The attributes at each primitive by the definition: a walk over the records."""
    out, attrs, stack = [], {}, []
    for rec in r.records:
        if rec.kind == PRIMITIVE:
            out.append(attrs)
        elif rec.kind == PUSH:
            stack.append(attrs)
        elif rec.kind == POP:
            attrs = stack.pop()
        elif rec.kind == ATTRIBUTE:
            attrs = {**attrs, rec.key: rec.value}
    return out


def test_push_and_pop_records_are_the_smallest():
    k = charli.loads("cube(1) translatex(1);\n")
    push, tr, prim, pop = list(k.goto_frame(0))
    assert (push.kind, tr.kind, prim.kind, pop.kind) == (PUSH, TRANSFORM, PRIMITIVE, POP)
    assert sys.getsizeof(push) < sys.getsizeof(tr) and sys.getsizeof(pop) == sys.getsizeof(push)
    assert push.name == "" and push.params == () and push.matrix is None and push.geometry is None
    assert tr.matrix.shape == (4, 4) and tr.geometry is None and tr.role is None and tr.key is None
    assert prim.role == "surface" and prim.matrix is None and len(prim.vertices) == 8
    assert all(isinstance(x, Record) for x in (push, tr, prim, pop))


def test_records_keep_what_their_kind_carries_through_pickling():
    k = charli.loads("colour(1, 0, 0);\ncube(1) rotatey(30);\n")
    for rec in k.goto_frame(0):
        back = pickle.loads(pickle.dumps(rec))
        assert (back.kind, back.name, back.params, back.key, back.value, back.role) == \
               (rec.kind, rec.name, rec.params, rec.key, rec.value, rec.role)
        assert (back.matrix is None) == (rec.matrix is None)
        if rec.matrix is not None:
            assert np.array_equal(back.matrix, rec.matrix)
    attribute = next(r for r in k.realisation if r.kind == ATTRIBUTE)
    assert (attribute.key, attribute.value) == ("colour", (1.0, 0.0, 0.0))


def test_a_primitive_record_takes_its_role_from_its_type():
    cube = charli.Registry.default().primitives["cube"]
    with pytest.raises(ValueError):
        Record(PRIMITIVE, "cube", (1.0,), None, geometry=None, role="light", type=cube)
    assert Record(PRIMITIVE, "cube", (1.0,), None, role="surface", type=cube).role == "surface"


@pytest.mark.parametrize("text", [
    "cube(1);\nsphere(1) translatex(2);\n",
    "def m\n    opacity(0.5);\n    cube(1) shininess(3);\nend;\ncolour(1, 0, 0);\ncube(1);\nm translatex(1);\ncube(2);\n",
])
def test_the_attributes_are_those_a_walk_gives(text):
    r = charli.loads(text).goto_frame(0)
    assert [dict(a) for a in r.attributes()] == walked_attributes(r)


def test_caches_are_made_only_for_the_statements_that_vary():
    cubes = "\n".join(f"    cube(1) translate({i}, 0, 0);" for i in range(100))
    k = charli.loads(f"def f\n{cubes}\n    cube(1) rotatey(time * 90);\nend;\nf;\n")
    k.goto_frame(0)
    k.goto_frame(1)
    T = k._traversal
    assert len(T.record_caches) == 1               # the rotatey maker's, of 202 makers
    assert len(T.chain_caches) <= 1


def test_constant_parameters_are_checked_once_and_every_traversal_builds_its_records():
    cubes = "\n".join(f"    cube(1) translate({i}, -0, 0);" for i in range(10))
    k = charli.loads(f"def f\n{cubes}\nend;\nf;\n")
    r = k.goto_frame(0)
    fresh = Traversal(k._program, k.settings)
    records, _, world, _ = fresh.run(Instant(0.0, 0))
    assert fresh.stats["records_rebuilt"] == 20     # ten cubes and ten translates, built again
    assert [x.params for x in records] == [x.params for x in r]
    assert all(np.copysign(1.0, x.params[1]) > 0 for x in records if x.name == "translate")
    assert np.array_equal(world, r.world)


def test_the_collector_is_paused_during_a_traversal_and_restored_after():
    seen = []
    registry = charli.Registry.default()
    registry.register(Builtin("probe", lambda x: seen.append(gc.isenabled()) or x, 1, 1))
    k = charli.loads("cube(1) translatex(probe(time));\n", registry=registry)
    assert gc.isenabled()
    k.goto_frame(0)
    assert seen == [False] and gc.isenabled()
    gc.disable()
    try:
        k.goto_frame(1)
        assert not gc.isenabled()                   # left as the caller had it
    finally:
        gc.enable()
    with pytest.raises(charli.CharliError):
        charli.loads("cube(1) translatex(1 / (time - time));\n").goto_frame(0)
    assert gc.isenabled()                           # restored after an error too


def test_the_same_attribute_on_the_same_attributes_is_one_mapping():
    cubes = "\n".join(f"    cube(1) colour({i % 7 / 7}, 0.5, 0.5) translate({i}, 0, 0);" for i in range(700))
    r = charli.loads(f"def f\n{cubes}\nend;\nopacity(0.5);\nf;\n").goto_frame(0)
    attrs = r.attributes()
    assert len({id(a) for a in attrs}) == 7        # seven colours over one opacity: seven mappings
    assert [dict(a) for a in attrs] == walked_attributes(r)


def test_loading_pauses_the_collector_and_restores_it():
    seen = []
    registry = charli.Registry.default()
    registry.register(Builtin("probe", lambda x: seen.append(gc.isenabled()) or x, 1, 1))
    charli.loads("cube(probe(2));\n", registry=registry)   # a constant argument: evaluated at load
    assert seen == [False] and gc.isenabled()


def test_what_a_load_makes_goes_to_the_oldest_generation_unwalked():
    # a 10,000-statement load makes a million objects, all kept: the young generation's collection
    # that came after the load walked every one of them
    cubes = "\n".join(f"cube(1) translate({i}, 0, 0);" for i in range(2000))
    gc.collect()
    before = len(gc.get_objects(2))
    k = charli.loads(cubes)
    assert gc.get_count()[0] < 50                                 # nothing left to the young collection
    assert len(gc.get_objects(2)) - before > 10 * 2000            # the load's objects are in the oldest
    assert k.goto_frame(0) is not None and gc.get_freeze_count() == 0 and gc.isenabled()


def test_a_load_leaves_the_callers_frozen_objects_frozen():
    mine = [[]]
    gc.collect()
    gc.freeze()
    try:
        charli.loads("cube(1);\n")
        assert gc.get_freeze_count() > 0 and gc.isenabled()
        assert not any(o is mine for g in range(3) for o in gc.get_objects(g))  # (still frozen)
    finally:
        gc.unfreeze()


@pytest.mark.parametrize("text, at", [
    ("var p = <1, 2, 3>;\ncube(1) translatex(p) rotatey(p);", (2, 31, 32)),   # a modifier's argument
    ("cube(1)  rotate(45, <0, 0, 0>);", (1, 10, 31)),                         # a constant one's
    ("var p = <1, 2, 3>;\ncube(p) translatex(1);", (2, 6, 7)),                 # the statement's argument
])
def test_a_record_makers_errors_point_at_what_it_makes_the_record_for(text, at):
    # (a maker reads its span from its statement or modifier, an argument's from its argument: it
    # keeps no span of its own)
    with pytest.raises(charli.CharliError) as info:
        charli.loads(text).goto_frame(0)
    assert (info.value.line, info.value.column, info.value.end_column) == at
    k = charli.loads("cube(1) translatex(2);")
    k.compile()
    maker = k._program.root.pieces[0].maker
    assert maker.span == (maker.item.start, maker.item.end) == (0, 21)


def test_fragments_placed_as_they_are_share_the_matrices_of_the_body_that_holds_them():
    cubes = "\n".join(f"    cube(1){' rotatey(time * 90)' if i % 10 == 0 else ''} translate({i}, 0, 0);"
                      for i in range(100))
    k = charli.loads(f"def f\n{cubes}\nend;\nf;\n")
    r = k.goto_frame(0)
    T = k._traversal
    frags = [f for table in (T.cache, T.previous) for f in table.values() if len(f.prims)]
    assert sum(type(key) is RunKey for table in (T.cache, T.previous) for key in table) == 10  # of nine cubes
    owners = {id(f.rel if f.rel.base is None else f.rel.base): f.rel if f.rel.base is None else f.rel.base
              for f in frags}
    assert sum(a.nbytes for a in owners.values()) == 100 * 16 * 8   # one copy of the field's matrices
    assert not np.shares_memory(r.world, next(iter(owners.values())))  # the live one apart
    fresh = Traversal(k._program, k.settings)
    k.goto_frame(5)
    assert np.array_equal(fresh.run(Instant.at_frame(5, 24))[2], k.realisation.world)
