"""Layer 1: the float64 twin and the camera alone (no GL)."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from support.scenes import Camera, plane_mesh
from gpuobjects.primitives.spheres import intersect_spheres

log_magnitude = st.floats(min_value=-6.0, max_value=6.0)
unit = st.floats(min_value=-1.0, max_value=1.0)


def _unit(v):
    v = np.asarray(v, dtype=np.float64)
    n = np.linalg.norm(v)
    return v / n if n > 1e-3 else np.array([0.0, 0.0, 1.0])


@settings(max_examples=300, deadline=None)
@given(log_r=log_magnitude, log_dist=st.floats(0.0, 4.0), d=st.tuples(unit, unit, unit),
       aim=st.tuples(unit, unit, unit), spread=st.floats(0.0, 0.999))
def test_sphere_hits_lie_on_surface_and_are_ordered(log_r, log_dist, d, aim, spread):
    """Both roots lie on the sphere (|f(P)| small against the gradient 2r),
    t0 <= t1, and a ray spawned just past the exit does not hit again."""
    r = 10.0 ** log_r
    center = np.array([0.3, -0.2, 0.1]) * r
    origin = center - _unit(d) * r * 10.0 ** log_dist
    # aim at a point inside the silhouette, `spread` of the way to the rim
    target = center + spread * r * _unit(np.cross(_unit(d), _unit(aim)) + 1e-9)
    direction = (target - origin) / np.linalg.norm(target - origin)
    t0, t1 = intersect_spheres(origin[None], direction[None], center[None], np.array([r]))
    assert np.isfinite(t0[0, 0]) and np.isfinite(t1[0, 0]), "a ray aimed inside the outline must hit"
    assert t0[0, 0] <= t1[0, 0]
    for t in (t0[0, 0], t1[0, 0]):
        p = origin + t * direction
        # |f(P)| / |grad f| = | |p-c|^2 - r^2 | / (2r): distance from the surface
        assert abs(np.linalg.norm(p - center) - r) <= 1e-9 * (r + np.linalg.norm(origin - center))
    # spawn at the exit, offset to the outgoing side by a bound on its rounding error
    exit_point = origin + t1[0, 0] * direction
    normal = (exit_point - center) / r
    spawn = exit_point + normal * 1e-10 * (r + np.abs(exit_point).max() + np.abs(origin).max())
    again = intersect_spheres(spawn[None], direction[None], center[None], np.array([r]))
    assert not (again[0][0, 0] > 0 or again[1][0, 0] > 0), "ray leaving the sphere hit it again"


def test_stable_quadratic_beats_naive_float64_when_far():
    """At distance/size 1e8 the textbook b^2 - 4ac root loses all digits; ours keeps them."""
    r, dist = 1.0, 1e8
    origin = np.array([[0.0, 0.0, dist]])
    direction = np.array([[0.0, 0.0, -1.0]])
    t0, _ = intersect_spheres(origin, direction, np.zeros((1, 3)), np.array([r]))
    assert t0[0, 0] == pytest.approx(dist - r, rel=1e-15)
    # naive: a = 1, b = 2 o.d, c = o.o - r^2, t = (-b - sqrt(b^2 - 4c)) / 2
    b = 2.0 * origin[0] @ direction[0]
    c = origin[0] @ origin[0] - r * r
    naive = (-b - np.sqrt(b * b - 4.0 * c)) / 2.0
    assert abs(naive - (dist - r)) > 0.5 or abs(t0[0, 0] - (dist - r)) < abs(naive - (dist - r))


def test_sphere_miss_and_normals_unit():
    origins = np.zeros((3, 3))
    dirs = np.array([[0.0, 0.0, -1.0], [0.0, 1.0, 0.0], [0.6, 0.0, -0.8]])
    from gpuobjects import Sphere

    s = Sphere.make([0.0, 0.0, -5.0], 1.0)
    t, n, _ = s.first_hit(origins, dirs, np.zeros(3), np.full(3, np.inf))
    assert t[0] == pytest.approx(4.0)
    assert np.isinf(t[1]) and np.isinf(t[2])
    assert np.linalg.norm(n[0]) == pytest.approx(1.0)
    np.testing.assert_allclose(n[0], [0.0, 0.0, 1.0], atol=1e-15)


def test_camera_inside_sphere_sees_far_hit():
    from gpuobjects import Sphere

    s = Sphere.make([0.0, 0.0, 0.0], 2.0)
    t, n, _ = s.first_hit(np.zeros((1, 3)), np.array([[0.0, 0.0, -1.0]]), np.array([0.1]), np.array([100.0]))
    assert t[0] == pytest.approx(2.0)
    np.testing.assert_allclose(n[0], [0.0, 0.0, -1.0], atol=1e-15)   # outward, away from the eye


def test_mesh_twin_plane_depth_is_analytic():
    plane = plane_mesh(size=10.0, height=-1.0)
    cam = Camera(eye=[0.0, 2.0, 6.0], target=[0.0, -1.0, 0.0], resolution=(40, 30))
    o, d = cam.world_rays()
    o, d = o.reshape(-1, 3), d.reshape(-1, 3)
    t, n, g = plane.first_hit(o, d, np.zeros(len(o)), np.full(len(o), 1e9))
    hit = np.isfinite(t)
    assert hit.sum() > 600
    expected = (-1.0 - o[hit, 1]) / d[hit, 1]
    np.testing.assert_allclose(t[hit], expected, rtol=1e-12)
    np.testing.assert_allclose(n[hit], np.tile([0.0, 1.0, 0.0], (hit.sum(), 1)), atol=1e-12)


@pytest.mark.parametrize("projection", ["perspective", "orthographic"])
def test_camera_rays_through_pixel_centres(projection):
    """Pixel (i, j) maps to NDC (2(j+.5)/W - 1, 1 - 2(i+.5)/H), and clip_from_view
    of the point at view depth d projects back there with window depth z(d)."""
    cam = Camera(eye=[1.0, 2.0, 3.0], target=[0.0, 0.5, -1.0], projection=projection, view_height=3.0,
                 fov_y=50.0, near=0.5, far=50.0, resolution=(7, 5))
    o, d = cam.view_rays()
    view_depth = 4.0
    t = view_depth / -d[..., 2]
    p = o + t[..., None] * d
    clip = np.concatenate([p, np.ones(p.shape[:-1] + (1,))], axis=-1) @ cam.clip_from_view().T
    ndc = clip[..., :3] / clip[..., 3:]
    x, y = cam.pixel_ndc()
    np.testing.assert_allclose(ndc[..., 0], x, atol=1e-14)
    np.testing.assert_allclose(ndc[..., 1], y, atol=1e-14)
    assert x[0, 0] == pytest.approx(2 * 0.5 / 7 - 1) and y[0, 0] == pytest.approx(1 - 2 * 0.5 / 5)
    np.testing.assert_allclose(ndc[..., 2], cam.window_depth(view_depth), rtol=1e-14)
    np.testing.assert_allclose(cam.view_depth(cam.window_depth(view_depth)), view_depth, rtol=1e-14)


def test_reversed_z_float32_keeps_relative_precision_at_1e6():
    """near/far = 1e6: window depth n/d in float32 resolves 1e-6 relative steps everywhere."""
    cam = Camera(eye=[0, 0, 0], target=[0, 0, -1], near=1.0, far=1e6)
    d = np.geomspace(1.0, 1e6, 1000)
    z32 = cam.window_depth(d).astype(np.float32)
    back = cam.view_depth(z32.astype(np.float64))
    assert np.max(np.abs(back - d) / d) < 1.2e-7
    z32b = cam.window_depth(d * (1 + 1e-6)).astype(np.float32)
    assert np.all(z32b < z32), "a 1e-6 relative step in depth must change the stored depth"
