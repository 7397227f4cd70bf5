"""Superquadrics (gpuobjects/primitives/superquadric.py, shaders/primitives/superquadric.glsl):
the twin's gauge on Barr's parametric surface and its hits on the surface at the first
crossing (hypothesis), GL against the twin per pixel over the exponents' range (near a box,
the ellipsoid, the octahedron), perspective and orthographic, e1 = e2 = 1 against the
built-in ellipsoid and sphere, a CSG leaf, cut by a mesh, and the refusals (exit 2)."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import example, given, settings
from hypothesis import strategies as st

from support.catalogue import tilted_plane
from support.cli import run
from support.frames import check_against_twin, interior, raster_band, relative_depth_error
from support.scenes import RED, Camera, error_of, scene
from support.tolerances import DEPTH_RTOL, EDGE_BAND_PX
from gpuobjects import render_reference
from gpuobjects.primitives import Box, Csg, Quadric, Sphere, Superquadric
from gpuobjects.primitives.base import DEFAULT_ROTATION
from gpuobjects.primitives.csg_tree import parse_tree
from gpuobjects.primitives.superquadric import E_MAX, E_MIN, barr_points, gauge
from gpuobjects.reference import unstable_pixels

exponents = st.floats(E_MIN, E_MAX)


def _unit_sphere(rng, n):
    u = rng.normal(size=(n, 3))
    return u / np.linalg.norm(u, axis=1, keepdims=True)


# -- the twin ------------------------------------------------------------------------------
@settings(max_examples=80, deadline=None)
@given(e1=exponents, e2=exponents, seed=st.integers(0, 2 ** 31))
@example(e1=1.97265625, e2=1.9688142672538032, seed=3802)
def test_gauge_is_one_on_barrs_parametric_surface(e1, e2, seed):
    """Barr's signed-power form at random latitudes and longitudes gives h = 1 to rounding, and
    scaling the point by s gives h = s (h is the solid's gauge: degree 1). The rounding: a dozen
    operations between the sphere's point and h (the point's signed powers and products, the two
    p-norms), each within half an ulp, the powers' errors scaled by their exponents (up to
    E_MAX = 2); 8 million random points of 400 exponent pairs reached 8 half-ulps of 1, so 16
    (2^-49). At 7.2 half-ulps (8e-16) a fresh clone's run failed (e1 = 1.97265625,
    e2 = 1.9688142672538032, seed 3802: 8)."""
    rng = np.random.default_rng(seed)
    x = barr_points(_unit_sphere(rng, 256), e1, e2)
    h, g = gauge(x, 2.0 / e1, 2.0 / e2)
    assert np.all(np.abs(h - 1.0) <= 2.0 ** -49)
    s = 10.0 ** rng.uniform(-3, 3)
    assert np.allclose(gauge(s * x, 2.0 / e1, 2.0 / e2)[0], s, rtol=4e-15, atol=0.0)
    assert np.allclose(np.einsum("rk,rk->r", g, x), 1.0, rtol=0.0, atol=1e-12)       # Euler: grad h . x = h


@settings(max_examples=60, deadline=None)
@given(e1=exponents, e2=exponents, seed=st.integers(0, 2 ** 31), log_scale=st.floats(-4.0, 4.0))
def test_twin_hit_lies_on_the_surface_and_is_the_first_crossing(e1, e2, seed, log_scale):
    """Rays aimed into the bounds: each hit has h = 1 to rounding, and a march of ``contains``
    (1e-3 of the size, and through each hit's chord midpoint, so that a chord shorter than a
    step is marched too) finds no inside point before it; each miss has no inside point at all;
    the exit is the last inside point."""
    rng = np.random.default_rng(seed)
    s = 10.0 ** log_scale
    from scipy.spatial.transform import Rotation

    sq = Superquadric.make(s * rng.normal(size=3), s * rng.uniform(0.3, 1.0, 3),
                           Rotation.random(random_state=rng).as_matrix(), e1, e2)
    lo, hi = sq.bounds()
    o = sq.center + 3.0 * s * _unit_sphere(rng, 48)
    d = sq.center + 0.5 * (hi - lo) * rng.uniform(-1.0, 1.0, (48, 3)) - o
    d /= np.linalg.norm(d, axis=1, keepdims=True)
    t, _ = sq.hits(o, d)
    hit = np.isfinite(t[:, 0])
    p = o[hit] + t[hit, 0, None] * d[hit]
    assert np.all(np.abs(sq.gauge(p)[0] - 1.0) <= 1e-13)
    step = 1e-3 * s
    # a grazing ray's chord may be shorter than a step and fall between two: each ray's march
    # also goes through its hit's chord midpoint (a miss's, through 0 once more)
    grid = np.arange(0.0, 5.0 * s, step)
    with np.errstate(invalid="ignore"):
        mid = np.where(hit, 0.5 * (t[:, 0] + t[:, 1]), 0.0)
    ts = np.sort(np.concatenate([np.broadcast_to(grid, (len(o), len(grid))), mid[:, None]], axis=1), axis=1)
    inside = sq.contains((o[:, None, :] + ts[:, :, None] * d[:, None, :]).reshape(-1, 3)).reshape(ts.shape)
    rows = np.arange(len(o))
    first = np.where(inside.any(axis=1), ts[rows, np.argmax(inside, axis=1)], np.inf)
    last = np.where(inside.any(axis=1), ts[rows, ts.shape[1] - 1 - np.argmax(inside[:, ::-1], axis=1)], -np.inf)
    assert np.all(first[~hit] == np.inf)
    assert np.all((first[hit] >= t[hit, 0] - 1e-12 * s) & (first[hit] <= t[hit, 0] + step))
    assert np.all((last[hit] <= t[hit, 1] + 1e-12 * s) & (last[hit] >= t[hit, 1] - step))


@settings(max_examples=12, deadline=None)
@given(e1=exponents, e2=exponents, seed=st.integers(0, 2 ** 31))
def test_twin_agrees_with_mpmath_over_the_exponents(e1, e2, seed):
    """The twin's entry and exit against the textbook F (unnormalised powers, golden section and
    bisection) in mpmath at 40 digits, at exponents drawn over the whole range."""
    from gpuobjects.compare import textbook

    rng = np.random.default_rng(seed)
    sq = Superquadric.make([0.3, -0.2, 0.1], [0.9, 0.6, 0.45], DEFAULT_ROTATION, e1, e2)
    o = sq.center + 3.0 * _unit_sphere(rng, 12)
    d = sq.center + rng.uniform(-0.2, 0.2, (12, 3)) - o
    d /= np.linalg.norm(d, axis=1, keepdims=True)
    t, _ = sq.hits(o, d)
    A = textbook.exact()
    oo = tuple(A.array(o[:, i]) for i in range(3))
    dd = tuple(A.array(d[:, i]) for i in range(3))
    with np.errstate(all="ignore"):
        exact = np.stack([A.to_float(x) for x in sq.textbook_crossings(oo, dd, A)], axis=1)
    assert np.array_equal(np.isfinite(exact), np.isfinite(t))
    hit = np.isfinite(exact)
    assert hit.any() and np.all(np.abs(t[hit] - exact[hit]) <= 1e-12 * np.abs(exact[hit]))


def test_e1_e2_one_is_the_ellipsoid_in_the_twin():
    rng = np.random.default_rng(2)
    axes = np.array([0.9, 0.6, 0.4])
    sq = Superquadric.make([0.1, 0.2, -0.3], axes, DEFAULT_ROTATION, 1.0, 1.0)
    o = sq.center + 3.0 * _unit_sphere(rng, 200)
    d = sq.center + rng.uniform(-0.5, 0.5, (200, 3)) - o
    d /= np.linalg.norm(d, axis=1, keepdims=True)
    t, n = sq.hits(o, d)
    q = ((o - sq.center) @ DEFAULT_ROTATION) / axes
    v = (d @ DEFAULT_ROTATION) / axes
    a, b, c = (v * v).sum(1), (q * v).sum(1), (q * q).sum(1) - 1.0
    disc = b * b - a * c
    hit = disc > 0.0
    assert np.array_equal(np.isfinite(t[:, 0]), hit) and hit.sum() > 50
    root = np.sqrt(disc[hit])
    assert np.allclose(t[hit, 0], (-b[hit] - root) / a[hit], rtol=1e-12, atol=1e-12)
    assert np.allclose(t[hit, 1], (-b[hit] + root) / a[hit], rtol=1e-12, atol=1e-12)


# -- GL against the twin --------------------------------------------------------------------
def _sq(e1, e2, center=(0.0, 0.0, 0.0)):
    return Superquadric.make(center, [0.9, 0.7, 0.55], DEFAULT_ROTATION, e1, e2, RED)


SHAPES = {"rounded box": (0.3, 0.3), "near a box": (0.1, 0.1), "ellipsoid": (1.0, 1.0), "octahedron": (2.0, 2.0),
          "pillow": (0.1, 1.0), "diamond cylinder": (0.2, 2.0), "double cone": (2.0, 0.6), "catalogue": None}


@pytest.mark.gl
@pytest.mark.parametrize("projection", ["perspective", "orthographic"])
@pytest.mark.parametrize("shape", list(SHAPES))
def test_superquadric_against_the_twin(renderer, shape, projection):
    sq = Superquadric.example(material=RED) if SHAPES[shape] is None else _sq(*SHAPES[shape])
    cam = Camera(eye=[1.3, 2.1, 2.9], target=[0.0, 0.0, 0.0], up=[0.2, 1.0, 0.0], projection=projection, fov_y=40.0,
                 view_height=2.6, resolution=(96, 80))
    check_against_twin(renderer, scene(cam, sq), min_pixels=500)


@pytest.mark.gl
def test_eye_inside_the_solid(renderer):
    cam = Camera(eye=[0.1, 0.05, 0.0], target=[1.0, 0.3, 0.2], fov_y=80.0, near=0.01, resolution=(64, 64))
    frame, _, _ = check_against_twin(renderer, scene(cam, _sq(0.3, 1.5)), min_pixels=1500)
    assert frame.coverage.all()


def _against(renderer, sc, builtin_sc, min_pixels=400):
    """GL's superquadric frame against the built-in kind's twin: coverage off the band, depth
    within DEPTH_RTOL (1e-5) at interior pixels."""
    frame = renderer.render(sc)
    ref = render_reference(builtin_sc)
    unstable = unstable_pixels(builtin_sc, eps_px=EDGE_BAND_PX, raster_eps_px=raster_band(renderer))
    assert not np.any(((frame.object_id > 0) != (ref.object_id > 0)) & ~unstable)
    mask = interior(ref.object_id, 1) & (ref.object_id > 0)
    assert mask.sum() >= min_pixels
    assert relative_depth_error(frame, ref, mask).max() <= DEPTH_RTOL


@pytest.mark.gl
@pytest.mark.parametrize("projection", ["perspective", "orthographic"])
def test_e1_e2_one_equals_the_built_in_ellipsoid_and_sphere(renderer, projection):
    cam = Camera(eye=[1.2, 2.0, 3.6], target=[0.0, 0.0, 0.0], projection=projection, view_height=2.6,
                 resolution=(80, 64))
    c = np.array([0.1, -0.1, 0.05])
    sq = Superquadric.make(c, [0.8, 0.8, 0.8], DEFAULT_ROTATION, 1.0, 1.0, RED)
    _against(renderer, scene(cam, sq), scene(cam, Sphere.make(c, 0.8, RED)))
    axes = np.array([1.0, 0.6, 0.4])
    sq = Superquadric.make(c, axes, DEFAULT_ROTATION, 1.0, 1.0, RED)
    m = DEFAULT_ROTATION @ np.diag(1.0 / axes ** 2) @ DEFAULT_ROTATION.T
    q = np.zeros((4, 4))
    q[:3, :3], q[3, 3] = m, -1.0
    _against(renderer, scene(cam, sq), scene(cam, Quadric(q, None, True, RED, origin=c)))


@pytest.mark.gl
def test_superquadric_as_a_csg_leaf(renderer):
    """difference(rounded box, box): a corner bitten out, against the twin."""
    sq = Superquadric.make([0.0, 0.0, 0.0], [0.9, 0.7, 0.6], np.eye(3), 0.3, 0.5, RED)
    box = Box([0.6, 0.5, 0.4], [0.5, 0.45, 0.4], np.eye(3), RED)
    csg = Csg((sq, box), ("glyph", "bite"), parse_tree("difference(glyph, bite)"))
    cam = Camera(eye=[2.2, 1.9, 2.6], target=[0.0, 0.0, 0.0], fov_y=45.0, resolution=(96, 80))
    frame, ref, mask = check_against_twin(renderer, scene(cam, csg), min_pixels=800)
    alone = render_reference(scene(cam, sq))
    bitten = ref.coverage & alone.coverage & (ref.depth > alone.depth * (1.0 + 1e-3))
    assert bitten[mask].sum() > 100             # the cavity is seen, behind where the whole glyph was


@pytest.mark.gl
def test_superquadric_cut_by_a_mesh(renderer):
    rng = np.random.default_rng(11)
    sq = _sq(0.4, 1.2)
    plane = tilted_plane(rng, 1.0, (0.05, 0.0, 0.0))
    cam = Camera(eye=[1.3, 2.1, 2.9], target=[0.0, 0.0, 0.0], fov_y=40.0, resolution=(96, 80))
    frame, ref, mask = check_against_twin(renderer, scene(cam, sq, plane), min_pixels=1000)
    seen = {int(i) for i in np.unique(ref.object_id[mask])}
    assert seen == {1, 2}, seen                 # both the superquadric and the plane in front of it


@pytest.mark.gl
def test_every_superquadric_shares_one_program(renderer):
    """The exponents are parameters, not literals: a second superquadric of other exponents,
    drawn in the same frame or the next, compiles nothing new, and both match the twin."""
    a, b = _sq(0.2, 1.7, center=(-0.9, 0.0, 0.0)), _sq(1.6, 0.4, center=(0.9, 0.0, 0.0))
    assert a.shader_chunk == b.shader_chunk and a.shader_defines() == b.shader_defines()
    cam = Camera(eye=[0.5, 1.5, 4.5], target=[0.0, 0.0, 0.0], fov_y=45.0, resolution=(96, 64))
    renderer.render(scene(cam, a), normals=True)
    before = len(renderer.programs)
    check_against_twin(renderer, scene(cam, a, b), min_pixels=600)        # (normals=True too)
    renderer.render(scene(cam, b), normals=True)
    assert len(renderer.programs) == before


# -- bad input ----------------------------------------------------------------------------
HEAD = '[camera]\neye = [0, 0, 5]\ntarget = [0, 0, 0]\n[[object]]\ntype = "superquadric"\ncenter = [0, 0, 0]\n'


@pytest.mark.parametrize("body, key, words", [
    ('axes = [1, -0.5, 1]\ne1 = 1\ne2 = 1\n', "axes", "> 0"),
    ('axes = [1, 1, 1]\ne2 = 1\n', "e1", "missing"),
    ('axes = [1, 1, 1]\ne1 = 2.5\ne2 = 1\n', "e1", "not convex"),
    ('axes = [1, 1, 1]\ne1 = 1\ne2 = 1e-4\n', "e2", "box"),
    ('axes = [1, 1, 1]\ne1 = 1\ne2 = 0\n', "e2", "[0.001, 2]"),
    ('axes = [1, 1]\ne1 = 1\ne2 = 1\n', "axes", ""),
    ('axes = [1, 1, 1]\ne1 = 1\ne2 = 1\nrotation = [0, 0, 0, 30]\n', "rotation", "zero"),
    ('axes = [1, 1, 1]\ne1 = 1\ne2 = 1\nexponent = 3\n', "exponent", ""),
])
def test_bad_superquadrics_are_refused_naming_the_key(body, key, words):
    err = error_of(HEAD + body)
    assert err.key == key and err.where == "object[0] (superquadric)" and err.file == "bad.toml", (err.key, err.where)
    assert words in err.message, err.message


def test_a_bad_superquadric_exits_2_on_the_command_line(tmp_path):
    (tmp_path / "bad.toml").write_text(HEAD + 'axes = [1, 1, 1]\ne1 = 3\ne2 = 1\n')
    r = run("render", "bad.toml", "-o", "x.png", cwd=tmp_path)
    assert r.returncode == 2, r.stderr
    assert "bad.toml: object[0] (superquadric): key 'e1'" in r.stderr and "not convex" in r.stderr
    assert "Traceback" not in r.stderr and not (tmp_path / "x.png").exists()


def test_usd_export_writes_its_mesh_level_on_the_surface(tmp_path):
    """USD has no superquadric prim: the export writes its cheapest mesh level within the target
    error, whose vertices (Barr's parametric form) lie on the surface; read back, it is a mesh."""
    pytest.importorskip("pxr")
    from gpuobjects import load_scene

    (tmp_path / "sq.toml").write_text('[camera]\neye = [0, 0, 5]\ntarget = [0, 0, 0]\n[[object]]\n'
                                      'type = "superquadric"\ncenter = [0.2, 0, 0]\naxes = [1, 0.7, 0.5]\n'
                                      'rotation = [0, 1, 0, 20]\ne1 = 0.4\ne2 = 1.6\n')
    r = run("export", "sq.toml", "-o", "sq.usda", cwd=tmp_path)
    assert r.returncode == 0, r.stderr
    assert "superquadric, icosphere" in (tmp_path / "sq.usda").read_text()
    back = load_scene(tmp_path / "sq.usda")
    (mesh,) = back.objects
    assert mesh.TYPE == "mesh"
    sq = Superquadric.make([0.2, 0.0, 0.0], [1.0, 0.7, 0.5], [0.0, 1.0, 0.0, 20.0], 0.4, 1.6)
    m = mesh.world_from_object
    world = mesh.vertices @ m[:3, :3].T + m[:3, 3]
    assert len(world) > 100 and np.all(np.abs(sq.gauge(world)[0] - 1.0) <= 1e-6)
