"""Long expressions: a 100,000-term sum is just a long expression, in every position.

Expressions nested deeper than `charli.kernel.codegen.DEEP` are compiled by
assignments a stretch at a time; with the threshold lowered, every expression
of a random script takes that path, and must realise exactly as it does
compiled the ordinary way (same records, same errors).
"""


import pytest
from hypothesis import given, settings

import charli
from charli.kernel import codegen

from strategies import scripts

N = 100_000


def chain(term: str, op: str, n: int = N) -> str:
    return f" {op} ".join([term] * n)


def params(k, name):
    return [r.params for r in k.realisation if r.name == name]


@pytest.mark.parametrize("op, value", [("+", N * 3 / 8), ("*", 1.0), ("&", 1.0), ("|", 1.0)])
def test_a_long_chain_is_an_argument(op, value):
    term = "(frame / 8)" if op == "+" else "(frame - 2)" if op in "&|" else "(frame / 3)"
    k = charli.loads(f"cube(1) translatex({chain(term, op)});")
    k.goto_frame(3)
    assert params(k, "translatex") == [(value,)]


def test_a_long_sum_in_every_position_realises_and_round_trips():
    s = chain("time", "+")          # N * time
    one = chain("1", "*")           # 1
    text = (f"var a = {s};\n"
            f"def m(x)\n    cube(x);\n    limit {one};\nend;\n"
            f"if {s} > 0\n    m({s}) translatex(sin({s}) * 0 + {one});\nend;\n"
            f"for i = {one} to {one} + 1\n"
            f"    sphere(i) colour({{ 0 at 0 sec linear {one} at {one} sec }}, 0, 0);\nend;\n"
            f"cube(a) translatex({{ 0 at 0 sec linear {s} at 2 sec }});\n"
            f"line(<{s}, 0, 0>, <0, {one}, 0>);\n")
    k = charli.loads(text)
    k.goto_time(1.0)
    assert params(k, "cube") == [(float(N),), (float(N),)]
    assert params(k, "translatex") == [(1.0,), (N / 2,)]
    assert params(k, "colour") == [(1.0, 0.0, 0.0)] * 2
    assert params(k, "line") == [((float(N), 0.0, 0.0), (0.0, 1.0, 0.0))]
    again = charli.loads(k.to_script())
    again.goto_time(1.0)
    assert again.realisation.listing() == k.realisation.listing()
    assert again.to_script() == k.to_script()


def test_a_long_chain_keeps_left_to_right_order_and_rounding():
    k = charli.loads(f"cube(1) translatex(0.1 {' '.join(['- time * 1.1'] * 3000)});")
    k.goto_frame(5)
    expected = 0.1
    for _ in range(3000):
        expected = expected - (5 / 24) * 1.1
    assert params(k, "translatex") == [(expected,)]


def test_the_right_operand_of_and_stays_lazy_when_it_is_long():
    # the long operand divides by zero at frame 0: `&` must not evaluate it there
    k = charli.loads(f"cube(1) translatex(frame & ({chain('1 / frame', '+', 500)}));")
    assert params(k, "translatex") == [(0.0,)]
    k.goto_frame(1)
    assert params(k, "translatex") == [(1.0,)]


def test_a_failure_before_a_long_part_is_reported_where_it_is():
    text = f"var p = <1, 2, 3>;\ncube(1) translatex((1 / (frame - 1)) + ({chain('frame', '+', 500)}) + p);"
    k = charli.loads(text)
    with pytest.raises(charli.CharliError) as info:
        k.goto_frame(1)
    assert info.value.message == "division by zero" and info.value.column == 21
    with pytest.raises(charli.CharliError) as info:
        k.goto_frame(2)
    assert info.value.message.startswith("cannot compute a number + a point")


def test_long_chains_of_every_operator_in_the_command_line(tmp_path):
    from click.testing import CliRunner

    from charli.cli import main

    f = tmp_path / "long.charli"
    f.write_text(f"var a = {chain('1', '+', 20_000)};\nif {chain('1', '&', 20_000)}\n"
                 f"    cube(a) translatex({chain('2', '*', 20_000)} - 1e300);\nend;\n")
    run = CliRunner().invoke
    assert run(main, ["check", "--shallow", str(f)], catch_exceptions=False).exit_code == 0
    for command in ("check", "realise"):
        result = run(main, [command, str(f)], catch_exceptions=False)
        assert result.exit_code == 1
        assert f"{f}:3:24: error: argument 1 of `translatex` (d) is not finite: inf (at frame 0)" in result.output


def realised(text: str, frames=(0, 7, 30)):
    """The listings of a few frames, or the first error (message and position)."""
    try:
        k = charli.loads(text)
        return [k.goto_frame(n).listing() for n in frames]
    except charli.CharliError as err:
        return (type(err).__name__, err.message, err.line, err.column, err.frame)


@settings(max_examples=60)
@given(scripts())
def test_deep_compilation_realises_as_the_ordinary_one(text):
    ordinary = realised(text)
    saved = codegen.DEEP
    codegen.DEEP = 2  # every expression of more than two levels compiled by assignments
    try:
        assert realised(text) == ordinary
    finally:
        codegen.DEEP = saved
