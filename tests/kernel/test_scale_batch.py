"""Batched patching (charli/kernel/batch.py): statements turned by one expression, patched together.

Counted, not timed: the expression is evaluated once a batch, each record is
built once, and the realisation, its world matrices and its change report are
those of a fresh traversal.
"""


import numpy as np

import charli
from charli.errors import CharliError
from charli.motion.interpolation import Linear

from helpers import snapshot

SPIN = "rotatey({0 at 0 sec linear 360 at 2 sec})"


def field(n: int = 30, every: int = 3, spin: str = SPIN) -> str:
    lines = [f"    cube(1){' ' + spin if i % every == 0 else ''} translate({i}, 0, 0);" for i in range(n)]
    return "def field\n" + "\n".join(lines) + "\nend;\nfield;\n"


def same_as_fresh(text: str, frames, **options) -> charli.Kernel:
    warm = charli.loads(text, "batch.charli", **options)
    for f in frames:
        try:
            warm.goto_frame(f)
        except CharliError as err:
            fresh = charli.loads(text, "batch.charli", **options)
            try:
                fresh.goto_frame(f)
            except CharliError as want:
                assert (err.message, err.line, err.frame) == (want.message, want.line, want.frame)
                continue
            raise
        fresh = charli.loads(text, "batch.charli", **options)
        fresh.goto_frame(f)
        assert snapshot(warm) == snapshot(fresh), f
    return warm


def test_a_field_turning_by_one_track_is_patched_as_one_batch():
    k = same_as_fresh(field(), [0, 1])
    assert k.stats["patched"] == 1
    assert k.stats["statements_batched"] == 10
    assert k.stats["records_rebuilt"] == 10          # one rotatey record a turning cube
    assert k.stats["records_evaluated"] == 10 + 2      # and the instance's push and pop
    assert dict(k.realisation.changes.dirtied) == {i: frozenset({"transform"}) for i in range(0, 30, 3)}


def test_the_batch_evaluates_its_expression_once_a_frame():
    calls = []

    class Counted(Linear):
        name = "counted"

        def segment(self, times, values, i, t, args):
            calls.append(t)
            return super().segment(times, values, i, t, args)

    registry = charli.Registry.default()
    registry.register(Counted)
    k = charli.loads(field(spin="rotatey({0 at 0 sec counted 360 at 2 sec})"), registry=registry)
    k.goto_frame(1)
    k.goto_frame(2)
    calls.clear()
    k.goto_frame(3)
    assert len(calls) == 1 and k.stats["statements_batched"] == 10


def test_a_frame_shown_again_rebuilds_nothing_and_changes_nothing():
    k = same_as_fresh(field(), [0, 1, 2, 1])
    assert k.stats["records_rebuilt"] == 0            # the batch keeps the records of frame 1
    k.goto_frame(1)
    assert k.realisation.changes.empty


def test_the_first_patch_after_a_rebuild_keeps_the_records_it_finds():
    k = charli.loads(field())
    k.goto_frame(4)
    before = list(k.realisation.records)
    k.goto_frame(4)                                    # a patch at the same instant: nothing to do
    assert k.stats["patched"] == 1 and k.stats["records_rebuilt"] == 0
    assert all(a is b for a, b in zip(before, k.realisation.records))
    assert k.realisation.changes.empty


def test_several_varying_transforms_constant_ones_around_them_and_bare_transforms_before():
    body = []
    for i in range(8):
        body.append(f"    cube(1) scale(1, {i + 1}, 1) rotatey(time * 90) translate({i}, 0, 0) "
                    f"rotatex(time * 45) translatez(-1);")
        if i == 3:
            body.append("    rotatez(30);")   # a bare transform: the statements after it are placed by it
    text = "def f\n" + "\n".join(body) + "\nend;\nf translate(0, 1, 0);\nf rotatex(20) translatey(3);\n"
    k = same_as_fresh(text, [0, 1, 2, 7, 1])
    assert k.stats["statements_batched"] == 16        # two instances, each two stretches of four


def test_each_activation_gets_its_own_values():
    # (an expression reading a variable directly compiles to one function for every statement)
    text = ("def spin(s)\n    var a = s * time * 30;\n"
            + "\n".join(f"    cube(1) rotatey(a) translate({i}, 0, 0);" for i in range(5))
            + "\nend;\nspin(1);\nspin(2) translatez(3);\nspin(-1) translatez(6);\n")
    k = same_as_fresh(text, [0, 3, 5, 3])
    assert k.stats["statements_batched"] == 15
    angles = sorted({r.params[0] for r in k.realisation if r.name == "rotatey"})
    assert len(angles) == 3


