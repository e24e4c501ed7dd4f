"""Traversal: the realisation of the conformance examples and of every rule of DESIGN.md §2."""

from pathlib import Path

import numpy as np
import pytest

import charli
from charli.errors import CharliBudgetError, CharliError, CharliEvaluationError

ROOT = Path(__file__).resolve().parents[2]
THESIS = ROOT / "examples" / "thesis"
GOLDEN = Path(__file__).resolve().parent / "golden"


def prims(k, name=None):
    return [r for r in k.realisation if r.kind == "primitive" and (name is None or r.name == name)]


def world_of(k, i=0):
    return list(k.realisation.primitives(roles=("surface", "line", "camera", "light")))[i][1]


def point(m, p):
    return (m @ np.array([*p, 1.0]))[:3]


# ---------------------------------------------------------------------------- conformance


def test_h_with_limit_3_lists_as_figure_3_5():
    k = charli.load(THESIS / "h3.charli")
    assert k.realisation.listing() == (GOLDEN / "figure_3_5.listing").read_text()


@pytest.mark.parametrize("name, counts", [
    ("h", {"line": 31}),
    ("h3", {"line": 7}),
    ("body", {"cube": 15}),
    ("body_fixed", {"cube": 15}),
    ("cube", {"polygon": 6}),
    ("square", {"polygon": 1}),
    ("tree", {"sphere": 1024, "cylinder": 341}),
    ("colours", {"cube": 2}),
    ("two_lines", {"line": 2}),
    ("seg_length", {"line": 2}),
    ("h_animated", {"line": 127}),
    ("statements", {"polygon": 4}),
])
def test_conformance_example_record_counts(name, counts):
    k = charli.load(THESIS / f"{name}.charli")
    found: dict = {}
    for r in prims(k):
        found[r.name] = found.get(r.name, 0) + 1
    assert found == counts
    pushes = sum(1 for r in k.realisation if r.kind == "push")
    assert pushes == sum(1 for r in k.realisation if r.kind == "pop")


def test_one_or_two_makes_two_cubes_then_one():
    k = charli.load(THESIS / "one_or_two.charli")
    paths = k.realisation.instance_paths()
    assert paths == ["one_or_two", "one_or_two", "one_or_two#2"]
    zs = [world_of(k, i)[2, 3] for i in range(3)]
    assert zs == [-2.0, -2.0, 2.0]


def test_body_as_printed_overlaps_and_fixed_version_hangs_below():
    def lowest_arm_cube(path):
        k = charli.load(THESIS / path)
        ys = [w[1, 3] for r, w, _ in k.realisation.primitives()
              if r.item.args and r.item.modifiers and r.item.modifiers[0].args[1].value == 0.5
              and r.item.modifiers[0].args[0].value == 0.3]
        return min(ys)
    # the hand (scale 0.3, 0.5, 0.1) of the lower arm: overlapping the upper arm as printed, below it fixed
    assert lowest_arm_cube("body.charli") == pytest.approx(2 - 1.25)
    assert lowest_arm_cube("body_fixed.charli") == pytest.approx(2 - 1 - 1.25)


def test_body_instance_paths_name_the_second_arm():
    k = charli.load(THESIS / "body.charli")
    paths = k.realisation.instance_paths()
    assert "body/upper_body/arm#2/lower_arm" in paths
    assert paths.count("body/upper_body/arm#2/lower_arm") == 2
    assert paths.count("body/lower_body/leg/lower_leg") == 2


def test_colours_only_the_second_changes():
    k = charli.load(THESIS / "colours.charli")
    a0 = [a["colour"] for _, _, a in k.realisation.primitives()]
    k.goto_time(5)
    a5 = [a["colour"] for _, _, a in k.realisation.primitives()]
    assert a0[0] == a5[0] == (0.4, 0.4, 0.4)
    assert a0[1] == (0.0, 0.0, 0.0) and a5[1] == pytest.approx((0.45, 0.45, 0.45))


