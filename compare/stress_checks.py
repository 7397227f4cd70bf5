"""What the stress matrix measures on a cell, and the targets it holds it to.

:func:`measure` sets three results against the float64 twin, per pixel: the
GL renderer, the naive float32 formulation
(:mod:`gpuobjects.compare.textbook`) and the twin itself with its
parameters rounded once as float32 (:func:`float32_floor`); and the twin
against mpmath on sampled rays (:func:`oracle_check`).
"""

from __future__ import annotations

from dataclasses import replace

import numpy as np
from scipy import ndimage

from ..reference import render_reference, unstable_pixels
from . import textbook
from .stress_cells import BY_TYPE, Cell

TARGETS = {"depth_rel": 1e-6, "coverage": 0, "nonfinite": 0}
_GRAZING = ("rays within 4e-6 rad of the tangent: the hit's t is ill-conditioned there, and the "
            "float32 rounding of the object's position alone moves it by the floor")
_ON_SURFACE = ("the eye on the surface: hits near the horizon lie at t ~ 2 r sin(angle), and the eye's "
               "float32 distance to the surface (2^-24 of the size) moves them by that over sin(angle)")
_SLIVER = ("a 1e-6-wide sliver at 2.5e5x zoom: float32 vertices (2^-24 of their distance) move its "
           "long edges by percents of its width")
_REASONS = {"grazing": _GRAZING, "on surface": _ON_SURFACE, "degenerate": _SLIVER}
FLOAT32_LIMITED = {(kind.TYPE, extreme): why or _REASONS[extreme]
                   for kind in BY_TYPE.values() for extreme, why in kind.FLOAT32_LIMITED.items()}
"""Cells where float32 storage itself cannot meet a target, with the reason (each kind's
``FLOAT32_LIMITED``): they are held to :data:`FLOOR_FACTOR` times :func:`float32_floor`
instead (docs/stress.md)."""


def oracle_tolerance(kind: str, extreme: str) -> float:
    """How far (relative t) the float64 twin may be from mpmath in a cell: 1e-9, and 1e-8 for
    the near-degenerate shapes, whose 1e6 axis ratio multiplies float64's rounding near a rim."""
    return 1e-8 if extreme == "degenerate" else 1e-9


FLOOR_FACTOR = 3
"""A cell that misses a target is *at the float32 floor* when its errors are within this
factor of :func:`float32_floor`'s (the floor models one rounding per parameter; the GPU
rounds a few times more on the way)."""


# -- measuring ----------------------------------------------------------------------------
def _interior(ids, pixels=1):
    out = np.zeros(ids.shape, dtype=bool)
    for k in np.unique(ids):
        if k > 0:
            out |= ndimage.binary_erosion(ids == k, iterations=pixels, border_value=0)
    return out


def _compare(depth, ids, ref, band, surfaces=None):
    """(max relative depth error, coverage mismatches off the band) of a
    result against the twin; depth one pixel away from any change of
    ``surfaces`` (default: the object ids)."""
    same = _interior(ref.object_id if surfaces is None else surfaces) & (ids == ref.object_id) & (ref.object_id > 0)
    with np.errstate(invalid="ignore", divide="ignore"):
        rel = np.abs(depth[same] - ref.depth[same]) / ref.depth[same]
    wrong = (ids != ref.object_id) & ~band
    return (float(np.nanmax(rel)) if rel.size else 0.0), int(wrong.sum())


def surface_ids(sc, ref):
    """Per pixel, an id of the visible *surface*: the object id, and within a
    sphere set the sphere's index too (one object, but its spheres occlude
    each other with depth jumps that the one-pixel margin must avoid)."""
    out = ref.object_id.astype(np.int64) * (1 << 40)
    cam = sc.camera
    for k, obj in enumerate(sc.objects):
        if not obj.GPU_OBJECT:
            continue
        rows = np.flatnonzero(ref.object_id.ravel() == k + 1)
        o, d = cam.world_rays()
        o, d = o.reshape(-1, 3)[rows], d.reshape(-1, 3)[rows]
        cos = d @ cam.forward
        out.ravel()[rows] += obj.surface_index(o, d, cam.near / cos, cam.far / cos) + 1
    return out


def _naive(sc, cam):
    """The naive float32 formulation's (depth, ids) for a scene's GPU Objects."""
    o, d = cam.world_rays()
    o, d = o.reshape(-1, 3), d.reshape(-1, 3)
    cos = d @ cam.forward
    best = np.full(len(o), np.inf)
    ids = np.zeros(len(o), dtype=np.int32)
    for k, obj in enumerate(sc.objects):
        if not obj.GPU_OBJECT:
            continue
        t = textbook.first_hit(obj, o, d, cam.near / cos, cam.far / cos, textbook.FLOAT32)
        better = t < best
        best[better] = t[better]
        ids[better] = k + 1
    depth = np.where(np.isfinite(best), best * cos, np.inf)
    bad = int((~np.isfinite(best) & (ids > 0)).sum())
    return depth.reshape(cam.height, cam.width), ids.reshape(cam.height, cam.width), bad


