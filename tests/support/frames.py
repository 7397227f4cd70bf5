"""A GL frame against the float64 twin, per pixel."""

from __future__ import annotations

import numpy as np

from gpuobjects import render_reference
from gpuobjects.reference import unstable_pixels

from .tolerances import COLOR_TOL, DEPTH_RTOL, EDGE_BAND_PX, MIN_COMPARED_PX, NORMAL_DEG, SHADING_TOL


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


def raster_band(renderer) -> float:
    """Pixels a rasterised mesh edge may move: GL snaps vertices to 2**-GL_SUBPIXEL_BITS px
    (read from the context)."""
    return 2.0 ** -int(renderer.ctx.info.get("GL_SUBPIXEL_BITS", 4))


class EdgeBand:
    """The twin's edge band of ``sc`` (:func:`gpuobjects.reference.unstable_pixels` with these
    options), cast only when a difference first needs it: 9 to 17 casts of the twin, which
    through a large set take seconds, for frames that mostly agree at every pixel."""

    def __init__(self, sc, **options):
        self.sc, self.options, self._mask = sc, options, None

    @property
    def mask(self) -> np.ndarray:
        if self._mask is None:
            self._mask = unstable_pixels(self.sc, **self.options)
        return self._mask

    def off(self, differ: np.ndarray) -> np.ndarray:
        """``differ & ~mask``: the pixels of ``differ`` the band does not excuse."""
        return differ & ~self.mask if differ.any() else differ


def drawn_with_pass(renderer, sc, of_pass):
    """Draw ``sc`` once; the frame and ``of_pass(p)`` of its first object's pass ``p``, read
    before the scene's buffers are released (the path or precision it chose, its counters)."""
    gpu = renderer.prepare(sc)
    try:
        target = renderer.target(sc.camera.width, sc.camera.height)
        renderer.draw(gpu, sc.camera, target)
        return target.read(sc.camera), of_pass(gpu.passes[0])
    finally:
        gpu.release()


def check_against_twin(renderer, sc, *, depth_rtol=DEPTH_RTOL, min_pixels=MIN_COMPARED_PX, color_tol=COLOR_TOL,
                       normal_deg=NORMAL_DEG, margin_px=1):
    """Render ``sc`` on GL and in float64; assert the frame contract per pixel.

    * coverage and visible object equal the twin's at every pixel whose
      centre is not within EDGE_BAND_PX of a silhouette or occlusion edge;
    * depth, normal and colour equal the twin's at pixels ``margin_px``
      away from any such edge.
    Returns (frame, reference, mask of compared pixels).
    """
    frame = renderer.render(sc, normals=True)
    ref = render_reference(sc)
    band = EdgeBand(sc, eps_px=EDGE_BAND_PX, raster_eps_px=raster_band(renderer))
    mismatch = band.off(frame.object_id != ref.object_id)
    assert not mismatch.any(), (
        f"{mismatch.sum()} pixels show another object than the twin, e.g. at {np.argwhere(mismatch)[:5].tolist()}")
    mask = interior(ref.object_id, margin_px) & (ref.object_id > 0)
    assert mask.sum() >= min_pixels, f"only {mask.sum()} pixels compared"
    rel = relative_depth_error(frame, ref, mask)
    assert rel.max() <= depth_rtol, f"depth error {rel.max():.3g} > {depth_rtol:g}"
    assert normal_error_deg(frame, ref, mask).max() <= normal_deg
    color_err = np.abs(frame.color[mask, :3] - ref.color[mask, :3]).max()
    assert color_err <= color_tol, f"colour differs by {color_err * 255:.2f}/255"
    assert np.all(np.isfinite(frame.color)) and np.all(frame.color[~frame.coverage, 3] == 0.0)
    assert np.all(np.isinf(frame.depth[~frame.coverage]))
    return frame, ref, mask


def twin_color_unstable(sc, ref, eps_px=1e-3, tol=SHADING_TOL):
    """Pixels whose twin colour changes by more than ``tol`` within
    ``eps_px`` of the centre: where a refracted path crosses an edge of the
    solid inside, a float32 caster may take the other side."""
    out = np.zeros(ref.object_id.shape, dtype=bool)
    for a in np.arange(4) * (np.pi / 2) + np.pi / 4:
        other = render_reference(sc, offset=(eps_px * np.cos(a), eps_px * np.sin(a)))
        out |= np.abs(other.color[..., :3] - ref.color[..., :3]).max(axis=-1) > tol
        out |= other.object_id != ref.object_id
    return out


def compare_colour(renderer, sc, *, margin_px=2, min_fraction=0.9, tol=SHADING_TOL):
    """GL colour equals the twin's within ``tol`` at every pixel ``margin_px``
    from an edge whose twin colour is stable; returns (frame, ref, compared)."""
    frame = renderer.render(sc)
    ref = render_reference(sc)
    inside = interior(ref.object_id, margin_px) & (ref.object_id > 0)
    background = erode(ref.object_id == 0, margin_px)
    stable = ~twin_color_unstable(sc, ref)
    compared = (inside | background) & stable
    assert compared[inside].mean() >= min_fraction, f"only {compared[inside].mean():.1%} of inner pixels stable"
    err = np.abs(frame.color[..., :3] - ref.color[..., :3]).max(axis=-1)
    assert err[compared].max() <= tol, (
        f"colour off by {err[compared].max() * 255:.2f}/255 at {np.argwhere(err > tol)[:4].tolist()}")
    return frame, ref, compared


__all__ = ["EdgeBand", "check_against_twin", "compare_colour", "twin_color_unstable", "erode", "interior",
           "normal_error_deg", "raster_band", "relative_depth_error"]
