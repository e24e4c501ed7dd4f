"""Incremental update inside `for` bodies (issue 14): work follows change in loops as in unrolled statements.

Loop variables are known per-iteration constants, conditions on them are
evaluated once, the varying statements of all iterations are patched
together, and only what changed is rebuilt and reported. Counts, never
timings (bench/idioms.py times them).
"""


import pytest

import charli
from charli.kernel.registry import Builtin

from helpers import snapshot

SPIN = "{0 at 0 sec linear 360 at 4 sec}"
N = 20  # a 20 x 20 field, the cubes at i % 10 = 5 and j % 10 = 5 turning: 4 of 400


def turning_cubes(k) -> list[int]:
    """The indices of the primitives preceded by a rotatey record of their own statement."""
    out, prim, spun = [], -1, False
    for r in k.realisation:
        if r.kind == "push":
            spun = False
        elif r.kind == "transform" and r.name == "rotatey" and r.params != (0.0,):
            spun = True
        elif r.kind == "primitive":
            prim += 1
            if spun:
                out.append(prim)
    return out


NESTED = f"""def field
    for j = 0 to {N - 1}
        for i = 0 to {N - 1}
            if (i % 10 = 5 & j % 10 = 5)
                cube(0.8) rotatey({SPIN}) translate(i, 0, j);
            else
                cube(0.8) translate(i, 0, j);
            end;
        end;
    end;
end;
field;
"""
FLAT = f"""def field
    for i = 0 to {N * N - 1}
        if (i % 10 = 5 & floor(i / {N}) % 10 = 5)
            cube(0.8) rotatey({SPIN}) translate(i % {N}, 0, floor(i / {N}));
        else
            cube(0.8) translate(i % {N}, 0, floor(i / {N}));
        end;
    end;
end;
field;
"""
MODEL = f"""def tile(i, j, spin)
    cube(0.8) rotatey(spin) translate(i, 0, j);
end;
def field
    for j = 0 to {N - 1}
        for i = 0 to {N - 1}
            if (i % 10 = 5 & j % 10 = 5)
                tile(i, j, {SPIN});
            else
                tile(i, j, 0);
            end;
        end;
    end;
end;
field;
"""
EXPR = f"""def field
    for j = 0 to {N - 1}
        for i = 0 to {N - 1}
            cube(0.8) rotatey(time * 90 * (i % 10 = 5 & j % 10 = 5)) translate(i, 0, j);
        end;
    end;
end;
field;
"""


def same_as_fresh(text: str, frames) -> charli.Kernel:
    k = charli.loads(text)
    for f in frames:
        k.goto_frame(f)
        fresh = charli.loads(text)
        fresh.goto_frame(f)
        assert snapshot(k) == snapshot(fresh)
    return k


@pytest.mark.parametrize("text", [NESTED, FLAT, MODEL], ids=["nested", "flat", "model"])
def test_the_turning_cubes_of_a_loop_are_patched_together_and_alone_rebuilt(text):
    k = same_as_fresh(text, [0, 1])
    k.goto_frame(2)
    turning = turning_cubes(k)
    assert len(turning) == 4
    assert k.stats["patched"] == 1
    assert k.stats["statements_batched"] == 4
    assert k.stats["records_rebuilt"] <= 3 * 4
    assert sorted(k.realisation.changes.dirtied) == turning
    assert not k.realisation.changes.rebuilt


def test_an_expression_that_varies_in_every_iteration_reports_only_the_values_that_changed():
    k = same_as_fresh(EXPR, [0, 1, 5])
    k.goto_frame(6)
    assert k.stats["patched"] == 1
    assert k.stats["statements_batched"] == N * N  # every iteration evaluated, at once
    assert k.stats["records_rebuilt"] == 1          # one rotatey record, shared by the four that turn
    assert sorted(k.realisation.changes.dirtied) == turning_cubes(k)
    assert len(k.realisation.changes.dirtied) == 4


def test_an_if_on_loop_variables_is_evaluated_once_not_every_frame():
    calls = []
    registry = charli.Registry.default()
    registry.register(Builtin("probe", lambda x: calls.append(x) or x, 1, 1))
    text = f"""def field
    for i = 0 to 9
        if (probe(i) % 3 = 0)
            cube(1) rotatey({SPIN}) translatex(i);
        end;
    end;
end;
field;
"""
    k = charli.loads(text, registry=registry)
    k.goto_frame(0)
    assert len(calls) == 10
    for f in range(1, 6):
        k.goto_frame(f)
        assert k.stats["patched"] == 1
    assert len(calls) == 10