def oracle_check(sc, cam, ref, band, samples=48, seed=0):
    """The twin against mpmath on ``samples`` pixels (half covered, half
    next to an edge, none inside the 1e-3 px band): max relative error of t,
    hit/miss disagreements."""
    rng = np.random.default_rng(seed)
    off = ~band.ravel()
    cov = (ref.object_id.ravel() > 0) & off
    edge = (ndimage.binary_dilation(ref.object_id > 0) & ~ndimage.binary_erosion(ref.object_id > 0)).ravel() & off
    picks = []
    for pool in (np.flatnonzero(cov), np.flatnonzero(edge)):
        if len(pool):
            picks.append(rng.choice(pool, min(samples // 2, len(pool)), replace=False))
    if not picks:
        return 0.0, 0
    rows = np.concatenate(picks)
    o, d = cam.world_rays()
    o, d = o.reshape(-1, 3)[rows], d.reshape(-1, 3)[rows]
    cos = d @ cam.forward
    t_min, t_max = cam.near / cos, cam.far / cos
    A = textbook.exact()
    worst, disagree = 0.0, 0
    obj = next(o_ for o_ in sc.objects if o_.GPU_OBJECT)
    exact = textbook.first_hit(obj, o, d, t_min, t_max, A)
    twin = obj.first_hit(o, d, t_min, t_max)[0]
    both = np.isfinite(exact) & np.isfinite(twin)
    if both.any():
        worst = float(np.max(np.abs(twin[both] - exact[both]) / exact[both]))
    disagree = int((np.isfinite(exact) != np.isfinite(twin)).sum())
    return worst, disagree


ULP = 2.0 ** -24


def rounded_like_float32(obj, eye, rng):
    """``obj`` with its parameters moved by one float32 rounding each, as the GPU
    receives them (each kind's ``perturbed``: points by 2^-24 of their distance
    from the eye per component, lengths and vectors by 2^-24 of themselves)."""
    return obj.perturbed(eye, rng, ULP)


def float32_floor(sc, ref, band, surfaces=None, trials=6, seed=0):
    """What float32 storage alone costs: the twin's own change when every
    parameter of the GPU Objects is moved by one float32 rounding as the GPU
    receives it (:func:`rounded_like_float32`, camera-relative), worst of
    ``trials`` random roundings: (max relative depth change one pixel from
    edges, pixels showing another object off the band). No renderer of
    float32 data can promise better in general; one may do better where it
    forms a sensitive quantity in float64 (a plane's offset from the eye)."""
    rng = np.random.default_rng(seed)
    eye = sc.camera.eye
    worst_depth, worst_wrong = 0.0, 0
    for _ in range(trials):
        objects = tuple(rounded_like_float32(o, eye, rng) if o.GPU_OBJECT else o for o in sc.objects)
        r = render_reference(replace(sc, objects=objects))
        rel, wrong = _compare(r.depth, r.object_id, ref, band, surfaces)
        worst_depth, worst_wrong = max(worst_depth, rel), max(worst_wrong, wrong)
    return worst_depth, worst_wrong


def measure(renderer, c: Cell, oracle_samples=48) -> dict:
    """One row of the matrix (see the module docstring)."""
    row = {"kind": c.kind, "extreme": c.extreme, "note": c.note}
    if c.scene is None:
        return row | {"applies": False}
    sc = c.scene
    cam = sc.camera
    ref = render_reference(sc)
    frame = renderer.render(sc)
    has_mesh = any(not o.GPU_OBJECT for o in sc.objects)
    band = unstable_pixels(sc, eps_px=1e-3, raster_eps_px=1.0 / 256 if has_mesh else None)
    covered = frame.object_id > 0
    nonfinite = int((covered & (~np.isfinite(frame.depth) | ~np.isfinite(frame.color).all(axis=2))).sum())
    nonfinite += int((~np.isfinite(frame.color)).any(axis=2).sum() - (~np.isfinite(frame.color[covered])).any(axis=1).sum())
    surfaces = surface_ids(sc, ref)
    depth_rel, wrong = _compare(frame.depth, frame.object_id, ref, band, surfaces)
    # the naive formulation has no meshes: compare it with the twin of the GPU Objects alone
    alone = replace(sc, objects=tuple(o for o in sc.objects if o.GPU_OBJECT)) if has_mesh else sc
    ref_alone = render_reference(alone) if has_mesh else ref
    band_alone = unstable_pixels(alone, eps_px=1e-3) if has_mesh else band
    n_depth, n_ids, n_bad = _naive(alone, cam)
    naive_rel, naive_wrong = _compare(n_depth, n_ids, ref_alone, band_alone, surface_ids(alone, ref_alone))
    oracle_rel, oracle_disagree = oracle_check(alone, cam, ref_alone, band_alone, oracle_samples)
    floor_rel, floor_wrong = float32_floor(sc, ref, band, surfaces)
    meets = depth_rel <= TARGETS["depth_rel"] and wrong == 0 and nonfinite == 0
    within_floor = (depth_rel <= max(TARGETS["depth_rel"], FLOOR_FACTOR * floor_rel)
                    and wrong <= FLOOR_FACTOR * floor_wrong and nonfinite == 0)
    return row | {
        "applies": True,
        "covered_px": int((ref.object_id > 0).sum()),
        "band_px": int(band.sum()),
        "depth_rel": depth_rel, "coverage_wrong": wrong, "nonfinite_px": nonfinite,
        "naive_depth_rel": naive_rel, "naive_coverage_wrong": naive_wrong, "naive_nonfinite_px": n_bad,
        "oracle_rel": oracle_rel, "oracle_disagree": oracle_disagree,
        "floor_depth_rel": floor_rel, "floor_coverage_wrong": floor_wrong,
        "meets": bool(meets), "within_floor": bool(within_floor),
    }
