"""The torus (gpuobjects/primitives/torus.py, shaders/primitives/torus.glsl) at the
places a quartic goes wrong: the twin against a dense march of its own inside test,
a thin tube never stepped over, and GL against the twin through the hole at grazing
angles, with the eye inside the tube and inside the hole, as a CSG leaf."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from support.frames import check_against_twin, raster_band
from support.tolerances import EDGE_BAND_PX
from gpuobjects import render_reference
from gpuobjects.reference import unstable_pixels
from support.scenes import RED, Camera, scene, error_of
from gpuobjects.primitives import Box, Csg, Torus
from gpuobjects.primitives.csg_tree import parse_tree


def _unit(v):
    v = np.asarray(v, dtype=np.float64)
    return v / np.linalg.norm(v)


def _rays_at_core(torus, rng, n):
    """Rays from random directions (2 to 6 sizes away) through random points of the core circle."""
    e1 = np.cross(torus.axis, [1.0, 0.0, 0.0] if abs(torus.axis[0]) < 0.9 else [0.0, 1.0, 0.0])
    e1 /= np.linalg.norm(e1)
    e2 = np.cross(torus.axis, e1)
    phi = rng.uniform(0, 2 * np.pi, n)
    core = torus.center + torus.major_radius * (np.cos(phi)[:, None] * e1 + np.sin(phi)[:, None] * e2)
    u = rng.normal(size=(n, 3))
    u /= np.linalg.norm(u, axis=1, keepdims=True)
    origins = core + torus.major_radius * rng.uniform(2, 6, (n, 1)) * u
    d = core - origins
    return origins, d / np.linalg.norm(d, axis=1, keepdims=True)


@settings(max_examples=40, deadline=None)
@given(log_ratio=st.floats(-4.0, -0.05), seed=st.integers(0, 2 ** 31), log_scale=st.floats(-5.0, 5.0))
def test_twin_never_steps_over_a_thin_tube(log_ratio, seed, log_scale):
    """A line through the core circle is inside the solid there, so it crosses the tube at
    least twice, whatever the ratio minor / major (down to 1e-4)."""
    rng = np.random.default_rng(seed)
    s = 10.0 ** log_scale
    torus = Torus.make(s * rng.normal(size=3), rng.normal(size=3), s, s * 10.0 ** log_ratio)
    o, d = _rays_at_core(torus, rng, 64)
    t, n = torus.hits(o, d)
    count = np.isfinite(t).sum(axis=1)
    assert np.all(count >= 2) and np.all(count % 2 == 0)
    p = o[:, None, :] + np.where(np.isfinite(t), t, 0.0)[..., None] * d[:, None, :]
    hit = np.isfinite(t)
    assert np.all(torus.distance(p[hit]) <= 1e-12 * s * 8)


def test_twin_agrees_with_a_dense_march():
    """Every crossing of 120 random lines equals a 2e-4 march of ``contains`` (4 roots included)."""
    rng = np.random.default_rng(5)
    torus = Torus.make([0.3, -0.2, 0.1], [0.2, 0.3, 1.0], 1.0, 0.3)
    u = rng.normal(size=(120, 3))
    o = torus.center + 4.0 * u / np.linalg.norm(u, axis=1, keepdims=True)
    d = torus.center + rng.uniform(-1.2, 1.2, (120, 3)) - o
    d /= np.linalg.norm(d, axis=1, keepdims=True)
    t, _ = torus.hits(o, d)
    ts = np.arange(-0.5, 6.0, 2e-4)
    inside = torus.contains((o[:, None, :] + ts[None, :, None] * d[:, None, :]).reshape(-1, 3)).reshape(len(o), -1)
    fours = 0
    for i in range(len(o)):
        ref = ts[np.nonzero(inside[i, 1:] != inside[i, :-1])[0]]
        got = t[i][np.isfinite(t[i])]
        assert len(ref) == len(got) and np.all(np.abs(ref - got) <= 4e-4), (i, ref, got)
        fours += len(got) == 4
    assert fours >= 2


def test_spindle_and_horn_tori_are_refused():
    base = '[camera]\neye = [0, 0, 5]\ntarget = [0, 0, 0]\n[[object]]\ntype = "torus"\ncenter = [0, 0, 0]\n'
    err = error_of(base + "major_radius = 1.0\nminor_radius = 1.0\n")
    assert err.key == "minor_radius" and "object[0]" in str(err) and "horn" in err.message
    err = error_of(base + "major_radius = 1.0\nminor_radius = 0.3\naxis = [0, 0, 0]\n")
    assert err.key == "axis"


TORUS = Torus.make([0.0, 0.0, 0.0], _unit([0.1, 1.0, 0.2]), 1.0, 0.35, RED)


@pytest.mark.gl
@pytest.mark.parametrize("projection", ["perspective", "orthographic"])
def test_grazing_rays_through_the_hole(renderer, projection):
    """Edge-on, 3 degrees above the torus's plane: rays graze the inner tube on both
    sides of the hole and some pass through it between four crossings."""
    a = TORUS.axis
    side = _unit(np.cross(a, [1.0, 0.0, 0.0]))
    eye = 5.0 * (np.cos(np.radians(3.0)) * side + np.sin(np.radians(3.0)) * a)
    cam = Camera(eye=eye, target=[0.0, 0.0, 0.0], up=a, projection=projection, fov_y=30.0, view_height=2.9,
                 resolution=(96, 64))
    frame, ref, mask = check_against_twin(renderer, scene(cam, TORUS), min_pixels=300)
    from gpuobjects.primitives.torus import torus_hits

    o, d = cam.world_rays()
    t, _ = torus_hits(o.reshape(-1, 3), d.reshape(-1, 3), TORUS.center, TORUS.axis, 1.0, 0.35)
    assert (np.isfinite(t).sum(axis=1) == 4).sum() > 20        # the views see through the hole


@pytest.mark.gl
@pytest.mark.parametrize("where", ["tube", "hole"])
def test_eye_inside_the_tube_and_inside_the_hole(renderer, where):
    a = TORUS.axis
    e1 = _unit(np.cross(a, [1.0, 0.0, 0.0]))
    e2 = np.cross(a, e1)
    if where == "tube":                 # on the core circle, looking along it
        eye, target = 1.0 * e1, 1.0 * e1 + e2 + 0.1 * a
    else:                               # at the centre, looking at the inner wall
        eye, target = 0.05 * a, e1 + 0.2 * e2 - 0.15 * a
    cam = Camera(eye=eye, target=target, up=a, fov_y=70.0, near=0.01, resolution=(80, 64))
    frame, ref, mask = check_against_twin(renderer, scene(cam, TORUS), min_pixels=1000)
    assert frame.coverage.mean() > 0.5


@pytest.mark.gl
def test_thin_torus_is_never_missed(renderer):
    """minor = 1e-3 major, seen close (the tube a dozen pixels wide) and whole (under a pixel):
    every pixel the twin covers off the band, GL covers."""
    thin = Torus.make([0.0, 0.0, 0.0], _unit([0.2, 1.0, 0.1]), 1.0, 1e-3, RED)
    e1 = thin.interior_point()
    close = Camera(eye=e1 + 0.03 * thin.axis + 0.01 * np.cross(thin.axis, e1), target=e1, up=e1, fov_y=20.0,
                   near=1e-3, resolution=(64, 64))
    check_against_twin(renderer, scene(close, thin), min_pixels=150)
    whole = Camera(eye=4.0 * thin.axis + 1.0 * e1, target=[0.0, 0.0, 0.0], fov_y=40.0, resolution=(256, 256))
    sc = scene(whole, thin)
    frame, ref = renderer.render(sc), render_reference(sc)
    unstable = unstable_pixels(sc, eps_px=EDGE_BAND_PX, raster_eps_px=raster_band(renderer))
    covered = (ref.object_id > 0) & ~unstable
    assert covered.sum() > 50 and np.all(frame.object_id[covered] == 1)
    assert not np.any((frame.object_id > 0) & (ref.object_id == 0) & ~unstable)


@pytest.mark.gl
def test_torus_as_a_csg_leaf(renderer):
    """difference(torus, box): a bite out of the ring, against the twin."""
    box = Box([0.9, 0.0, 0.0], [0.5, 0.6, 0.6], np.eye(3), RED)
    csg = Csg((TORUS, box), ("ring", "bite"), parse_tree("difference(ring, bite)"))
    cam = Camera(eye=[1.5, 2.5, 2.8], target=[0.0, 0.0, 0.0], fov_y=45.0, resolution=(96, 80))
    frame, ref, mask = check_against_twin(renderer, scene(cam, csg), min_pixels=500)
