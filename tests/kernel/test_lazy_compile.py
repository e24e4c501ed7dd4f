"""Generated functions are compiled when first called (`charli.kernel.codegen.lazy`), not at load.

Loading still parses, resolves and compiles the script into pieces, and evaluates its constant
expressions (their errors are load errors); the Python source of each expression function is
compiled by the first call to it, once. Counts, never timings (bench/parse.py times loading).
"""

import pytest

import charli

SQUASH = """var squash = {1 at 0 sec ease 1.35 at 0.35 sec ease 1 at 0.6 sec};
var height = {0 at 0 sec easeout 1.6 at 0.6 sec easein 0 at 1 sec};
def body(s)
    sphere(1) scale(1 / sqrt(s), s, 1 / sqrt(s)) translatey(s) colour(0.95, 0.55, 0.1);
end;
def eye(s)
    sphere(0.16) colour(1, 1, 1);
    sphere(0.08) translatez(0.11) colour(0.05, 0.05, 0.1);
end;
def character(s)
    body(s);
    eye(s) translate(-0.35 / sqrt(s), 1.6 * s, 0.72 / sqrt(s));
    eye(s) translate(0.35 / sqrt(s), 1.6 * s, 0.72 / sqrt(s));
end;
camera(40) lookat(<0, 2.2, 9>, <0, 1.4, 0>);
character(squash) translatey(height);
"""


def test_loading_compiles_no_function_and_the_first_update_compiles_those_it_calls():
    k = charli.loads(SQUASH)
    ec = k._program.ec
    assert ec.compiles == 0 and len(ec.functions) > 0
    k.goto_frame(0)
    first = k.stats["functions_compiled"]
    assert 0 < first <= len(ec.functions)
    k.goto_frame(7)
    assert k.stats["functions_compiled"] == 0  # each compiled once
    fresh = charli.loads(SQUASH)
    fresh.goto_frame(7)
    assert fresh.realisation.listing() == k.realisation.listing()


def test_a_model_never_instanced_has_none_of_its_functions_compiled():
    k = charli.loads("""def unused(a)
    cube(a * 2 + sin(a)) rotatey(a * 3) translate(a, a + 1, a - 1);
end;
def used(a)
    cube(1) translatex(a * 4);
end;
used({0 at 0 sec linear 1 at 1 sec});
""")
    k.goto_frame(12)
    ec = k._program.ec
    called = k.stats["functions_compiled"]
    assert called == ec.compiles and called < len(ec.functions)
    assert len(k._program.cnodes) == 3  # (the model is compiled into pieces all the same)
    assert [r.params for r in k.realisation if r.kind == "transform"] == [(2.0,)]


def test_equal_expressions_share_one_function_compiled_once():
    k = charli.loads("".join(f"cube({n}) translatex(time * 2);\n" for n in range(50)))
    k.goto_frame(3)
    assert k.stats["functions_compiled"] == 1


@pytest.mark.parametrize("source", ["cube(1 / 0);", "def m(a) cube(a); end; m(sqrt(-1));"])
def test_a_constant_expression_fails_at_load_as_before(source):
    with pytest.raises(charli.CharliError) as info:
        charli.loads(source)
    assert info.value.line == 1


def test_an_error_in_a_function_compiled_at_its_first_call_is_placed():
    k = charli.loads("cube(1) translatex(1 / (time - 0.5));")
    k.goto_time(0.25)
    with pytest.raises(charli.CharliError) as info:
        k.goto_time(0.5)
    assert info.value.line == 1 and info.value.column > 1