def test_a_loop_bound_that_grows_splices_in_the_new_iteration_only():
    text = f"""def row
    for i = 0 to {{0 at 0 sec linear 10 at 10 / 24 sec}}
        cube(0.5) rotatey({SPIN}) translatex(i);
    end;
end;
row;
sphere(1) translatey(3);
"""
    k = same_as_fresh(text, [0, 1, 2])
    k.goto_frame(3)
    ch = k.realisation.changes
    assert k.stats["patched"] == 1 and k.stats["spliced"] == 1
    assert ch.rebuilt and ch.added == (3,) and ch.removed == ()
    assert sorted(ch.dirtied) == [0, 1, 2]  # the cubes turned; the sphere after them only moved index
    k.goto_frame(1)
    ch = k.realisation.changes
    assert k.stats["spliced"] == 1 and ch.added == () and ch.removed == (2, 3)
    same_as_fresh(text, [0, 4, 9, 2, 10, 30, 0])


def test_an_if_on_time_splices_its_branch_in_and_out():
    text = """def field
    for i = 0 to 9
        if (time * 24 > i)
            cube(0.5) translatex(i);
        else
            sphere(0.2) translatex(i) rotatey(time * 90);
        end;
    end;
end;
field;
"""
    k = same_as_fresh(text, [0, 3, 4, 8, 2, 20, 0])
    k.goto_frame(1)
    k.goto_frame(2)
    ch = k.realisation.changes
    assert k.stats["patched"] == 1 and k.stats["spliced"] == 1
    assert ch.added == (1,) and ch.removed == (1,)  # the second sphere became a cube


def test_a_loop_inside_recursion_is_patched_in_place():
    text = f"""def rows(j0, n)
    if (n = 1)
        for i = 0 to 9
            if (i % 5 = 2)
                cube(0.8) rotatey({SPIN}) translate(i, 0, j0);
            else
                cube(0.8) translate(i, 0, j0);
            end;
        end;
    else
        rows(j0, floor(n / 2));
        rows(j0 + floor(n / 2), n - floor(n / 2));
    end;
    limit 4;
end;
rows(0, 8);
"""
    k = same_as_fresh(text, [0, 1, 7])
    k.goto_frame(8)
    assert k.stats["patched"] == 1
    assert k.stats["records_rebuilt"] == 8  # one rotatey record for each row's two turning cubes
    assert len(k.realisation.changes.dirtied) == 16


def test_an_accumulator_has_its_value_of_each_iteration_when_patched():
    text = f"""def field
    var x = 0;
    var z = 0;
    for n = 1 to 30
        if (x % 5 = 2)
            cube(0.8) rotatey({SPIN}) translate(x, 0, z);
        else
            cube(0.8) translate(x, 0, z);
        end;
        x = x + 1;
        if (x = 10)
            x = 0;
            z = z + 1;
        end;
    end;
end;
field;
"""
    k = same_as_fresh(text, [0, 1, 5])
    assert k.stats["patched"] == 1 and k.stats["statements_batched"] == 6
    assert [r.params for r in k.realisation if r.name == "translate"][2] == (2.0, 0.0, 0.0)


def test_an_expression_numpy_cannot_give_to_the_bit_is_evaluated_iteration_by_iteration():
    text = """def field
    for i = 0 to 7
        cube(0.5) rotatey(sin(time * 100 * i) * 30) translatex(i);
    end;
end;
field;
"""
    k = same_as_fresh(text, [0, 1, 2, 9])
    assert k.stats["patched"] == 1 and k.stats["statements_batched"] == 8


def test_a_vectorised_division_by_zero_is_the_error_a_fresh_traversal_gives():
    text = """def field
    for i = 1 to 5
        cube(0.5) rotatey(10 / (i - floor(time * 24 / 10))) translatex(i);
    end;
end;
field;
"""
    k = same_as_fresh(text, [0, 1, 9])
    assert k.stats["patched"] == 1
    with pytest.raises(charli.CharliError) as warm:
        k.goto_frame(10)
    fresh = charli.loads(text)
    with pytest.raises(charli.CharliError) as cold:
        fresh.goto_frame(10)
    assert (warm.value.message, warm.value.line, warm.value.column) == \
           (cold.value.message, cold.value.line, cold.value.column)
    assert "division by zero" in warm.value.message


def test_a_loop_that_grows_before_a_cast_keeps_the_previous_realisation_whole():
    """A patch that splices a growing loop in and then meets a cast (which cannot be patched) is
    rebuilt; the change report is still worked out against the previous realisation as it was
    (the splice must not have changed the previous realisation's lists)."""
    k = charli.loads("for i = 0 to clamp(time, -2, 3)\n    cylinder(1, 1);\nend;\ncube(0);\n"
                     "sphere(1) translate(-3, 0, time) cast to mesh;\n")
    k.goto_frame(0)
    before = k.realisation
    n_before = len(before.world)
    k.goto_frame(95)
    r = k.realisation
    assert len(list(before.primitives())) == n_before == 3
    ch = r.changes
    assert len(r.world) == 6 and len(r.world) == n_before - len(ch.removed) + len(ch.added)
