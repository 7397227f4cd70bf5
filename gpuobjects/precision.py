"""Which precision an object's ray casting needs in a frame: float32, or double.

A GPU Object's parameters reach the GPU in view space (camera-relative,
formed in float64 on the CPU, cast once). In float32 each carries a rounding
of 2^-24 of its magnitude, and what moves a silhouette is the part of that
rounding across the rays: the object's lateral offset from the view axis and
its size (its distance along the axis moves hits along the rays, harmlessly;
the far objects' ``ray_near`` keeps it so). At zoom Z a pixel is Z times
smaller, so that rounding, a fixed share of the object, grows to whole pixels
past a few hundred times at 512 x 512 (docs/precision.md has the measured
curves). :func:`rounding_px` estimates it in pixels; :func:`choose` keeps
float32 wherever the estimate holds the silhouette to :data:`BUDGET_PX`, and
takes double (GLSL ``double``, ``PRECISE`` in common/real.glsl) where it does
not, or on a context without doubles the float64 twin on the CPU
(:data:`TWIN`, gpuobjects/gl/twin_pass.py). Beyond what float64 holds, the
frame is refused (:class:`InputError`), never drawn wrong.
"""

from __future__ import annotations

import numpy as np

from .errors import InputError

FLOAT32 = "float32"
DOUBLE = "double"
TWO_FLOAT = "two-float"
"""The double variant rewritten onto pairs of floats (gpuobjects/gl/two_float.py): a view that
needs more than float32 on a context without doubles."""
TWIN = "twin"
"""Cast on the CPU by the float64 twin: a view that needs double on a context without it
(gpuobjects/gl/twin_pass.py)."""

EPS = {FLOAT32: 2.0 ** -24, DOUBLE: 2.0 ** -53, TWO_FLOAT: 2.0 ** -46}
"""The relative rounding of one cast to each precision (two-float: 48 bits of significand, its
division and square root within a few of their last bits, shaders/common/two_float.glsl)."""

BUDGET_PX = 0.01
"""The silhouette error a precision must hold, in pixels (the zoom demo's promise)."""
BUDGET_DEPTH = 1e-6
"""The relative depth error a precision must hold (the frame contract's)."""

AMPLIFICATION = 1.0
"""How many roundings of the lateral offset and size the silhouette moves by, at most: the
measured float32 errors of every kind at every zoom stay below the estimate with it
(docs/precision.md, written by docs/precision_zoom.py)."""


def pixel_size(camera, depth: float) -> float:
    """World size of one pixel (vertically) at view depth ``depth``."""
    if camera.orthographic:
        return camera.view_height / camera.height
    return 2.0 * depth * np.tan(np.radians(camera.fov_y) / 2.0) / camera.height


def _corners(lo, hi) -> np.ndarray:
    """(8, 3) float64: the corners of the box [lo, hi]."""
    lo, hi = np.asarray(lo, dtype=np.float64), np.asarray(hi, dtype=np.float64)
    return np.array([[x, y, z] for x in (lo[0], hi[0]) for y in (lo[1], hi[1]) for z in (lo[2], hi[2])])


def nearest_depth(view_from_world, lo, hi) -> float:
    """The least view depth of the world box [lo, hi]'s corners (negative behind the eye)."""
    return float(-(_corners(lo, hi) @ view_from_world[2, :3] + view_from_world[2, 3]).max())


def _geometry(camera, view_from_world, lo, hi):
    lo, hi = np.asarray(lo, dtype=np.float64), np.asarray(hi, dtype=np.float64)
    center = 0.5 * (lo + hi)
    size = 0.5 * float(np.linalg.norm(hi - lo))
    c = view_from_world[:3, :3] @ center + view_from_world[:3, 3]
    lateral = float(np.hypot(c[0], c[1]))
    nearest = max(camera.near, -c[2] - size)
    return lateral, size, nearest


def rounding_px(camera, view_from_world, lo, hi, precision: str = FLOAT32) -> float:
    """The estimated silhouette error, in pixels, of an object of world bounds [lo, hi]
    cast in ``precision``: ``eps (2 |lateral offset| + size) / pixel at its nearest depth``."""
    lateral, size, nearest = _geometry(camera, view_from_world, lo, hi)
    return EPS[precision] * AMPLIFICATION * (2.0 * lateral + size) / pixel_size(camera, 0.0 if camera.orthographic
                                                                                else nearest)


def rounding_depth(camera, view_from_world, lo, hi, curvature: float | None, precision: str = FLOAT32) -> float:
    """The estimated relative depth error a pixel from the silhouette of a curved surface
    (radius of curvature ``curvature``; None for a flat one, where a rounding moves the depth by
    no more than it moves the surface): there the ray meets the surface at ``cos = sqrt(2 pixel /
    curvature)``, and the surface's rounding moves the hit along the ray by that over cos."""
    lateral, size, nearest = _geometry(camera, view_from_world, lo, hi)
    moved = EPS[precision] * AMPLIFICATION * (2.0 * lateral + size)
    depth = max(nearest, camera.near)
    if curvature is None or not curvature > 0.0:
        return moved / depth
    pixel = pixel_size(camera, 0.0 if camera.orthographic else nearest)
    cos = min(1.0, float(np.sqrt(2.0 * pixel / curvature)))
    return moved / (depth * cos)


