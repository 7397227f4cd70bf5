"""Fixtures and options: one headless GL context per session (moderngl's own
test layout). Helpers the tests share are in ``tests/support/``."""

from __future__ import annotations

import os

import pytest


def pytest_addoption(parser):
    parser.addoption("--run-slow", action="store_true", help="run long stress and fuzz tests")
    parser.addoption("--regen-golden", action="store_true", help="rewrite the golden PNGs in tests/golden/")
    parser.addoption("--fuzz-cases", type=int, default=None,
                     help="cases per fuzz test, random (default: 200, the same every run)")


def pytest_collection_modifyitems(config, items):
    if config.getoption("--run-slow"):
        return
    skip = pytest.mark.skip(reason="long run: pass --run-slow")
    for item in items:
        if "slow" in item.keywords:
            item.add_marker(skip)


@pytest.fixture(scope="session")
def renderer():
    """The session's renderer on the headless EGL context.

    Without a context the GL tests are skipped with the reason, unless
    GPUOBJECTS_REQUIRE_GL=1 (set by .ci/run), where that is a failure.
    """
    from gpuobjects.errors import GLContextError
    from gpuobjects.gl.renderer import Renderer

    try:
        r = Renderer()
    except GLContextError as exc:
        if os.environ.get("GPUOBJECTS_REQUIRE_GL") == "1":
            raise
        pytest.skip(f"no OpenGL context: {exc}")
    yield r
    r.release()


@pytest.fixture(scope="session")
def fallback_renderer(renderer):
    """Same context, depth written by every pass (the no-glClipControl path)."""
    from gpuobjects.gl.renderer import Renderer

    r = Renderer(renderer.ctx, depth_mode="frag_depth")
    yield r
    r.release()
