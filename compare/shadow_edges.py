"""Where a shadow's edge lies, on GL against the float64 twin (docs/shadows.md).

A light's visibility as GL drew it is read from three frames of the same view: the light
with its shadows, the light without them, and the light taken away; per pixel
``v = (shadowed - none) / (unshadowed - none)``, 1 lit and 0 in shadow. The twin's is
:func:`gpuobjects.reference.visibility_frame`. The **edge error** of a frame is the number of
pixels whose side of the edge differs (``v < 0.5`` against the twin's) over the length of the
twin's edge in pixels: the mean distance, in pixels, between GL's edge and the exact one
(0 when every pixel is on its side). The zoom demo's shadow mode
(``gpuobjects zoom --at`` a shadow pixel, :mod:`gpuobjects.compare.zoom`) and
docs/shadows_table.py measure it.
"""

from __future__ import annotations

from dataclasses import replace

import numpy as np

from ..reference import light_visibility, trace, visibility_frame
from ..scene import Scene
from .metrics import rays_at


def with_light(scene, light: int, **changes) -> Scene:
    """``scene`` with light ``light`` changed (``shadow``, ``shadow_resolution``), or removed
    (``changes`` = {"remove": True})."""
    lights = list(scene.lights)
    if changes.pop("remove", False):
        del lights[light]
    else:
        lights[light] = replace(lights[light], **changes)
    return replace(scene, lights=tuple(lights))


def gl_visibility(renderer, scene, light: int, camera=None, frames=None) -> np.ndarray:
    """(H, W) light ``light``'s visibility as GL drew it (module docstring), NaN where the
    light adds nothing (background, surfaces facing away). ``frames``: the three frames
    (shadowed, unshadowed, without the light) when already drawn."""
    camera = camera or scene.camera
    if frames is None:
        frames = (renderer.render(scene, camera), renderer.render(with_light(scene, light, shadow="none"), camera),
                  renderer.render(with_light(scene, light, remove=True), camera))
    shadowed, lit, dark = (f.color[..., :3].sum(axis=-1).astype(np.float64) for f in frames)
    direct = lit - dark
    with np.errstate(invalid="ignore", divide="ignore"):
        v = (shadowed - dark) / direct
    v[~(direct > 1e-3)] = np.nan
    return v


def edge_length(mask: np.ndarray) -> int:
    """Pixels on the edge of ``mask`` (each pixel with a 4-neighbour on the other side)."""
    edge = np.zeros(mask.shape, dtype=bool)
    edge[:, 1:] |= mask[:, 1:] != mask[:, :-1]
    edge[:, :-1] |= mask[:, 1:] != mask[:, :-1]
    edge[1:, :] |= mask[1:, :] != mask[:-1, :]
    edge[:-1, :] |= mask[1:, :] != mask[:-1, :]
    return int(edge.sum() // 2)


def edge_error(renderer, scene, light: int, camera=None) -> dict:
    """GL's shadow edge against the twin's in ``camera``'s frame: ``edge_error_px`` (mean),
    ``wrong_px``, ``edge_px``, and ``receiving_px`` (pixels where the light shows)."""
    camera = camera or scene.camera
    gl = gl_visibility(renderer, scene, light, camera)
    twin = visibility_frame(scene, camera, light)
    seen = np.isfinite(gl) & np.isfinite(twin)
    shadow_twin = twin < 0.5
    wrong = seen & ((gl < 0.5) != shadow_twin)
    length = edge_length(np.where(seen, shadow_twin, False))
    return {"edge_error_px": float(wrong.sum()) / max(length, 1), "wrong_px": int(wrong.sum()),
            "edge_px": length, "receiving_px": int(seen.sum())}


def edge_point(scene, light: int, at, camera=None, steps: int = 60) -> np.ndarray:
    """The world point of light ``light``'s shadow edge nearest window point ``at`` (x, y in
    pixels from the top-left corner, as ``--at``) along its row: the twin's visibility,
    bisected between ``at`` and the nearest pixel of the row on the edge's other side."""
    camera = camera or scene.camera
    x, y = float(at[0]), float(at[1])
    shine = [scene.lights[light]]

    def side(col):
        o, d = rays_at(camera, np.array([col]), np.array([y]))
        t, k, *_ = trace(scene, camera, rays=(o.reshape(1, 1, 3), d.reshape(1, 1, 3)))
        if k[0] < 0:
            return None, None
        p = o[0] + t[0] * d[0]
        return bool(light_visibility(scene, p[None], camera.eye, lights=shine, receivers=k[0])[0][0] < 0.5), p

    here, point = side(x)
    if here is None:
        raise ValueError(f"pixel ({x:g}, {y:g}) shows no surface")
    cols = np.arange(camera.width) + 0.5
    other = next((c for c in sorted(cols, key=lambda c: abs(c - x)) if side(c)[0] is (not here)), None)
    if other is None:
        raise ValueError(f"no edge of light {light}'s shadow on row {y:g} of the frame")
    lo, hi = x, float(other)
    for _ in range(steps):
        mid = 0.5 * (lo + hi)
        s, p = side(mid)
        if s is None:
            break
        if s == here:
            lo = mid
        else:
            hi, point = mid, p
    return point
