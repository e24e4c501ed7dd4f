"""`include "path";` (DESIGN.md §8): files placed where they stand, searched, read once, cycles refused."""

from __future__ import annotations

import os
from pathlib import Path

import pytest
from click.testing import CliRunner
from hypothesis import HealthCheck, given
from hypothesis import settings as hsettings
from hypothesis import strategies as st

import charli
from charli.cli import main
from charli.lang.include import library_dir
from charli.lang.load import read_file
from strategies import scripts


def write(folder: Path, name: str, text: str) -> Path:
    path = folder / name
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(text)
    return path


def names(k) -> list[str]:
    return [r.name for r, _, _ in k.realisation.primitives()]


LIB = """// posts
var size = 2;
def post(h)
    cube(1) scale(0.2, h, 0.2);
end;
sphere(1);
"""


def test_definitions_variables_and_statements_placed_where_the_include_stands(tmp_path):
    write(tmp_path, "lib.charli", LIB)
    main_file = write(tmp_path, "main.charli", 'cone(1);\ninclude "lib.charli";\npost(size);\n')
    k = charli.load(main_file)
    assert names(k) == ["cone", "sphere", "cube"]  # the library's statement where the include stands
    cube = [r for r, _, _ in k.realisation.primitives()][2]
    assert k.realisation.listing().count("scale( 0.2, 2, 0.2 )") == 1 and cube.name == "cube"
    assert k.to_script() == 'cone(1);\ninclude "lib.charli";\npost(size);\n'  # kept, never inlined


def test_include_inside_a_definition_scopes_its_models_there(tmp_path):
    write(tmp_path, "lib.charli", LIB)
    main_file = write(tmp_path, "main.charli",
                      'def fence\n    include "lib.charli";\n    post(size) translatex(1);\nend;\n\nfence;\n')
    k = charli.load(main_file)
    assert names(k) == ["sphere", "cube"]
    assert k.node("fence/post").name == "post"
    with pytest.raises(charli.CharliNameError, match="unknown model or primitive `post`"):
        charli.load(write(tmp_path, "outside.charli",
                          'def fence\n    include "lib.charli";\nend;\npost(1);\n'))
    assert charli.load(main_file).to_script() == main_file.read_text()


def test_search_order_relative_then_charli_path_then_include_dirs(tmp_path, monkeypatch):
    write(tmp_path / "near", "shape.charli", "def shape cube(1); end;\n")
    write(tmp_path / "env", "shape.charli", "def shape sphere(1); end;\n")
    write(tmp_path / "env", "only_env.charli", "def e sphere(2); end;\n")
    write(tmp_path / "dirs", "only_dirs.charli", "def d cone(1); end;\n")
    write(tmp_path / "dirs", "shape.charli", "def shape cone(1); end;\n")
    monkeypatch.setenv("CHARLI_PATH", str(tmp_path / "env"))
    script = write(tmp_path / "near", "main.charli",
                   'include "shape";\ninclude "only_env.charli";\ninclude "only_dirs.charli";\nshape; e; d;\n')
    k = charli.load(script, include_dirs=[tmp_path / "dirs"])
    assert names(k) == ["cube", "sphere", "cone"]  # near first, then CHARLI_PATH, then --include-dir
    monkeypatch.delenv("CHARLI_PATH")
    with pytest.raises(charli.CharliError) as info:
        charli.load(script, include_dirs=[tmp_path / "dirs"])
    first = info.value.errors[0]  # (and `e` is then unknown)
    assert isinstance(first, charli.CharliFileError)
    assert "cannot find the file to include 'only_env.charli'" in first.message
    assert (first.line, first.column) == (2, 1)


def test_each_file_is_read_once(tmp_path):
    write(tmp_path, "lib.charli", LIB)
    write(tmp_path, "a.charli", 'include "lib.charli";\ndef a post(1); end;\n')
    write(tmp_path, "b.charli", 'include "lib.charli";\ndef b post(2); end;\n')
    script = write(tmp_path, "main.charli", 'include "a.charli";\ninclude "b.charli";\na; b;\n')
    k = charli.load(script)
    assert names(k) == ["sphere", "cube", "cube"]  # lib's sphere once: its second include adds nothing
    assert len(k.description.assets.files) == 3  # a, b and lib, each read once


