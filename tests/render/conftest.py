"""The render tests' gl renderer: skipped only where no EGL context can be made (failed on CI)."""

import functools
import os

import pytest

from charli.errors import CharliError


@functools.lru_cache(maxsize=1)
def _gl_problem():
    from charli.render.gl import create_context

    try:
        ctx = create_context()
    except CharliError as err:
        return str(err)
    ctx.release()
    return None


@pytest.fixture
def gl():
    """A factory of gl renderers, closed after the test; skips when no OpenGL context can be made
    (on CI, where .ci/run installs EGL and Mesa, that is a failure instead)."""
    problem = _gl_problem()
    if problem is not None:
        if os.environ.get("CI"):
            pytest.fail(f"no OpenGL context on CI: {problem}")
        pytest.skip(f"no OpenGL context: {problem}")
    from charli.render.gl import GLRenderer

    made = []

    def make(**options):
        options.setdefault("size", (160, 120))
        # these tests read where things are drawn: the ground's shadows around them (tested in
        # test_look.py) would count as drawn
        options.setdefault("ground", False)
        r = GLRenderer(**options)
        made.append(r)
        return r

    yield make
    for r in made:
        r.close()
