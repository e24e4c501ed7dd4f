"""Python's arithmetic failing inside a compiled expression (issue 15, the fuzzer's `ValueError: math
domain error`) is a CharliError placed at the argument or statement that failed, wherever the
expression stands: the remainder of an infinite track, a plug-in's interpolation or builtin that
raises ValueError, OverflowError or ZeroDivisionError."""

import pytest

import charli
from charli.kernel.registry import Builtin, Registry
from charli.motion.interpolation import Interpolation


class Brittle(Interpolation):
    """brittle: fails between its cues, as a plug-in's arithmetic may."""

    name = "brittle"
    error = ValueError

    def segment(self, times, values, i, t, args):
        raise self.error("math domain error")


def _registry(error=ValueError) -> Registry:
    reg = Registry.default()
    brittle = type("Brittle", (Brittle,), {"error": error})
    reg.register(brittle)

    def fragile(x: float) -> float:
        if x > 0.0:
            raise error("math range error")
        return x

    reg.register(Builtin("fragile", fragile, 1, 1, doc="fragile(x): x, failing above 0"))
    return reg


TRACK = "{ 0 at 0 sec brittle 1 at 1 sec }"

# (script, the text its error must point at): each place a compiled expression is evaluated
PLACES = [
    (f"cube(1) translatex({TRACK} + 1);", f"{TRACK} + 1"),
    (f"cube(1) translate(1, {TRACK}, 2);", TRACK),
    (f"cube({TRACK});", TRACK),
    (f"var v = {TRACK} * 2;\ncube(1) translatex(v);", f"{TRACK} * 2"),
    (f"var v;\nv = {TRACK} - 1;\ncube(v);", f"{TRACK} - 1"),
    (f"if {TRACK} + 1\n    cube(1);\nend;", f"{TRACK} + 1"),
    (f"for i = 1 to {TRACK} + 2\n    cube(i);\nend;", f"{TRACK} + 2"),
    (f"def m(a)\n    cube(a);\nend;\nm({TRACK} + 1);", f"{TRACK} + 1"),
    (f"def m\n    cube(1);\n    limit {TRACK} + 1;\nend;\nm;", f"{TRACK} + 1"),
    (f"for i = 1 to 3\n    cube(1) translatex(i * {TRACK});\nend;", f"i * {TRACK}"),
    (f"grid(2, 2, 1) cast to mesh twist({TRACK} + 1);", f"twist({TRACK} + 1)"),
    (f"control p = particles(\"\", 10, {TRACK} + 5);\ncube(p.x[1]);", f"{TRACK} + 5"),
    ("cube(1) translatex(fragile(time));", "fragile(time)"),
]


def _position(text: str, needle: str) -> tuple[int, int]:
    at = text.index(needle)
    line = text.count("\n", 0, at) + 1
    return line, at - (text.rfind("\n", 0, at) + 1) + 1


@pytest.mark.parametrize("error", [ValueError, OverflowError, ZeroDivisionError])
@pytest.mark.parametrize("text, needle", PLACES)
def test_a_math_error_in_a_compiled_expression_is_placed_where_it_is_written(text, needle, error):
    k = charli.loads(text, "m.charli", registry=_registry(error))
    k.goto_time(0.0)  # at a cue: the brittle segment is not asked
    with pytest.raises(charli.CharliError) as info:
        k.goto_time(0.5)
    err = info.value
    assert (err.line, err.column) == _position(text, needle), err.format()
    # (a controller's arguments are evaluated at its steps: the first after frame 0 meets the error)
    assert err.frame == (0 if text.startswith("control") else 12) and "cannot be computed" in err.message
    assert err.format().startswith(f"m.charli:{err.line}:{err.column}: error: ")


def test_the_remainder_of_an_infinite_track_by_a_constant_is_an_error_at_the_remainder():
    text = "cube(1) translatex({ 0 at 0 sec linear 1e308 at 1 sec } * 10 % 3);"
    k = charli.loads(text)
    assert k.goto_time(0.0).listing()
    with pytest.raises(charli.CharliError) as info:
        k.goto_time(0.5)
    assert (info.value.line, info.value.column) == (1, 20)
    assert info.value.message == "the remainder of inf cannot be computed"


def test_a_loop_variable_remainder_stays_inline_and_exact():
    k = charli.loads("for i = 1 to 12\n    cube(1) translatex(i % 5);\nend;")
    xs = [r.params[0] for r in k.realisation if r.name == "translatex"]
    assert xs == [float(i % 5) for i in range(1, 13)]


def test_an_incremental_update_meets_the_error_where_a_fresh_traversal_does():
    """A patch that meets an error without a position gives way to the traversal that places it."""
    text = f"for i = 1 to 3\n    cube(1) translatex({TRACK} + i);\nend;"
    k = charli.loads(text, "m.charli", registry=_registry())
    k.goto_time(0.0)
    k.goto_time(1.0)  # animated: the next update is a patch
    with pytest.raises(charli.CharliError) as info:
        k.goto_time(0.5)
    assert (info.value.line, info.value.column) == _position(text, f"{TRACK} + i")