def test_a_cycle_is_refused_with_its_chain(tmp_path):
    write(tmp_path, "a.charli", 'include "b.charli";\ncube(1);\n')
    write(tmp_path, "b.charli", '\ninclude "a.charli";\n')
    with pytest.raises(charli.CharliFileError) as info:
        charli.load(tmp_path / "a.charli")
    a, b = tmp_path / "a.charli", tmp_path / "b.charli"
    assert info.value.message == f"include cycle: {a} -> {b} -> {a}"
    assert info.value.file == str(b) and (info.value.line, info.value.column) == (2, 1)
    assert f"included from {a}:1:1" in info.value.format()


def test_an_error_in_an_included_file_names_it_and_the_include(tmp_path):
    write(tmp_path, "bad.charli", "def q\n    cube(1) rotatq(3);\nend;\n")
    script = write(tmp_path, "main.charli", '// main\ninclude "bad.charli";\nq;\n')
    with pytest.raises(charli.CharliNameError) as info:
        charli.load(script)
    err = info.value
    assert (err.file, err.line, err.column) == (str(tmp_path / "bad.charli"), 2, 13)
    assert err.format() == (
        f"{tmp_path / 'bad.charli'}:2:13: error: unknown transform, attribute or operation `rotatq`\n"
        "        cube(1) rotatq(3);\n"
        "                ^^^^^^\n"
        "  hint: did you mean `rotate`?\n"
        f"  included from {script}:2:1")


def test_an_error_at_traversal_in_an_included_file_names_it(tmp_path):
    write(tmp_path, "lib.charli", "def tall(h)\n    cube(1) scale(1, 1 / h, 1);\nend;\n")
    script = write(tmp_path, "main.charli", 'include "lib.charli";\ntall(0);\n')
    with pytest.raises(charli.CharliError) as info:
        charli.load(script).goto_frame(0)
    assert info.value.file == str(tmp_path / "lib.charli") and info.value.line == 2
    assert f"included from {script}:1:1" in info.value.format()


def test_include_cannot_stand_in_if_or_for(tmp_path):
    with pytest.raises(charli.CharliSyntaxError, match="`include` cannot stand inside `if` or `for`"):
        charli.loads('if 1\n    include "x.charli";\nend;\n')


def test_the_shipped_library():
    assert os.path.isfile(os.path.join(library_dir(), "shapes.charli"))
    k = charli.loads('include "charli:shapes";\naxes(2);\nground(10, 4);\nlathe_torus(2, 0.5, 16);\n')
    assert names(k) == ["cylinder", "cone"] * 3 + ["grid", "lathe"]
    torus = [r for r, _, _ in k.realisation.primitives()][-1]
    assert len(torus.faces) == 12 * 16 and all(len(f) == 4 for f in torus.faces)  # quads, from the lathe
    assert k.to_script().startswith('include "charli:shapes";\n')


def test_round_trip_and_fmt_keep_the_include(tmp_path):
    write(tmp_path, "lib.charli", LIB)
    text = 'var x = 1;\ninclude "lib.charli";\n\ndef y\n    post(x);\nend;\n\ninclude "lib.charli";\ny;\n'
    script = write(tmp_path, "main.charli", text)
    d = read_file(str(script), charli.Registry.default())
    from charli.lang.writer import write as write_script
    from charli.lang.load import read_description

    again = read_description(write_script(d), str(script), charli.Registry.default())
    assert again == d and write_script(again) == write_script(d)
    assert [i.path for i in d.root.includes] == ["lib.charli", "lib.charli"]
    result = CliRunner().invoke(main, ["fmt", str(script)])
    assert result.exit_code == 0 and result.output.count('include "lib.charli";') == 2
    assert "def post" not in result.output


def test_cli_include_dir(tmp_path):
    write(tmp_path / "lib", "parts.charli", "def part cube(1); end;\n")
    script = write(tmp_path, "main.charli", 'include "parts.charli";\npart;\n')
    runner = CliRunner()
    assert runner.invoke(main, ["check", str(script)]).exit_code == 1
    ok = runner.invoke(main, ["check", "--include-dir", str(tmp_path / "lib"), str(script)])
    assert ok.exit_code == 0, ok.output
    listing = runner.invoke(main, ["realise", "--include-dir", str(tmp_path / "lib"), str(script)])
    assert "cube( 1 )" in listing.output


