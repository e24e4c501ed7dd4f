"""Node for the tests of the page's own code: `node` and the front end's packages (frontend/node_modules,
made by `npm ci`). Where they are missing a test is skipped with the reason, except under
CHARLI_REQUIRE_NODE=1 (CI, whose .ci/run installs both), where it fails."""

from __future__ import annotations

import os
import shutil

import pytest

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
FRONTEND = os.path.join(ROOT, "frontend")


def node_or_skip() -> str:
    """The path of `node`, when it and the front end's packages are there."""
    node = shutil.which("node")
    packages = os.path.join(FRONTEND, "node_modules", "@codemirror", "collab")
    missing = ("no `node` on PATH (Debian's nodejs; .ci/run installs it)" if node is None else
               None if os.path.isdir(packages) else
               "the front end's packages are not installed (make studio-assets, or cd frontend && npm ci)")
    if missing:
        if os.environ.get("CHARLI_REQUIRE_NODE"):
            pytest.fail(missing)
        pytest.skip(missing)
    return node
