"""The docs site builds with --strict (a broken link or anchor fails), and every Charli example in the
guides runs."""

import re
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

import charli

ROOT = Path(__file__).resolve().parents[2]
GUIDES = sorted((ROOT / "docs").glob("*.md"))
BLOCK = re.compile(r"```charli\n(.*?)```", re.S)


def _blocks(path: Path):
    text = path.read_text(encoding="utf-8")
    for m in BLOCK.finditer(text):
        yield f"{path.name}:{text[:m.start()].count(chr(10)) + 1}", m.group(1)


EXAMPLES = [b for path in GUIDES for b in _blocks(path)]


def test_the_guides_have_examples():
    assert {"language.md", "index.md", "motion.md"} <= {where.split(":")[0] for where, _ in EXAMPLES}


@pytest.mark.parametrize("where,source", EXAMPLES, ids=[w for w, _ in EXAMPLES])
def test_guide_example_runs(where, source):
    k = charli.loads(source, filename=str(ROOT / "docs" / where.split(":")[0]))
    assert len(list(k.goto_frame(0))) > 0
    k.goto_frame(30)


@pytest.mark.parametrize("where,source", list(_blocks(ROOT / "README.md")), ids=lambda x: x if ":" in str(x) else "")
def test_readme_charli_blocks_load(where, source):
    charli.loads(source, filename=str(ROOT / "README.md"))


def test_language_chapter_names_the_lexers_keywords():
    from charli.lang.lexer import KEYWORDS

    text = (ROOT / "docs" / "language.md").read_text()
    line = next(l for l in text.splitlines() if l.strip().startswith("`def end"))
    assert set(line.strip().strip("`").split()) == set(KEYWORDS)


@pytest.mark.skipif(shutil.which("mkdocs", path=str(Path(sys.executable).parent)) is None,
                    reason="mkdocs is in the docs extra")
def test_site_builds_strictly(tmp_path):
    out = subprocess.run([str(Path(sys.executable).parent / "mkdocs"), "build", "--strict", "-q",
                          "-d", str(tmp_path / "site")], cwd=ROOT, capture_output=True, text=True,
                         env={"NO_MKDOCS_2_WARNING": "1", "PATH": "/usr/bin:/bin"})
    assert out.returncode == 0, out.stderr
    page = (tmp_path / "site" / "reference" / "primitives" / "index.html").read_text()
    assert 'id="blob"' in page and "blob(c=&lt;0, 0, 0&gt;, radius=1, strength=1)" in page
    assert (tmp_path / "site" / "gallery" / "index.html").exists()
    assert (tmp_path / "site" / "language" / "index.html").exists()