def test_add_script_text_and_path(tmp_path):
    write(tmp_path, "lib.charli", LIB)
    script = write(tmp_path, "main.charli", "def base cone(1); end;\nbase;\n")
    k = charli.load(script)
    k.add_script("def extra base translatey(2); end;\nextra;\n")  # may use the script's models
    k.goto_frame(0)
    assert names(k) == ["cone", "cone"]
    assert k.to_script() == "def base\n    cone(1);\nend;\n\ndef extra\n    base translatey(2);\nend;\n\nbase;\nextra;\n"
    k.add_script(tmp_path / "lib.charli")
    k.goto_frame(0)
    assert names(k) == ["cone", "cone", "sphere"]
    assert k.to_script().endswith('extra;\ninclude "lib.charli";\n')
    k.undo()
    k.undo()
    k.goto_frame(0)
    assert names(k) == ["cone"] and k.to_script() == "def base\n    cone(1);\nend;\n\nbase;\n"
    with pytest.raises(charli.CharliNameError, match="already declared"):
        k.add_script("def base sphere(1); end;")


def test_the_studio_outline_shows_included_definitions_read_only_or_editable(tmp_path):
    from charli.studio.session import Session
    from charli.studio.view import SceneView

    write(tmp_path, "lib.charli", LIB)
    write(tmp_path / "far", "far.charli", "def far_away cube(1); end;\n")
    script = write(tmp_path, "main.charli", 'include "lib.charli";\ninclude "far/far.charli";\ndef own post(1); end;\nown;\n')
    view = SceneView(str(script))
    assert view.load(script.read_text()) == []
    outline = {e["name"]: e for e in view.outline()}
    assert "file" not in outline["own"]
    post = outline["post"]
    assert post["file"] == str(tmp_path / "lib.charli")
    assert LIB[post["fileFrom"]:].startswith("def post")   # its span in the included file's text
    text = script.read_text()
    assert text[post["from"]:post["to"]] == 'include "lib.charli"'  # in the editor: the include
    shown = view.included(post["file"], Session(script))
    assert shown["text"] == LIB and shown["editable"] is False   # read-only without --allow-dir
    assert view.included(post["file"], Session(script, allow_dir=True))["editable"] is True
    far = view.included(outline["far_away"]["file"], Session(script, allow_dir=True))
    assert far["editable"] is False                            # not beside the script: read-only
    with pytest.raises(charli.CharliError, match="not a file this script includes"):
        view.included(str(script), Session(script))


@given(scripts(), st.integers(0, 60))
@hsettings(max_examples=40, suppress_health_check=[HealthCheck.function_scoped_fixture])
def test_a_script_included_realises_as_the_script_itself(tmp_path, text, frame):
    """Any script placed whole in a file and included realises record for record as itself, and
    the including script is written as its include alone."""
    folder = tmp_path / f"s{abs(hash(text)) % 10 ** 9}"
    folder.mkdir(exist_ok=True)
    (folder / "lib.charli").write_text(text)
    main_file = write(folder, "main.charli", 'include "lib.charli";\n')
    alone, included = charli.loads(text), charli.load(main_file)
    assert included.goto_frame(frame).listing() == alone.goto_frame(frame).listing()
    assert included.to_script() == 'include "lib.charli";\n'


def test_resolving_a_tree_alone_places_errors_in_the_included_file(tmp_path):
    """A caller that parses and resolves itself (the language server's checker) gets included files'
    errors at their own file, line and column too."""
    from charli.errors import Source
    from charli.kernel.registry import Registry
    from charli.lang.parser import parse
    from charli.lang.resolve import resolve

    write(tmp_path, "bad.charli", "def q\n    cube(1) rotatq(3);\nend;\n")
    source = Source.of('include "bad.charli";\nq;\n', str(tmp_path / "main.charli"))
    errors: list = []
    resolve(parse(source, errors), source, Registry.default(), errors)
    assert [(e.file, e.line, e.column) for e in errors] == [(str(tmp_path / "bad.charli"), 2, 13)]
