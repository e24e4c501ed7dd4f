"""Property: after any sequence of instants, the realisation equals a fresh full traversal.

A kernel keeps its caches from one update to the next; a fresh kernel has
none. For random animated scripts (tests/strategies.py) and random sequences
of `goto_time` / `goto_frame` — forward, backward, repeated, far jumps — both
must give the same records in the same order, with the same parameters,
matrices, world matrices and attributes.
"""

from pathlib import Path

from hypothesis import given, settings, strategies as st

import charli
from charli.errors import CharliError

from helpers import snapshot
from strategies import loop_scripts, scripts

REGISTRY = charli.Registry.default()
INSTANTS = st.lists(st.one_of(st.tuples(st.just("frame"), st.integers(-5, 120)),
                              st.tuples(st.just("time"), st.floats(-1, 5).map(lambda x: round(x, 3))),
                              st.tuples(st.just("prototypes"), st.booleans())),
                    min_size=1, max_size=6)


def go(k: charli.Kernel, how: str, when) -> object:
    try:
        if how == "prototypes":
            k.use_prototypes = when
            k.goto_frame(k.frame)
        else:
            (k.goto_frame if how == "frame" else k.goto_time)(when)
        return snapshot(k)
    except CharliError as err:
        return ("error", err.message, err.line)


@settings(max_examples=60)
@given(scripts(), INSTANTS)
def test_incremental_updates_equal_a_fresh_traversal(text, instants):
    warm = charli.loads(text, "gen.charli", registry=REGISTRY, max_records=200_000)
    for how, when in instants:
        got = go(warm, how, when)
        fresh = charli.loads(text, "gen.charli", registry=REGISTRY, max_records=200_000,
                             use_prototypes=warm.use_prototypes)
        if how == "prototypes":
            fresh.goto_frame(warm.frame)
            want = go(fresh, "frame", warm.frame)
        else:
            want = go(fresh, how, when)
        assert got == want


def test_h_animated_over_a_sequence_matches_fresh():
    path = Path(__file__).resolve().parents[2] / "examples" / "thesis" / "h_animated.charli"
    warm = charli.load(path)
    for f in (0, 12, 24, 24, 96, 3, 50, 0):
        warm.goto_frame(f)
        fresh = charli.load(path)
        fresh.goto_frame(f)
        assert snapshot(warm) == snapshot(fresh)


def test_a_static_scene_is_not_revisited():
    k = charli.loads("def H\n line(<0,0,0>,<1,0,0>);\n H scalexyz(0.5);\n H scalexyz(0.5) rotatey(90);\n"
                     " limit 8;\nend;\nH;\n")
    k.goto_frame(0)
    k.goto_frame(1)
    assert k.stats["records_rebuilt"] == 0
    assert k.stats["instances"] == 0
    assert k.stats["records_evaluated"] == 0


def test_only_the_animated_cube_is_rebuilt():
    cubes = "\n".join(f"    cube(1) translate({i}, 0, 0);" for i in range(50))
    k = charli.loads(f"def field\n{cubes}\n    cube(1) rotatey({{0 at 0 sec linear 360 at 2 sec}});\n"
                     f"{cubes}\nend;\nfield;\n")
    k.goto_frame(0)
    k.goto_frame(1)
    assert k.stats["records_rebuilt"] == 1  # the rotatey record; the cube's own record is unchanged
    assert k.stats["subtrees_skipped"] >= 2   # the two runs of static cubes


def test_negative_zero_time_gives_the_same_records_as_a_fresh_kernel():
    # found by the property test: a record cached for 0.0 was reused for -0.0 (equal keys)
    text = "cube(0) translatex(time) translate(0, 0, 0);\n"
    warm = charli.loads(text)
    warm.goto_frame(0)
    warm.goto_time(-0.0)
    fresh = charli.loads(text)
    fresh.goto_time(-0.0)
    assert snapshot(warm) == snapshot(fresh)


def test_a_run_reading_limit_is_keyed_by_the_counter():
    # found by the property test: two items reading `limit` formed a run cached without the counter
    text = ("def m(p)\n    cube(0);\n    cube(0) translate(0, limit, 0);\n"
            "    m(p) translatex(1);\n    limit { 1 at 0 sec step 3 at 1 sec };\nend;\nm(1);\n")
    warm = charli.loads(text)
    warm.goto_frame(0)
    warm.goto_frame(24)
    fresh = charli.loads(text)
    fresh.goto_frame(24)
    assert snapshot(warm) == snapshot(fresh)
    ys = [r.params[1] for r in warm.realisation if r.name == "translate"]
    assert ys == [2.0, 1.0, 0.0]


@settings(max_examples=80, deadline=None)
@given(loop_scripts(), INSTANTS)
def test_incremental_updates_of_loops_equal_a_fresh_traversal(text, instants):
    # nested loops, `if`s on loop variables and on time, loops inside recursion, bounds that vary,
    # accumulators, and models called with loop variables: patched, batched over the iterations
    warm = charli.loads(text, "loops.charli", registry=REGISTRY, max_records=200_000)
    for how, when in instants:
        got = go(warm, how, when)
        fresh = charli.loads(text, "loops.charli", registry=REGISTRY, max_records=200_000,
                             use_prototypes=warm.use_prototypes)
        want = go(fresh, "frame", warm.frame) if how == "prototypes" else go(fresh, how, when)
        assert got == want
