"""The sets' broad phase (gpuobjects/primitives/set_index.py): through the index, every ray's
``t``, normal and member are the brute force's to the bit (np.array_equal), ties included,
for random sets and rays: perspective and orthographic bundles, the eye inside the set and
inside members, a near plane through members, incoherent rays, identical members."""

from __future__ import annotations

import contextlib
import tracemalloc
from dataclasses import replace

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st

from gpuobjects import CylinderSet, SphereSet, load_scene, render_reference
from gpuobjects.primitives import set_index
from gpuobjects.primitives.ellipsoids import EllipsoidSet
from gpuobjects.resources import scene_dir
from support.scenes import Camera, scene


@contextlib.contextmanager
def minimum(count):
    """Sets of ``count`` members or more go through the index (the default: MIN_MEMBERS)."""
    before = set_index.MIN_MEMBERS
    set_index.MIN_MEMBERS = dict.fromkeys(before, count)
    try:
        yield
    finally:
        set_index.MIN_MEMBERS = before


def _members(rng, n, spread):
    centers = rng.uniform(-1.0, 1.0, (n, 3)) * spread
    radii = rng.uniform(0.02, 0.3, n) * np.where(rng.random(n) < 0.05, 5.0, 1.0)
    twins = rng.random(n) < 0.1                      # identical to an earlier member: a tie on every ray
    for i in np.flatnonzero(twins):
        j = int(rng.integers(0, max(i, 1)))
        centers[i], radii[i] = centers[j], radii[j]
    return centers, radii


def _rays(rng, kind, centers, radii, count):
    """(origins, dirs, t_min, t_max) of one kind of bundle."""
    if kind == "perspective":
        eye = rng.uniform(-1.0, 1.0, 3) * rng.choice([0.5, 3.0])          # inside the set or outside
        target = rng.uniform(-0.3, 0.3, 3)
        fwd = (target - eye) / np.linalg.norm(target - eye)
        side = np.cross(fwd, [0.0, 1.0, 0.0] if abs(fwd[1]) < 0.9 else [1.0, 0.0, 0.0])
        side /= np.linalg.norm(side)
        up = np.cross(side, fwd)
        u, v = rng.uniform(-0.6, 0.6, (2, count))
        dirs = fwd + u[:, None] * side + v[:, None] * up
        dirs /= np.linalg.norm(dirs, axis=1, keepdims=True)
        origins = np.tile(eye, (count, 1))
        near = rng.choice([1e-3, 0.5, 1.5])                               # a near plane through members
        cos = dirs @ fwd
        return origins, dirs, near / cos, np.full(count, 10.0) / cos
    if kind == "orthographic":
        d = rng.normal(size=3)
        d /= np.linalg.norm(d)
        side = np.cross(d, [0.0, 1.0, 0.0] if abs(d[1]) < 0.9 else [1.0, 0.0, 0.0])
        side /= np.linalg.norm(side)
        up = np.cross(side, d)
        u, v = rng.uniform(-1.2, 1.2, (2, count))
        origins = -3.0 * d + u[:, None] * side + v[:, None] * up
        return origins, np.tile(d, (count, 1)), np.full(count, rng.choice([0.1, 2.5])), np.full(count, np.inf)
    if kind == "inside members":                                         # each ray starts at a centre
        pick = rng.integers(0, len(centers), count)
        origins = centers[pick] + rng.uniform(-0.5, 0.5, (count, 3)) * radii[pick, None]
    else:                                                                # incoherent rays
        origins = rng.uniform(-2.0, 2.0, (count, 3))
    dirs = rng.normal(size=(count, 3))
    dirs /= np.linalg.norm(dirs, axis=1, keepdims=True)
    return origins, dirs, np.full(count, rng.choice([0.0, 1e-4])), np.full(count, rng.choice([np.inf, 1.0]))


def _sets(rng, centers, radii):
    axes = radii[:, None] * rng.uniform(0.3, 1.0, (len(radii), 3))
    q = rng.normal(size=(len(radii), 4))
    tips = rng.normal(size=(len(radii), 3))
    tips *= (radii * rng.uniform(0.5, 3.0, len(radii)))[:, None] / np.linalg.norm(tips, axis=1, keepdims=True)
    return (SphereSet(centers, radii), EllipsoidSet(centers, axes, q),
            CylinderSet(centers - tips, centers + tips, 0.3 * radii, capped=bool(rng.random() < 0.7)))


