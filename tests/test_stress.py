"""Numerical stability at the extremes.

* The float64 twin against arbitrary precision (mpmath, 40 digits) on
  sampled rays of every kind of primitive, so the oracle itself is trusted.
* Properties of the twin (hypothesis): hits lie on the surface, normals are
  unit length, a ray spawned from a hit on its outgoing side does not hit
  the same surface again.
* The stress matrix on GL (``gpuobjects.compare.stress``): every cell meets
  the targets (depth within 1e-6 of the twin, no coverage mismatch off the
  1e-3 px band, no NaN or inf pixel), or is one of the listed cells where
  float32 storage itself cannot, and is then within a small factor of that
  float32 floor.
"""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import HealthCheck, assume, given, settings
from hypothesis import strategies as st

from gpuobjects.compare import stress_cells as cells, stress_checks as checks, textbook

EPS = np.finfo(np.float64).eps


def rays_at(obj, rng, n=32, near=(0.5, 3.0)):
    """``n`` rays from random directions around ``obj`` (10^near sizes away), aimed
    into its bounds at log-uniform distances from their centre (1 to 1e-7 of the
    bounds, so that needles and slivers are hit too)."""
    lo, hi = obj.bounds()
    c, size = 0.5 * (lo + hi), 0.5 * np.linalg.norm(hi - lo)
    u = rng.normal(size=(n, 3))
    u /= np.linalg.norm(u, axis=1, keepdims=True)
    origins = c + size * 10.0 ** rng.uniform(*near, (n, 1)) * u
    targets = c + 0.5 * (hi - lo) * rng.uniform(-0.9, 0.9, (n, 3)) * 10.0 ** rng.uniform(-7.0, 0.0, (n, 1))
    d = targets - origins
    return origins, d / np.linalg.norm(d, axis=1, keepdims=True), c, size


# -- the twin against mpmath -------------------------------------------------------------
FAR = (1e7 + 0.3, -6e6 - 0.2, 3e6 + 0.1)


@pytest.mark.parametrize("kind", cells.KINDS)
@pytest.mark.parametrize("degenerate,offset", [(False, (0.3, -0.2, 0.1)), (True, (0.3, -0.2, 0.1)), (False, FAR)],
                         ids=["near the origin", "degenerate", "1e7 from the origin"])
def test_twin_agrees_with_mpmath(kind, degenerate, offset):
    """Near the origin and 1e7 from it, where a twin that forms a point's offset from a rounded
    midpoint, inverse transform or plane offset (capsules, cylinder sets, implicit surfaces,
    tetrahedra until 2026-12-24) is 3e-11 to 2e-10 off in t: differences of nearby points are
    exact however far from the origin, sums and products of far ones are not."""
    if degenerate and kind not in cells.DEGENERATE:
        pytest.skip("no degenerate form")
    rng = np.random.default_rng(3)
    obj = cells.shape(kind, 1.0, offset, degenerate)
    o, d, _, _ = rays_at(obj, rng, 24)
    t_min, t_max = np.zeros(len(o)), np.full(len(o), np.inf)
    exact = textbook.first_hit(obj, o, d, t_min, t_max, textbook.exact())
    twin = obj.first_hit(o, d, t_min, t_max)[0]
    assert np.array_equal(np.isfinite(exact), np.isfinite(twin))
    hit = np.isfinite(exact)
    assert hit.any()
    # a 1e-6 axis or sliver multiplies float64's rounding by up to 1e6 (the pancake's: 1.1e-10)
    tol = 1e-9 if degenerate else 1e-12
    assert np.all(np.abs(twin[hit] - exact[hit]) <= tol * exact[hit])


def test_naive_float32_formulation_breaks_where_the_renderer_does_not(renderer):
    """The matrix has teeth: 1e7 from the origin, b^2 - 4ac in world float32
    loses the object; the robust renderer does not."""
    row = checks.measure(renderer, cells.cell("sphere", "offset 1e7", 48))
    assert row["meets"]
    assert row["naive_coverage_wrong"] > 50 and row["naive_depth_rel"] > 1e-3


# -- properties of the twin ---------------------------------------------------------------
scales = st.floats(-6.0, 6.0)
offsets = st.floats(0.0, 7.0)


def _placed(kind, log_scale, log_offset, seed):
    rng = np.random.default_rng(seed)
    scale = 10.0 ** log_scale
    log_offset = min(log_offset, log_scale + 8.0)      # keep >= 8 of float64's digits for the shape
    direction = rng.normal(size=3)
    offset = 10.0 ** log_offset * direction / np.linalg.norm(direction) if log_offset > 0.5 else np.zeros(3)
    return cells.shape(kind, scale, offset), rng


