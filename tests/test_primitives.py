"""Layer 1 for the analytic primitives: the float64 twins alone (properties
over twelve decades of scale) and the validation of their scene tables."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from gpuobjects import InputError, parse_scene
from support.catalogue import CONVEX, PLANAR, facing, make

CAMERA = '[camera]\neye = [0, 0, 5]\ntarget = [0, 0, 0]\n'


def _rays_at(obj, rng, scale, offset, n=64):
    """Rays from about five sizes away aimed at points around the object's centre."""
    lo, hi = obj.bounds()
    center = 0.5 * (lo + hi)
    d = rng.normal(size=3)
    d /= np.linalg.norm(d)
    if facing(obj) is not None:          # planar: from within about 50 degrees of the normal
        d = facing(obj) + 0.8 * d
        d /= np.linalg.norm(d)
    origins = np.tile(center + 5.0 * scale * d, (n, 1))
    targets = center + 0.6 * (hi - lo) * rng.uniform(-1.0, 1.0, (n, 3))
    dirs = targets - origins
    return origins, dirs / np.linalg.norm(dirs, axis=1, keepdims=True)


def _posed(kind, seed, log_scale, n=64):
    """(object, scale, origins, dirs): the kind at a seeded pose and size 10**log_scale, with ``n``
    rays at it."""
    rng = np.random.default_rng(seed)
    scale = 10.0 ** log_scale
    offset = scale * rng.uniform(-10.0, 10.0, 3)
    obj = make(kind, rng, scale, offset)
    o, d = _rays_at(obj, rng, scale, offset, n)
    return obj, scale, o, d


@settings(max_examples=120, deadline=None)
@given(kind=st.sampled_from(CONVEX), seed=st.integers(0, 2 ** 32 - 1), log_scale=st.floats(-6.0, 6.0))
def test_convex_spans_enter_and_leave_the_solid(kind, seed, log_scale):
    """Each span's midpoint is inside, points just outside its ends are
    outside, normals are unit and face against the ray at the entry and
    along it at the exit, and a ray spawned past the exit never hits again. 256 rays: a rotated,
    squeezed implicit sphere fills as little as a sixth of the box they aim at, and 64 rays hit
    it only 6 times at one seed in a few hundred (seed 5426, 6 by the analytic ellipsoid too)."""
    obj, scale, o, d = _posed(kind, seed, log_scale, n=256)
    t, n = obj.hits(o, d)
    spans = obj.spans(o, d)
    hit = np.isfinite(spans[:, 0, 0])
    assert hit.sum() >= 8, "most rays aimed at the solid must hit it"
    t0, t1 = spans[hit, 0, 0], spans[hit, 0, 1]
    oh, dh = o[hit], d[hit]
    eps = 1e-7 * scale
    assert np.all(t1 - t0 > -eps)
    thick = t1 - t0 > 1e-3 * scale
    mid = oh + (0.5 * (t0 + t1))[:, None] * dh
    assert obj.contains(mid[thick]).all(), "a span's midpoint lies outside the solid"
    assert not obj.contains(oh + (t0 - 1e-6 * scale)[:, None] * dh).any(), "a point before the entry is inside"
    assert not obj.contains(oh + (t1 + 1e-6 * scale)[:, None] * dh).any(), "a point after the exit is inside"
    nh = n[hit]
    np.testing.assert_allclose(np.linalg.norm(nh[:, :2], axis=-1), 1.0, atol=1e-9)
    assert np.all(np.einsum("rk,rk->r", nh[:, 0], dh) <= 1e-9)
    assert np.all(np.einsum("rk,rk->r", nh[:, 1], dh) >= -1e-9)
    again, _ = obj.hits(oh + (t1 + 1e-6 * scale)[:, None] * dh, dh)
    assert not np.any(np.isfinite(again) & (again > 0.0)), "a ray leaving a convex solid hit it again"


@settings(max_examples=80, deadline=None)
@given(kind=st.sampled_from(PLANAR), seed=st.integers(0, 2 ** 32 - 1), log_scale=st.floats(-6.0, 6.0))
def test_planar_hits_lie_in_the_plane_and_inside_the_outline(kind, seed, log_scale):
    """Hits lie in the face's plane and inside its bounds, with unit normals. 256 rays: a
    hyperbola's two thin branches took fewer than 4 of 64 at 4 seeds in 3,000 (1609 among them),
    and at least 25 of 256 at every one."""
    obj, scale, o, d = _posed(kind, seed, log_scale, n=256)
    t, n = obj.hits(o, d)
    hit = np.isfinite(t[:, 0])
    assert hit.sum() >= 8, "rays aimed at the face must hit it"
    p = o[hit] + t[hit, :1] * d[hit]
    lo, hi = obj.bounds()
    point, normal = obj.flat_face()
    assert np.abs((p - point) @ normal).max() <= 1e-9 * scale * 10.0
    assert np.all(p >= lo - 1e-9 * scale) and np.all(p <= hi + 1e-9 * scale), "hit outside the bounds"
    np.testing.assert_allclose(np.linalg.norm(n[hit, 0], axis=-1), 1.0)


