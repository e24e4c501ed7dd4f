"""One keyword list (the lexer's) feeds the editors' grammar and the studio's highlighter, and the TextMate
grammar tokenises the corpus as the lexer does (vscode-textmate on vscode-oniguruma, as VS Code runs it)."""

import json
import shutil
import subprocess
import zipfile
from pathlib import Path

import pytest

from charli.errors import Source
from charli.kernel.registry import Registry
from charli.lang.lexer import KEYWORDS, NAME, NUMBER, STRING, tokenize
from charli.reference import grammar

ROOT = Path(__file__).resolve().parents[2]
VSCODE = ROOT / "editors" / "vscode"
CORPUS = sorted((ROOT / "tests" / "corpus").glob("*/*.charli"))


def test_generated_files_are_up_to_date():
    assert grammar.stale() == [], "run python -m charli.reference.grammar"


def test_the_studio_reads_the_generated_keywords():
    mode = (ROOT / "frontend" / "src" / "charli-mode.js").read_text()
    assert 'from "./keywords.json"' in mode and '"def", "end"' not in mode
    assert json.loads((ROOT / "frontend" / "src" / "keywords.json").read_text())["keywords"] == sorted(KEYWORDS)
    groups = grammar.keyword_groups()
    assert sorted(w for g in groups.values() for w in g) == sorted(KEYWORDS)


@pytest.fixture(scope="module")
def npm_packages():
    if shutil.which("node") is None or shutil.which("npm") is None:
        pytest.skip("node and npm are needed for the extension's tests")
    if not (VSCODE / "node_modules" / "vscode-textmate").is_dir():
        subprocess.run(["npm", "ci", "--no-audit", "--no-fund"], cwd=VSCODE, check=True, capture_output=True)
    return VSCODE


def _scopes(npm_packages, files):
    out = subprocess.run(["node", "test/tokenize.mjs", *map(str, files)], cwd=npm_packages, check=True,
                         capture_output=True, text=True).stdout
    return {str(Path(f["file"]).resolve()): f["lines"] for f in json.loads(out)}


def _scope_at(lines, line: int, column: int) -> str:
    for t in lines[line]:
        if t["start"] <= column < t["end"]:
            return t["scopes"][-1]
    raise AssertionError(f"no token at {line}:{column}")


def test_the_grammar_tokenises_the_corpus_as_the_lexer(npm_packages):
    reg = Registry.default(plugins=False)
    shipped = set(reg.statement_names()) | set(reg.builtins) | set(reg.interpolations) | set(reg.controllers)
    valid = [p for p in CORPUS if p.parent.name == "valid"]
    assert len(valid) >= 10
    scopes = _scopes(npm_packages, CORPUS)
    checked = 0
    for path in valid:
        source = Source.of(path.read_text(), str(path))
        tokens = tokenize(source)
        for kind, text, start in zip(tokens.kinds, tokens.texts, tokens.starts):
            if kind == "EOF":
                continue
            line, col = source.position(start)
            scope = _scope_at(scopes[str(path)], line - 1, col - 1)
            where = f"{path.name}:{line}:{col} {text!r} -> {scope}"
            if kind in KEYWORDS:
                assert scope.startswith("keyword."), where
            elif kind == NUMBER:
                assert scope.startswith("constant.numeric."), where
            elif kind == STRING:
                assert scope.startswith("string.quoted."), where
            elif kind == NAME and text in shipped:
                assert scope.startswith(("support.", "entity.name.", "variable.other.controller")), where
            elif kind == NAME:
                assert scope.startswith(("variable.", "entity.name.")), where
            checked += 1
        for c in tokens.comments:
            line, col = source.position(c.start)
            assert _scope_at(scopes[str(path)], line - 1, col - 1).startswith("comment."), (path.name, line)
    assert checked > 500
    for path in CORPUS:  # the invalid scripts too: every line tokenised, nothing lost
        assert len(scopes[str(path)]) == path.read_text().count("\n") + 1


def test_package_script_builds_the_vsix(npm_packages, tmp_path):
    import os
    import sys

    run = subprocess.run(["./package.sh"], cwd=VSCODE, capture_output=True, text=True, timeout=600,
                         env={**os.environ, "PYTHON": sys.executable})
    assert run.returncode == 0, run.stdout + run.stderr
    with zipfile.ZipFile(VSCODE / "charli.vsix") as z:
        names = set(z.namelist())
        manifest = json.loads(z.read("extension/package.json"))
    assert {"extension/extension.js", "extension/syntaxes/charli.tmLanguage.json",
            "extension/language-configuration.json"} <= names
    assert any(n.startswith("extension/node_modules/vscode-languageclient/") for n in names)
    assert not any("vscode-textmate" in n for n in names)
    assert manifest["contributes"]["languages"][0]["extensions"] == [".charli"]
