"""The page's own code: its unit tests under Node's test runner (frontend/test/), and the built page
(charli/studio/static/, committed so that pip install needs no npm) being what the sources make."""

import os
import subprocess

from charli.studio.server import STATIC

from studio_node import FRONTEND, node_or_skip


def test_the_pages_pure_modules_pass_their_unit_tests():
    """`node --test` over frontend/test/: batches, layers, the collab rebase, highlights, requests, cues."""
    node = node_or_skip()
    r = subprocess.run([node, "--test", "test/"], cwd=FRONTEND, capture_output=True, text=True, timeout=300)
    assert r.returncode == 0, r.stdout[-6000:] + r.stderr[-2000:]
    assert "# fail 0" in r.stdout and "# pass 0" not in r.stdout


def test_the_built_page_is_what_npm_run_build_makes_from_frontend(tmp_path):
    """A fresh build (the same esbuild, the same packages by package-lock.json) byte for byte as committed:
    after changing frontend/, run `make studio-assets`. The source map ships with the page."""
    node = node_or_skip()
    out = tmp_path / "static"
    r = subprocess.run([node, "build.mjs"], cwd=FRONTEND, capture_output=True, text=True, timeout=300,
                       env={**os.environ, "CHARLI_STATIC_OUT": str(out)})
    assert r.returncode == 0, r.stderr
    built = sorted(os.listdir(out))
    assert "app.js.map" in built
    committed = sorted(n for n in os.listdir(STATIC) if not n.startswith("."))
    assert built == committed, f"static/ holds {committed}, a build makes {built}: run make studio-assets"
    for name in built:
        with open(out / name, "rb") as a, open(os.path.join(STATIC, name), "rb") as b:
            assert a.read() == b.read(), f"static/{name} is not what frontend/ builds: run make studio-assets"


def test_the_copied_files_match_their_sources():
    """Without Node: the files the build copies (the page, its styles, the icon) are their sources'."""
    for built, source in (("index.html", "index.html"), ("app.css", "style.css"), ("favicon.svg", "favicon.svg")):
        with open(os.path.join(STATIC, built), "rb") as a, open(os.path.join(FRONTEND, source), "rb") as b:
            assert a.read() == b.read(), f"{built} differs from frontend/{source}: run make studio-assets"
    with open(os.path.join(STATIC, "app.js"), "rb") as f:
        assert f.read().rstrip().endswith(b"//# sourceMappingURL=app.js.map")
