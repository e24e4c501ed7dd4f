"""Test settings: Hypothesis profiles ("dev" by default, "ci" in .ci/run), the `--update-goldens` flag
and the `golden` fixture that compares a text with its golden file, and the `slow` marker."""

import os
from pathlib import Path

import pytest
from hypothesis import HealthCheck, settings

settings.register_profile("dev", max_examples=100, deadline=None)
settings.register_profile("ci", max_examples=200, deadline=None,
                          suppress_health_check=[HealthCheck.too_slow])
settings.load_profile(os.environ.get("HYPOTHESIS_PROFILE", "dev"))


def pytest_addoption(parser):
    parser.addoption("--update-goldens", action="store_true", default=False,
                     help="rewrite golden files from the current output (review the diff)")


def pytest_configure(config):
    config.addinivalue_line("markers", "slow: over ~2 s (farm, browser, POV-Ray, video...); "
                                       "deselect with -m 'not slow' for a quick loop")


@pytest.fixture
def golden(request):
    """`golden(path, text)` asserts that `text` is the content of the golden file `path`. A missing
    golden fails; `--update-goldens` writes it (and every other) from `text` instead."""
    update = request.config.getoption("--update-goldens")

    def check(path: Path, text: str) -> None:
        path = Path(path)
        if update:
            path.write_text(text)
            return
        assert path.exists(), f"golden {path} is missing: run pytest with --update-goldens and review it"
        assert text == path.read_text()
    return check


# The tests over ~2 s (measured with --durations): whole modules, and single tests by name. Kept in
# one table rather than a marker in each module, so that `pytest -m "not slow"` (the quick loop,
# under a minute) and `make test` (everything) are decided in one place.
SLOW_MODULES = {
    "fuzz/test_fuzz.py",                   # the fuzzer's slice: 2,000 cases in child processes
    "render/test_farm.py",                 # a Dask cluster of worker processes
    "render/test_render_pov.py",           # POV-Ray
    "render/test_render_video.py",         # video encoding
    "export/test_real_tools.py",           # POV-Ray and the USD / glTF tools on the exports
    "studio/test_browser.py",              # Chromium
    "studio/test_browser_edits.py",
    "studio/test_frontend.py",             # npm: the page's unit tests and a build
    "notebook/test_jupyterlab.py",         # JupyterLab in Chromium
    "notebook/test_notebook.py",           # IPython kernels
    "lsp/test_lsp_server.py",              # the language server over stdio
}
SLOW_TESTS = {
    "reference/test_docs.py::test_site_builds_strictly",            # mkdocs build
    "export/test_export_pov.py::test_povray_renders_the_export",    # POV-Ray
    "export/test_export_pov.py::test_povray_shows_the_colour_where_the_camera_sees_it",
    "render/test_render_cli.py::test_render_mp4_of_the_whole_animation",   # video
    "render/test_render_cli.py::test_png_sequence_and_gif_and_poster",
}


def pytest_collection_modifyitems(config, items):
    tests = Path(__file__).resolve().parent
    for item in items:
        module = Path(str(item.fspath)).resolve().relative_to(tests).as_posix()
        if module in SLOW_MODULES or f"{module}::{item.originalname}" in SLOW_TESTS:
            item.add_marker(pytest.mark.slow)