def test_two_lines_angle_follows_the_two_parameters():
    k = charli.load(THESIS / "two_lines.charli")
    k.goto_time(1)  # same_rot eases 0 -> 90 over 2 s (45 at 1 s); opposite_rot reaches 30 at 1 s
    a, b = [r.params[0] for r in k.realisation if r.name == "rotatex"]
    assert a == pytest.approx(45 + 30) and b == pytest.approx(45 - 30)


def test_seg_length_keeps_the_second_segment_attached():
    k = charli.load(THESIS / "seg_length.charli")
    for t in (0, 1.5, 3):
        k.goto_time(t)
        (r1, w1, _), (r2, w2, _) = list(k.realisation.primitives())
        end_of_first = point(w1, r1.params[1])
        start_of_second = point(w2, r2.params[0])
        assert np.allclose(end_of_first, start_of_second)


# ---------------------------------------------------------------------------- semantics


def test_trailing_transforms_apply_in_the_order_written():
    k = charli.loads("cube(1) scale(1, 2, 1) rotatez(30) translatex(4);")
    names = [r.name for r in k.realisation if r.kind == "transform"]
    assert names == ["translatex", "rotatez", "scale"]  # outermost first
    reg = k.registry.transforms
    expected = reg["translatex"].matrix((4.0,)) @ reg["rotatez"].matrix((30.0,)) @ reg["scale"].matrix((1.0, 2.0, 1.0))
    assert np.allclose(world_of(k), expected)


def test_bare_transform_applies_to_the_rest_of_the_body_only():
    k = charli.loads("""
def m
    rotatex(90);
    translatey(1);
    cube(1);
end;
m;
cube(1);
""")
    w_in, w_out = world_of(k, 0), world_of(k, 1)
    assert np.allclose(point(w_in, (0, 0, 0)), (0, 0, 1))  # translatey(1) then rotated about x
    assert np.allclose(w_out, np.eye(4))


def test_attributes_scope_to_body_or_statement():
    k = charli.loads("""
def m
    colour(1, 0, 0);
    cube(1);
    cube(1) colour(0, 1, 0);
    cube(1);
end;
m;
cube(1);
""")
    colours = [a.get("colour") for _, _, a in k.realisation.primitives()]
    assert colours == [(1.0, 0.0, 0.0), (0.0, 1.0, 0.0), (1.0, 0.0, 0.0), None]


def test_push_pop_wrap_instances_and_modified_primitives_only():
    k = charli.loads("def m cube(1); end;\nm;\ncube(1);\ncube(1) translatex(1);\n")
    assert [r.kind for r in k.realisation] == ["push", "primitive", "pop", "primitive",
                                                "push", "transform", "primitive", "pop"]


def test_nested_scoping_reads_the_enclosing_activation():
    k = charli.loads("""
var g = 1;
def outer(a)
    var v = a * 10;
    def inner(b)
        cube(1) translate(g, v, b);
    end;
    inner(a + 1);
end;
outer(2);
outer(3);
""")
    ts = [r.params for r in k.realisation if r.name == "translate"]
    assert ts == [(1.0, 20.0, 3.0), (1.0, 30.0, 4.0)]


def test_parameters_are_passed_by_value():
    k = charli.loads("""
var x = 1;
def m(p)
    var local = p;
    local = local + 5;
    cube(local);
end;
m(x);
cube(x);
""")
    assert [r.params[0] for r in prims(k)] == [6.0, 1.0]


def test_assignment_to_a_script_variable_is_seen_after_the_instance():
    k = charli.loads("""
var x = 1;
def bump
    x = x + 1;
end;
bump;
bump;
cube(x);
""")
    assert prims(k)[0].params == (3.0,)


def test_models_passed_as_arguments_are_instanced_by_the_parameter():
    k = charli.loads("""
def ball(r) sphere(r); end;
def twice(shape)
    shape translatex(-1);
    shape translatex(1);
end;
twice(ball(0.5));
twice(ball(2));
""")
    assert [r.params[0] for r in prims(k)] == [0.5, 0.5, 2.0, 2.0]


def test_recursion_counter_and_limit_pseudo_variable():
    k = charli.loads("""
def chain
    cube(limit);
    chain translatey(1);
    limit 4;
end;
chain;
""")
    assert [r.params[0] for r in prims(k)] == [3.0, 2.0, 1.0, 0.0]