def test_watertight_triangle_edge_shared_by_two_triangles_is_never_missed():
    """Rays through the shared diagonal of a quad hit at least one of its triangles."""
    from gpuobjects.primitives.planar import watertight_triangle

    a, b, c, dd = (np.array(p, dtype=np.float64) for p in ([0, 0, 0], [1, 0, 0], [1, 1, 0], [0, 1, 0]))
    s = np.linspace(0.0, 1.0, 1001)
    targets = a + s[:, None] * (c - a)
    origins = np.tile([0.3, 0.2, 2.0], (len(s), 1))
    dirs = targets - origins
    dirs /= np.linalg.norm(dirs, axis=1, keepdims=True)
    t1 = watertight_triangle(origins, dirs, a, b, c)
    t2 = watertight_triangle(origins, dirs, a, c, dd)
    assert np.all(np.isfinite(t1) | np.isfinite(t2))


@pytest.mark.parametrize("table, key", [
    ('type = "circle"\ncenter = [0, 0, 0]\nradius = 1\nnormal = [0, 0, 0]', "normal"),
    ('type = "circle"\ncenter = [0, 0, 0]\nradius = -1\nnormal = [0, 0, 1]', "radius"),
    ('type = "triangle"\nvertices = [[0, 0, 0], [1, 1, 1], [2, 2, 2]]', "vertices"),
    ('type = "parallelogram"\ncorner = [0, 0, 0]\nedge1 = [1, 0, 0]\nedge2 = [2, 0, 0]', "edge2"),
    ('type = "conic"\norigin = [0, 0, 0]\nu = [1, 0, 0]\nv = [0, 1, 0]\nmatrix = [[0, 0, -0.5], [0, 1, 0], [-0.5, 0, 0]]',
     "extent"),
    ('type = "conic"\norigin = [0, 0, 0]\nu = [1, 0, 0]\nv = [0, 1, 0]\nmatrix = [[1, 0, 0], [0, 1, 0], [0, 0, 1]]',
     "matrix"),
    ('type = "conic"\norigin = [0, 0, 0]\nu = [1, 0, 0]\nv = [0, 1, 0]\nmatrix = [[1, 0, 0], [0, -1, 0], [0, 0, 0]]\n'
     'extent = [1, 1]', "matrix"),
    ('type = "quadric"\nmatrix = [[1, 0, 0, 0], [0, 1, 0, 0], [0, 0, -1, 0], [0, 0, 0, -1]]', "bounds"),
    ('type = "quadric"\nmatrix = [[1, 0, 0, 0], [0, 1, 0, 0], [0, 0, 1, 0], [0, 0, 0, 1]]', "matrix"),
    ('type = "quadric"\nmatrix = [[1, 2, 0, 0], [0, 1, 0, 0], [0, 0, 1, 0], [0, 0, 0, -1]]', "matrix"),
    ('type = "quadric"\nmatrix = [[1, 0, 0, 0], [0, 0, 0, 0], [0, 0, 0, 0], [0, 0, 0, -1]]\n'
     'bounds = [[-1, -1, -1], [1, 1, 1]]', "matrix"),
    ('type = "quadric"\nmatrix = [[0, 0, 0, 1], [0, 0, 0, 0], [0, 0, 0, 0], [1, 0, 0, 0]]\n'
     'bounds = [[-1, -1, -1], [1, 1, 1]]', "matrix"),
    ('type = "cylinder"\nstart = [0, 0, 0]\nend = [0, 0, 0]\nradius = 1', "end"),
    ('type = "cone"\nstart = [0, 0, 0]\nend = [0, 1, 0]\nstart_radius = 0\nend_radius = 0', "end_radius"),
    ('type = "capsule"\nstart = [1, 2, 3]\nend = [1, 2, 3]\nradius = 1', "end"),
    ('type = "capsule"\nstart = [0, 0, 0]\nend = [0, 1, 0]\nradius = 0', "radius"),
    ('type = "capsule"\nstart = [0, 0, 0]\nend = [0, 1, 0]\nradius = 1\ncapped = false', "capped"),
    ('type = "box"\ncenter = [0, 0, 0]\nhalf_extents = [1, 0, 1]', "half_extents"),
    ('type = "box"\ncenter = [0, 0, 0]\nhalf_extents = [1, 1, 1]\nrotation = [[1, 0, 0], [0, 2, 0], [0, 0, 1]]',
     "rotation"),
    ('type = "parallelepiped"\ncorner = [0, 0, 0]\nedge1 = [1, 0, 0]\nedge2 = [0, 1, 0]\nedge3 = [1, 1, 0]', "edge3"),
    ('type = "tetrahedron"\nvertices = [[0, 0, 0], [1, 0, 0], [0, 1, 0], [1, 1, 0]]', "vertices"),
    ('type = "tetrahedron"\napex = [0, 0, 0]\ndirection = [0, 0, 0]\nside = 1', "direction"),
    ('type = "tetrahedron"\napex = [0, 0, 0]\ndirection = [0, 1, 0]\nside = 1\nvertices = [[0, 0, 0]]', "apex"),
])
def test_degenerate_primitives_are_refused_with_file_object_and_key(table, key):
    with pytest.raises(InputError) as info:
        parse_scene(f"{CAMERA}\n[[object]]\n{table}\n", "scene.toml")
    err = info.value
    assert err.key == key and err.file == "scene.toml" and err.where.startswith("object[0]"), str(err)


