"""Float64 twin of ``shaders/lighting/blinn_phong.glsl`` (see :mod:`gpuobjects.lighting`)."""

from __future__ import annotations

import numpy as np


def blinn_phong(positions, normals, view_dirs, albedo, specular, shininess, lights):
    """Shade surface points.

    Parameters
    ----------
    positions : (R, 3) float64, world space
    normals : (R, 3) float64, unit, already turned to face the viewer
    view_dirs : (R, 3) float64, unit, from the point towards the eye
    albedo : (R, 3) float64
    specular, shininess : (R,) float64
    lights : sequence of :class:`gpuobjects.lighting.Light`

    Returns
    -------
    (R, 3) float64 linear RGB
    """
    color = np.zeros_like(positions)
    for light in lights:
        radiance = light.radiance
        if light.type == "ambient":
            color += albedo * radiance
            continue
        if light.type == "directional":
            to_light = np.broadcast_to(-np.asarray(light.vector), positions.shape)
        else:
            to_light = np.asarray(light.vector) - positions
            to_light = to_light / np.linalg.norm(to_light, axis=-1, keepdims=True)
        n_dot_l = np.einsum("rk,rk->r", normals, to_light)
        half = to_light + view_dirs
        half = half / np.linalg.norm(half, axis=-1, keepdims=True)
        n_dot_h = np.maximum(np.einsum("rk,rk->r", normals, half), 0.0)
        lit = n_dot_l > 0.0
        spec = np.where(lit, specular * n_dot_h ** shininess, 0.0)
        diffuse = np.maximum(n_dot_l, 0.0)
        color += (albedo * diffuse[:, None] + spec[:, None]) * radiance
    return color