def _same(a, b):
    t, n, i = a
    t0, n0, i0 = b
    return np.array_equal(t, t0) and np.array_equal(n, n0, equal_nan=True) and np.array_equal(i, i0)


@settings(max_examples=20, deadline=None)
@given(seed=st.integers(0, 2**31 - 1), n=st.integers(1, 300),
       kind=st.sampled_from(["perspective", "orthographic", "inside members", "incoherent"]),
       spread=st.sampled_from([0.3, 1.0, 1e-3]))
def test_the_index_returns_the_brute_forces_hits(seed, n, kind, spread):
    """Would catch: a candidate list that misses a member some ray hits (a pad too small, a
    cone's sign wrong, a near plane or an eye inside taken for a forward-only ray), a tie won
    by another member than the lowest index, a row selection that differs from the brute
    force's (its BLAS casts on a different batch of rays), a value from another code path."""
    rng = np.random.default_rng(seed)
    centers, radii = _members(rng, n, spread)
    origins, dirs, t_min, t_max = _rays(rng, kind, centers, radii, int(rng.integers(1, 400)))
    with minimum(1):
        for obj in _sets(rng, centers, radii):
            indexed = obj.first_hit_index(origins, dirs, t_min, t_max)
            assert obj.__dict__.get("_set_index") is not None, "the index was not taken"
            assert _same(indexed, obj.first_hit_index_brute(origins, dirs, t_min, t_max)), obj.TYPE


def test_rays_the_index_cannot_bound_take_the_brute_force():
    """Would catch: the index run on rays it does not bound (a NaN ray, strided components)
    or taking a zero direction for a bounded one: such calls give the brute force's numbers."""
    rng = np.random.default_rng(5)
    centers, radii = _members(rng, 200, 1.0)
    origins, dirs, t_min, t_max = _rays(rng, "perspective", centers, radii, 300)
    wide = np.zeros((300, 6))
    wide[:, ::2] = dirs
    nan = origins.copy()
    nan[7] = np.nan
    zero = dirs.copy()
    zero[3] = 0.0                       # bounded by nothing: its cone takes every member
    with minimum(1):
        for obj in _sets(rng, centers, radii):
            with np.errstate(invalid="ignore", divide="ignore"):
                assert _same(obj.first_hit_index(origins, zero, t_min, t_max),
                             obj.first_hit_index_brute(origins, zero, t_min, t_max))
            assert _same(obj.first_hit_index(origins, wide[:, ::2], t_min, t_max),
                         obj.first_hit_index_brute(origins, wide[:, ::2], t_min, t_max))
            assert _same(obj.first_hit_index(nan, dirs, t_min, t_max),
                         obj.first_hit_index_brute(nan, dirs, t_min, t_max))


def _frames_equal(a, b):
    return all(np.array_equal(getattr(a, k), getattr(b, k), equal_nan=True)
               for k in ("color", "depth", "object_id", "normal"))


def test_a_molecules_reference_frame_is_the_brute_forces():
    """The adenylate kinase (atoms and bonds, shadows, colours by atom and bond half) at 24 x 24:
    the frame through the index is the brute force's, every channel. Would catch: a part's
    ``instance_albedo`` or shadow rays taking another member than the brute force."""
    sc = load_scene(scene_dir() / "molecule_ball_and_stick.toml")
    sc = replace(sc, camera=replace(sc.camera, resolution=(24, 24)))
    indexed = render_reference(sc)
    with minimum(10**12):
        brute = render_reference(sc)
    assert _frames_equal(indexed, brute)


def test_a_million_spheres_twin_frame_stays_small():
    """A million spheres' twin frame at 64 x 64 (through the index) allocates well under a
    gigabyte at its peak (the brute force held 64 spheres x every ray per step). Would catch:
    a candidate list or a block array that grows with the set times the rays."""
    rng = np.random.default_rng(3)
    centers = rng.uniform(-1.0, 1.0, (10**6, 3))
    spheres = SphereSet(centers, np.full(10**6, 0.004))
    cam = Camera(eye=[0.3, 0.2, 3.5], target=[0, 0, 0], fov_y=40, near=0.1, far=10, resolution=(64, 64))
    tracemalloc.start()
    try:
        frame = render_reference(scene(cam, spheres))
        peak = tracemalloc.get_traced_memory()[1]
    finally:
        tracemalloc.stop()
    assert frame.coverage.mean() > 0.5
    assert peak < 512 * 2**20, f"{peak / 2**20:.0f} MiB"