def test_an_assignment_splits_the_statements_into_two_batches():
    text = ("def f\n    var a = time * 30;\n"
            + "\n".join(f"    cube(1) rotatey(a) translate({i}, 0, 0);" for i in range(4))
            + "\n    a = a * 2;\n"
            + "\n".join(f"    cube(1) rotatey(a) translate({i}, 0, 2);" for i in range(4))
            + "\nend;\nf;\n")
    k = same_as_fresh(text, [0, 2, 4])
    assert k.stats["statements_batched"] == 8
    ys = [r.params[0] for r in k.realisation if r.name == "rotatey"]
    assert ys[:4] == [ys[0]] * 4 and ys[4:] == [2 * ys[0]] * 4 and ys[0] != 0


def test_an_instance_that_stops_moving_is_patched_inside_in_a_batch():
    text = ("def row\n" + "\n".join(f"    cube(1) rotatey(time * 60) translate({i}, 0, 0);" for i in range(6))
            + "\nend;\nrow translatey({0 at 0 sec linear 4 at 1 sec});\nrow rotatez(time * 10);\n")
    k = same_as_fresh(text, [0, 1, 12, 30, 31, 32])
    assert k.stats["statements_batched"] == 6         # the first row, still since 1 sec; the other moves
    same_as_fresh(text, [31, 32, 2, 40, 41, 12])


def test_an_error_is_the_one_a_fresh_traversal_gives():
    # the statements read a variable that overflows at 1 sec: the batch's first statement reports it
    lines = [f"    cube(1) rotatey(a) translate({i}, 0, 0);" for i in range(4)]
    text = "def f\n    var a = time * 1e308 * 10;\n" + "\n".join(lines) + "\nend;\nf;\n"
    k = same_as_fresh(text, [0, 1, 2])
    assert k.stats["statements_batched"] == 4
    same_as_fresh(text, [0, 1, 24, 25, 2, 24])
    try:
        k.goto_frame(24)
    except CharliError as err:
        assert err.line == 3 and "not finite" in err.message
    else:
        raise AssertionError("an infinite angle was accepted")


def test_negative_zero_is_normalised_as_a_fresh_traversal_does():
    lines = [f"    cube(1) translatex(-time) translate({i}, 0, 0);" for i in range(4)]
    k = same_as_fresh("def f\n" + "\n".join(lines) + "\nend;\nf;\n", [3, 0])
    xs = [r.params[0] for r in k.realisation if r.name == "translatex"]
    assert all(np.copysign(1.0, x) > 0 for x in xs)


def test_statements_turned_by_different_expressions_are_not_batched_together():
    lines = [f"    cube(1) rotatey(time * {30 if i % 2 else 60}) translate({i}, 0, 0);" for i in range(6)]
    k = same_as_fresh("def f\n" + "\n".join(lines) + "\nend;\nf;\n", [0, 5])
    assert k.stats["statements_batched"] == 6          # two batches of three
    assert k.stats["records_rebuilt"] == 6


def test_a_batch_gives_the_world_matrices_of_its_statements_patched_one_by_one_to_the_bit(monkeypatch):
    from charli.kernel import batch

    body = []
    for i in range(6):
        body.append(f"    cube(1) scale(1, {i + 1}, 1) rotatey(time * 37) translate({i}, 0.1, 0) "
                    f"rotatex(time * 11) translatez(-1.3) rotatez(7);")
        if i == 2:
            body.append("    rotatez(30);")
    text = "def f\n" + "\n".join(body) + "\nend;\nf rotatex(20) translatey(3);\nf scalexyz(0.3);\n"
    frames = [0, 1, 7, 3]

    def worlds():
        k = charli.loads(text)
        out = []
        for f in frames:
            k.goto_frame(f)
            out.append((k.stats["statements_batched"], k.realisation.world.tobytes()))
        return out

    batched = worlds()
    monkeypatch.setattr(batch, "batchable", lambda e: None)
    alone = worlds()
    assert [n for n, _ in batched][1:] == [12, 12, 12] and [n for n, _ in alone] == [0] * 4
    assert [w for _, w in batched] == [w for _, w in alone]