def _first_hits(kind, log_scale, log_offset, seed):
    """The placed shape, its rays and the twin's first hits: (obj, rng, o, d, centre, size, t, n, hit)."""
    obj, rng = _placed(kind, log_scale, log_offset, seed)
    o, d, c, size = rays_at(obj, rng)
    t, n, _ = obj.first_hit(o, d, np.zeros(len(o)), np.full(len(o), np.inf))
    return obj, rng, o, d, c, size, t, n, np.isfinite(t)


@settings(max_examples=120, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(kind=st.sampled_from(cells.KINDS), log_scale=scales, log_offset=offsets, seed=st.integers(0, 2**31))
def test_twin_hits_lie_on_the_surface_with_unit_normals(kind, log_scale, log_offset, seed):
    obj, rng, o, d, c, size, t, n, hit = _first_hits(kind, log_scale, log_offset, seed)
    assume(hit.any())
    p = o[hit] + t[hit, None] * d[hit]
    scale = np.abs(o[hit]).max(axis=1) + t[hit] + np.abs(c).max() + size
    assert np.all(obj.distance(p) <= 256 * EPS * scale)
    assert np.allclose(np.linalg.norm(n[hit], axis=1), 1.0, rtol=0.0, atol=1e-12)


@settings(max_examples=120, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(kind=st.sampled_from(cells.KINDS), log_scale=scales, log_offset=offsets, seed=st.integers(0, 2**31))
def test_ray_spawned_on_the_outgoing_side_does_not_hit_the_same_surface(kind, log_scale, log_offset, seed):
    """From each hit, offset by 256 ulps of the coordinates (the ray's reach, the
    object's place and size) to the side the new ray leaves into, a ray at least
    6 degrees off the tangent plane finds no crossing within 100 offsets or 1e-8
    of the size: the hit lay on the surface, not beyond it. A solid's rays leave
    outward (an inward ray from near an edge meets the next face at any distance);
    a sheet's, to either side."""
    obj, rng, o, d, c, size, t, n, hit = _first_hits(kind, log_scale, log_offset, seed)
    assume(hit.any())
    p, n = o[hit] + t[hit, None] * d[hit], n[hit]
    reach = np.abs(o[hit]).max(axis=1) + t[hit]          # p = o + t d carries ulps of this
    w = rng.normal(size=p.shape)
    w /= np.linalg.norm(w, axis=1, keepdims=True)
    along = np.einsum("rk,rk->r", w, n)
    w -= np.where(np.abs(along) < 0.1, along - np.copysign(0.1, along + 1e-300), 0.0)[:, None] * n
    w /= np.linalg.norm(w, axis=1, keepdims=True)
    if obj.closed:
        w *= np.sign(np.einsum("rk,rk->r", w, n))[:, None]
    side = np.sign(np.einsum("rk,rk->r", w, n))
    offset = 256 * EPS * (reach + np.abs(c).max() + size)
    q = p + (side * offset)[:, None] * n
    same = obj.first_surface(o[hit], d[hit], np.zeros(len(p)), np.full(len(p), np.inf))    # (a set: the sphere hit)
    ts, _ = same(q, w, np.arange(len(q)))
    with np.errstate(invalid="ignore"):
        ahead = np.where(ts > 0.0, ts, np.inf).min(axis=1)
    assert np.all(ahead > np.maximum(100 * offset, 1e-8 * size)), (ahead / offset).min()


# -- the matrix on GL ----------------------------------------------------------------------
DEFAULT_EXTREMES = {
    "implicit": ("reference", "grazing", "inside", "zoom 1e7"),
    "molecule": ("reference", "grazing", "inside", "zoom 1e7"),
    "torus": ("reference", "grazing", "zoom 1e7", "degenerate"),
    "superquadric": ("reference", "on surface", "near/far 1e7 far", "ortho zoom 1e7"),
    "spheres": ("reference", "inside", "near plane", "size 1e-6"),
    "cylinders": ("reference", "grazing", "offset 1e7", "zoom 1e5"),
    "ellipsoids": ("reference", "on surface", "size 1e6", "distance 1e6", "zoom 1e6"),
    "csg": ("reference", "inside", "near/far 1e7", "ortho huge", "ortho near/far 1e7"),
}
"""Kinds whose cells take a second or more each (the implicit kind's interval isolation and its
mpmath oracle; the torus' quartic and the superquadric's iterations in mpmath; the sets' and the
molecule's members; the CSG's leaves): the default run takes these of their extremes, the rest
are in the long run (``--run-slow``). Each keeps its reference cell and at least one of its
float32-limited cells (grazing, inside or on surface: the floor's branch), and together they
take every extreme (:func:`test_the_default_cells_cover_every_kind_and_every_extreme`); the other
kinds take every extreme."""
CELLS = [(k, e) for k in cells.KINDS for e in cells.EXTREMES]


def in_default_run(kind, extreme):
    return kind not in DEFAULT_EXTREMES or extreme in DEFAULT_EXTREMES[kind]


CELL_PARAMS = [pytest.param(k, e, id=f"{k}-{e}".replace(" ", "_"),
                            marks=[] if in_default_run(k, e) else [pytest.mark.slow])
               for k, e in CELLS]


def test_the_default_cells_cover_every_kind_and_every_extreme():
    """The default run's subset of the matrix is a covering one: every kind in at least one cell
    that applies, every extreme in at least one cell of the slow kinds that applies (the other
    kinds take them all), each slow kind's reference and a float32-limited cell among its own."""
    assert set(DEFAULT_EXTREMES) <= set(cells.KINDS)
    assert all(e in cells.EXTREMES for chosen in DEFAULT_EXTREMES.values() for e in chosen)
    applies = {(k, e): cells.cell(k, e, 16).scene is not None for k in DEFAULT_EXTREMES for e in DEFAULT_EXTREMES[k]}
    assert all(applies.values()), [c for c, ok in applies.items() if not ok]
    assert {e for _, e in applies} == set(cells.EXTREMES)
    for kind, chosen in DEFAULT_EXTREMES.items():
        assert "reference" in chosen and any((kind, e) in checks.FLOAT32_LIMITED for e in chosen), kind
    assert {k for k, e in CELLS if in_default_run(k, e)} == set(cells.KINDS)


@pytest.mark.parametrize("kind,extreme", CELL_PARAMS)
def test_stress_cell(renderer, kind, extreme):
    cell = cells.cell(kind, extreme, 64)
    if cell.scene is None:
        pytest.skip(cell.note)
    row = checks.measure(renderer, cell, oracle_samples=16)
    assert row["nonfinite_px"] == 0
    assert row["oracle_disagree"] == 0 and row["oracle_rel"] <= checks.oracle_tolerance(kind, extreme)
    if (kind, extreme) in checks.FLOAT32_LIMITED:
        assert row["within_floor"], row
    else:
        assert row["meets"], row


@pytest.mark.slow
@pytest.mark.parametrize("kind", cells.KINDS)
def test_stress_matrix_at_256(renderer, kind):
    """The long run (``--run-slow``): the whole row at 256 x 256, 48 oracle rays per cell."""
    for extreme in cells.EXTREMES:
        cell = cells.cell(kind, extreme, 256)
        if cell.scene is None:
            continue
        row = checks.measure(renderer, cell)
        assert row["nonfinite_px"] == 0 and row["oracle_disagree"] == 0, row
        assert row["oracle_rel"] <= checks.oracle_tolerance(kind, extreme), row
        assert row["within_floor"] if (kind, extreme) in checks.FLOAT32_LIMITED else row["meets"], row


def test_a_cell_whose_twin_strays_from_mpmath_is_marked_and_fails_the_run(tmp_path):
    """The twin is every other column's reference: a cell whose oracle is beyond its tolerance (as
    the implicit kind 1e7 from the origin was, 1.1e-8, in a run that called all its cells met) or
    that disagrees with mpmath on a hit is marked, whatever its other columns say."""
    from gpuobjects.compare import stress

    good = {"kind": "implicit", "extreme": "offset 1e7", "note": "", "applies": True, "covered_px": 1, "band_px": 0,
            "depth_rel": 3e-7, "coverage_wrong": 0, "nonfinite_px": 0, "naive_depth_rel": 0.1,
            "naive_coverage_wrong": 9, "naive_nonfinite_px": 0, "oracle_rel": 8e-15, "oracle_disagree": 0,
            "floor_depth_rel": 2e-7, "floor_coverage_wrong": 0, "meets": True, "within_floor": True}
    off = good | {"oracle_rel": 1.1e-8}
    disagrees = good | {"oracle_disagree": 1}
    degenerate = good | {"kind": "quadric", "extreme": "degenerate", "oracle_rel": 2.6e-10}
    assert stress._status(good) == "meets" and stress._status(degenerate) == "meets"
    assert stress._status(off) == stress.TWIN_OFF and stress._status(disagrees) == stress.TWIN_OFF
    stress.write_outputs(tmp_path, [good, off], "test", 16, "python -m gpuobjects.compare.stress -o x")
    table = (tmp_path / "stress.md").read_text()
    assert f"| implicit | offset 1e7 | 3.0e-07 / 0 / 0 | 1.0e-01 / 9 / 0 | 2.0e-07 / 0 | 1.1e-08 / 0 | {stress.TWIN_OFF} |" \
        in table