def test_default_limit_is_one_so_recursion_stops():
    k = charli.loads("def r cube(1); r; end;\nr;\n")
    assert len(prims(k)) == 1


def test_limit_can_grow_over_time():
    k = charli.loads("def r cube(1); r translatey(1); limit { 1 at 0 sec linear 5 at 4 sec }; end;\nr;\n")
    assert len(prims(k)) == 1
    k.goto_time(4)
    assert len(prims(k)) == 5
    k.goto_time(2)
    assert len(prims(k)) == 3


def test_if_else_and_for():
    k = charli.loads("""
for i = 1 to 4
    if (i % 2 = 0)
        cube(i);
    else
        sphere(i);
    end;
end;
for j = 3 to 1
    cube(100);
end;
""")
    assert [(r.name, r.params[0]) for r in prims(k)] == [("sphere", 1.0), ("cube", 2.0), ("sphere", 3.0),
                                                          ("cube", 4.0)]


def test_time_and_frame_pseudo_variables():
    k = charli.loads("cube(1) translate(time, frame, 0);", fps=10)
    k.goto_frame(15)
    assert k.time == 1.5 and k.frame == 15
    assert [r.params for r in k.realisation if r.name == "translate"] == [(1.5, 15.0, 0.0)]
    k.goto_time(0.25)
    assert k.frame == 2


def test_frame_cues_follow_fps():
    k = charli.loads("cube(1) translatex({ 0 at frame 0 linear 10 at frame 24 });")
    k.goto_time(0.5)
    assert prims(k) and [r.params for r in k.realisation if r.kind == "transform"] == [(5.0,)]
    k.fps = 48
    k.goto_time(0.5)
    assert [r.params for r in k.realisation if r.kind == "transform"] == [(10.0,)]


def test_interpolations_inside_points():
    k = charli.loads("line(<0, 0, 0>, <{ 0 at 0 sec linear 2 at 2 sec }, 1, 0>);")
    k.goto_time(1)
    assert prims(k)[0].params == ((0.0, 0.0, 0.0), (1.0, 1.0, 0.0))


def test_point_valued_interpolation():
    k = charli.loads("cube(1) translate(0, 0, 0);\nline(<0,0,0>, { <0,0,0> at 0 sec linear <2,4,6> at 2 sec });")
    k.goto_time(0.5)
    assert prims(k)[1].params[1] == (0.5, 1.0, 1.5)


def test_cameras_and_lights_have_world_matrices():
    k = charli.loads("camera(40) translate(0, 1, 5);\npointlight(0.8) translate(3, 5, 2);\nambient(0.2);\ncube(1);")
    r = k.realisation
    assert len(r.cameras) == 1 and len(r.lights) == 2
    assert np.allclose(r.cameras[0].world_matrix[:3, 3], (0, 1, 5))
    assert r.cameras[0].params == (40.0,)
    assert [p.name for p in r.lights] == ["pointlight", "ambient"]
    assert [rec.name for rec, _, _ in r.primitives()] == ["cube"]


def test_prototypes_stand_in_when_switched_on():
    text = """
def detailed
    prototype cube(1) scale(1, 2, 1);
    sphere(0.3) translatey(0.5);
    sphere(0.3) translatey(-0.5);
end;
detailed;
"""
    k = charli.loads(text)
    assert [r.name for r in prims(k)] == ["sphere", "sphere"]
    k.use_prototypes = True
    k.goto_frame(0)
    assert [r.name for r in prims(k)] == ["cube"]
    assert charli.loads(text, use_prototypes=True).realisation.listing() == k.realisation.listing()


def test_surface_primitives_expose_vertices_and_faces():
    k = charli.loads("cube(2);\npolygon(<0,0,0>, <1,0,0>, <0,1,0>);\nline(<0,0,0>, <1,1,1>);")
    cube, tri, line = prims(k)
    assert cube.vertices.shape == (8, 3) and len(cube.faces) == 6
    assert np.allclose(np.abs(cube.vertices), 1.0)
    assert tri.faces == ((0, 1, 2),)
    assert line.vertices.shape == (2, 3)


