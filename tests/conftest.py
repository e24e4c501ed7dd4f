"""Test settings: Hypothesis profiles ("dev" by default, "ci" in .ci/run), the `--update-goldens` flag
and the `golden` fixture that compares a text with its golden file, and the `slow` marker."""

import os
from pathlib import Path

import pytest
from hypothesis import HealthCheck, settings

from slow import SLOW_MODULES, SLOW_TESTS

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


def pytest_collection_modifyitems(config, items):
    tests = Path(__file__).resolve().parent
    for item in items:
        module = Path(str(item.fspath)).resolve().relative_to(tests).as_posix()
        if module in SLOW_MODULES or f"{module}::{item.originalname}" in SLOW_TESTS:
            item.add_marker(pytest.mark.slow)