def shadow_rounding_px(camera, view_from_world, lo, hi, precision: str = FLOAT32) -> float:
    """The estimated error, in pixels, of an exact shadow's edge on the points a frame shows of
    the world box [lo, hi] (the scene's), its shadow rays cast in ``precision``. A ray leaves
    from the shaded point towards the light, both in view space, and the occluders are there
    too, so each carries ``eps`` of its distance from the eye *whatever its direction*: unlike
    a silhouette (:func:`rounding_px`), which its rounding along the rays leaves in place, a
    shadow's edge moves by the whole of it. Perspective: ``eps |p| / pixel at p's depth``, at
    most ``eps H / (2 tan(fov_y / 2))`` times the secant of the view's corner, at any depth;
    orthographic: ``eps`` of the box's farthest corner from the eye over the pixel. In float32
    it passes 0.01 px past a zoom of a few hundred times (docs/shadows.md)."""
    if camera.orthographic:
        v = _corners(lo, hi) @ view_from_world[:3, :3].T + view_from_world[:3, 3]
        reach = float(np.linalg.norm(v, axis=1).max())
        return EPS[precision] * AMPLIFICATION * reach / pixel_size(camera, 0.0)
    hx, hy = camera.half_extent
    return EPS[precision] * AMPLIFICATION * float(np.sqrt(1.0 + hx * hx + hy * hy)) / pixel_size(camera, 1.0)


def out_of_view(camera, view_from_world, lo, hi) -> bool:
    """Whether the box [lo, hi] lies wholly outside one plane of the camera's view (a side, the
    near or the far plane), farther than float32's rounding of it could move it: no pixel can
    show it, so no precision need hold its silhouette."""
    lo, hi = np.asarray(lo, dtype=np.float64), np.asarray(hi, dtype=np.float64)
    if not (np.all(np.isfinite(lo)) and np.all(np.isfinite(hi))):
        return False
    v = _corners(lo, hi) @ view_from_world[:3, :3].T + view_from_world[:3, 3]
    margin = EPS[FLOAT32] * AMPLIFICATION * 4.0 * float(np.abs(v).max())     # any coordinate's rounding, twice
    hx, hy = camera.half_extent
    x, y, depth = v[:, 0], v[:, 1], -v[:, 2]
    if camera.orthographic:
        beyond = [x - hx, -x - hx, y - hy, -y - hy]
    else:               # signed distances to the side planes through the eye
        beyond = [(x - hx * depth) / np.hypot(1.0, hx), (-x - hx * depth) / np.hypot(1.0, hx),
                  (y - hy * depth) / np.hypot(1.0, hy), (-y - hy * depth) / np.hypot(1.0, hy)]
    beyond += [camera.near - depth, depth - camera.far]
    return any(bool(np.all(b > margin)) for b in beyond)


def holds(camera, view_from_world, lo, hi, curvature, precision: str) -> bool:
    """Whether ``precision``'s rounding holds the silhouette to :data:`BUDGET_PX` and the depth to
    :data:`BUDGET_DEPTH`."""
    return (rounding_px(camera, view_from_world, lo, hi, precision) <= BUDGET_PX
            and rounding_depth(camera, view_from_world, lo, hi, curvature, precision) <= BUDGET_DEPTH)


def choose(camera, view_from_world, lo, hi, *, curvature: float | None = None, double_available: bool = True,
           two_float_available: bool = False, where: str | None = None) -> str:
    """:data:`FLOAT32` where its rounding holds the silhouette to :data:`BUDGET_PX` and the depth
    to :data:`BUDGET_DEPTH`, else :data:`DOUBLE`; where the context has no double,
    :data:`TWO_FLOAT` where the pass has that variant and it holds, else :data:`TWIN`; an
    :class:`InputError` naming the limit where float64 cannot hold it either. An object no
    pixel can show (:func:`out_of_view`) is :data:`FLOAT32`, however far away."""
    if holds(camera, view_from_world, lo, hi, curvature, FLOAT32) or out_of_view(camera, view_from_world, lo, hi):
        return FLOAT32
    need = rounding_px(camera, view_from_world, lo, hi, DOUBLE)
    if need > BUDGET_PX:
        limit = need / BUDGET_PX * (np.tan(np.radians(camera.fov_y) / 2.0) if not camera.orthographic
                                    else camera.view_height)
        what = (f"fov_y {2.0 * np.degrees(np.arctan(limit)):.3g} degrees" if not camera.orthographic
                else f"height {limit:.3g}")
        raise InputError(f"the view is narrowed beyond what float64 holds to {BUDGET_PX:g} px: its rounding "
                         f"would move the silhouette by {need:.3g} px (the limit here is about {what})",
                         where=where, key="fov_y" if not camera.orthographic else "height")
    if double_available:
        return DOUBLE
    if two_float_available and holds(camera, view_from_world, lo, hi, curvature, TWO_FLOAT):
        return TWO_FLOAT
    return TWIN


__all__ = ["AMPLIFICATION", "BUDGET_PX", "DOUBLE", "EPS", "FLOAT32", "TWIN", "TWO_FLOAT", "choose", "holds",
           "nearest_depth", "out_of_view", "pixel_size", "rounding_px", "shadow_rounding_px"]