def test_round_trip_through_to_script_gives_the_same_listing():
    for path in sorted(THESIS.glob("*.charli")):
        if path.stem == "hill":
            continue
        k = charli.load(path)
        again = charli.loads(k.to_script(), str(path))
        for t in (0.0, 1.3):
            k.goto_time(t)
            again.goto_time(t)
            assert again.realisation.listing() == k.realisation.listing(), path.name


# ---------------------------------------------------------------------------- budgets and errors


def test_max_records_stops_with_an_error_naming_the_statement():
    k = charli.loads("def H\n  line(<0,0,0>,<1,0,0>);\n  H scalexyz(0.5);\n  H scalexyz(0.5);\n  limit 30;\nend;\nH;\n",
                     max_records=100_000)
    with pytest.raises(CharliBudgetError) as info:
        k.goto_frame(0)
    assert "max_records" in info.value.message
    assert info.value.line is not None


def test_max_depth_10000_works_and_deeper_is_an_error():
    chain = "def c\n  cube(1);\n  c translatey(1);\n  limit {n};\nend;\nc;\n"
    k = charli.loads(chain.format(n=10_000))
    assert len(prims(k)) == 10_000
    deep = charli.loads(chain.format(n=10_002))
    with pytest.raises(CharliBudgetError) as info:
        deep.goto_frame(0)
    assert "max_depth" in info.value.message and info.value.line == 3


@pytest.mark.parametrize("text, message, line", [
    ("var z = 0;\ncube(1 / z);", "division by zero", 2),
    ("var z = -1;\ncube(sqrt(z));", "sqrt", 2),
    ("var p = <1, 2, 3>;\ncube(p);", "must be a number, not a point", 2),
    ("var x = 1e308;\ncube(x * 10);", "not finite", 2),
    ("var v = 3;\ndef m(s) s; end;\nm(v);", "must hold a model", 2),
    ("translatex({ 0 at 2 sec linear 1 at 1 sec });", "cue times must not decrease", 1),
    ("var n = 1e12;\nfor i = 1 to n cube(1); end;", "max_records", 2),
    ("rotate(45, <0, 0, 0>);", "non-zero axis", 1),
])
def test_evaluation_errors_are_charli_errors_with_position(text, message, line):
    with pytest.raises(CharliError) as info:
        charli.loads(text).goto_frame(3)
    err = info.value
    assert message in err.message
    assert err.line == line
    assert "Traceback" not in err.format()


def test_runtime_errors_carry_the_frame():
    k = charli.loads("cube(1) translatex(1 / (2 - time));")
    k.goto_time(1)
    with pytest.raises(CharliEvaluationError) as info:
        k.goto_time(2)
    assert info.value.frame == 48 and "at frame 48" in info.value.format()


def test_missing_mesh_file_is_a_charli_error(tmp_path):
    script = tmp_path / "s.charli"
    script.write_text('mesh("nope.obj");\n')
    with pytest.raises(charli.CharliFileError) as info:
        charli.load(script).goto_frame(0)
    assert "nope.obj" in info.value.message and info.value.line == 1


def test_mesh_file_is_read_relative_to_the_script(tmp_path):
    (tmp_path / "tri.obj").write_text("v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n")
    script = tmp_path / "s.charli"
    script.write_text('mesh("tri.obj") translatex(1);\n')
    k = charli.load(script)
    assert prims(k)[0].vertices.shape == (3, 3)


def test_a_deep_chain_caches_a_bounded_number_of_records():
    # every level of a chain is a suffix of the one above: caching them all would hold n²/2 records
    chain = "def c\n  cube(1);\n  c translatey(1);\n  limit 3000;\nend;\nc;\n"
    k = charli.loads(chain)
    r = k.goto_frame(0)
    T = k._traversal
    held = sum(len(f.records) for f in T.cache.values()) + sum(len(f.records) for f in T.previous.values())
    assert held <= 2 * (T.KEEP_FACTOR * len(r) + T.KEEP_SLACK)
    assert held < 3000 * 3000 // 2 // 4
    k.goto_frame(1)  # and the static chain is still not traversed again
    assert k.stats["records_rebuilt"] == 0
