"""Shared fixtures: one headless GL context per session (moderngl's own test
layout), helpers comparing a GL frame with the float64 twin."""

from __future__ import annotations

import os

import numpy as np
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


def erode(mask: np.ndarray, pixels: int) -> np.ndarray:
    """Pixels of ``mask`` whose (2p+1)^2 neighbourhood lies wholly in ``mask``."""
    out = mask.copy()
    h, w = mask.shape
    padded = np.pad(mask, pixels, constant_values=False)
    for di in range(-pixels, pixels + 1):
        for dj in range(-pixels, pixels + 1):
            out &= padded[pixels + di:pixels + di + h, pixels + dj:pixels + dj + w]
    return out


def interior(ids: np.ndarray, pixels: int = 1) -> np.ndarray:
    """Pixels at least ``pixels`` away from any change of visible object (silhouettes, occlusion edges)."""
    out = np.zeros(ids.shape, dtype=bool)
    for k in np.unique(ids):
        if k > 0:
            out |= erode(ids == k, pixels)
    return out


def relative_depth_error(frame, ref, mask):
    return np.abs(frame.depth[mask] - ref.depth[mask]) / ref.depth[mask]


def normal_error_deg(frame, ref, mask):
    a = frame.normal[mask].astype(np.float64)
    a /= np.linalg.norm(a, axis=-1, keepdims=True)
    cos = np.clip(np.einsum("rk,rk->r", a, ref.normal[mask]), -1.0, 1.0)
    return np.degrees(np.arccos(cos))