@pytest.mark.parametrize("table, check", [
    ('type = "circle"\ncenter = [0, 0, 0]\nradius = 1\nnormal = [0, 0, 2]', lambda o: o.normal[2] == 1.0),
    ('type = "conic"\norigin = [0, 0, 0]\nu = [1, 0, 0]\nv = [0, 1, 0]\nmatrix = [[1, 0, 0], [0, 4, 0], [0, 0, -1]]',
     lambda o: o.kind == "ellipse"),
    ('type = "quadric"\nmatrix = [[1, 0, 0, 0], [0, 1, 0, 0], [0, 0, -1, 0], [0, 0, 0, -0.2]]\n'
     'bounds = [[-1, -1, -1], [1, 1, 1]]\ncapped = false', lambda o: not o.closed),
    ('type = "cylinder"\nstart = [0, 0, 0]\nend = [0, 2, 0]\nradius = 0.5', lambda o: o.closed and o.radius == 0.5),
    ('type = "capsule"\nstart = [0, 0, 0]\nend = [0, 2, 0]\nradius = 0.5\nname = "pill"',
     lambda o: o.closed and o.length == 2.0 and o.contains(np.array([[0, 2.45, 0], [0, 2.55, 0]])).tolist()
     == [True, False]),
    ('type = "cone"\nstart = [0, 0, 0]\nend = [0, 1, 0]\nstart_radius = 1\nend_radius = 0\ncapped = false',
     lambda o: not o.closed),
    ('type = "box"\ncenter = [0, 0, 0]\nhalf_extents = [1, 2, 3]\nrotation = [0, 0, 1, 90]',
     lambda o: np.allclose(o.rotation @ [1, 0, 0], [0, 1, 0])),
    ('type = "tetrahedron"\napex = [0, 1, 0]\ndirection = [0, -1, 0]\nside = 2',
     lambda o: np.allclose(np.linalg.norm(o.vertices[1] - o.vertices[2]), 2.0)),
])
def test_primitive_tables_parse(table, check):
    sc = parse_scene(f"{CAMERA}\n[[object]]\n{table}\n")
    assert check(sc.objects[0])


@pytest.mark.parametrize("matrix, accepted", [
    ([[1, 0, 0], [0, 1e12, 0], [0, 0, -1]], True),         # an ellipse of axis ratio 1e6
    ([[1, 0, 0], [0, 4, 0], [0, 0, -1]], True),
    ([[0, 0, -0.5], [0, 1, 0], [-0.5, 0, 0]], True),        # a parabola
    ([[1, 0, 0], [0, -1, 0], [0, 0, 0]], False),            # two crossing lines
    ([[0, 0, 0], [0, 1, -1], [0, -1, 1]], False),           # a double line
    ([[1, 0, 0], [0, 1, 0], [0, 0, 0]], False),             # a point
])
@pytest.mark.parametrize("scale", [1e-20, 1.0, 1e20])
def test_conic_degeneracy_is_decided_scale_free(matrix, accepted, scale):
    """The decision depends on the conic, not on the size of its matrix's entries
    (it used to be an absolute 1e-12 on the determinant, which refused thin ellipses)."""
    from gpuobjects.primitives import Conic

    m = np.asarray(matrix, dtype=np.float64) * scale
    if accepted:
        Conic([0, 0, 0], [1, 0, 0], [0, 1, 0], m, extent=[2.0, 2.0])
    else:
        with pytest.raises(InputError, match="degenerate"):
            Conic([0, 0, 0], [1, 0, 0], [0, 1, 0], m, extent=[2.0, 2.0])
