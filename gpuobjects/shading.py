"""Float64 twin of the shading in ``shaders/lighting/`` (the model is
written out in :mod:`gpuobjects.lighting`).

Every function is vectorised over R rays or surface points and mirrors one
GLSL function: :func:`blinn_phong` (``blinn_phong.glsl``), :func:`schlick`,
:func:`dielectric_fresnel`, :func:`reflect`, :func:`refract`
(``optics.glsl``; ``reflect``/``refract`` are GLSL's built-ins),
:func:`interior_exit` (``refraction.glsl``) and :func:`shade`
(``shade.glsl``).

Where refracted light goes
--------------------------
* A closed solid (sphere, ellipsoid, bounded quadric, cylinder, cone, box,
  parallelepiped, tetrahedron): the paper's two interfaces. The ray refracts
  in, meets the solid again from inside at its own exit crossing, refracts
  out and looks up the environment. Under total internal reflection at the
  exit it reflects and meets the solid again, up to :data:`MAX_INTERNAL`
  times; Fresnel's partial reflection at the exit is not followed.
* A surface without inside (circle, triangle, parallelogram, conic, an open
  quadric): an infinitely thin sheet, through which light passes straight.
* A mesh: the fragment shader sees one interface only, so light leaves in
  the direction refracted at the surface (what rasterisers do).
* The eye inside a solid: the seen surface is an exit, one interface.
"""

from __future__ import annotations

import numpy as np

MAX_INTERNAL = 4
"""Internal crossings followed inside a solid (= ``MAX_INTERNAL`` in ``refraction.glsl``)."""


def _dot(a, b):
    return np.einsum("rk,rk->r", a, b)


def blinn_phong(positions, normals, view_dirs, albedo, specular, shininess, lights, visibility=None):
    """Diffuse (with ambient) and specular Blinn-Phong terms.

    Parameters
    ----------
    positions : (R, 3) float64, world space
    normals : (R, 3) float64, unit, already turned to face the viewer
    view_dirs : (R, 3) float64, unit, from the point towards the eye
    albedo : (R, 3) float64
    specular, shininess : (R,) float64
    lights : sequence of :class:`gpuobjects.lighting.Light`
    visibility : sequence (one per light) of (R,) float64 in [0, 1] or None: the share of
        each point's light that arrives (shadows, :func:`gpuobjects.reference.light_visibility`);
        None: all of it

    Returns
    -------
    diffuse, specular : (R, 3) float64 linear RGB
    """
    diffuse = np.zeros_like(positions)
    spec_sum = np.zeros_like(positions)
    for i, light in enumerate(lights):
        radiance = light.radiance
        if light.type == "ambient":
            diffuse += albedo * radiance
            continue
        if light.type == "directional":
            to_light = np.broadcast_to(-np.asarray(light.vector), positions.shape)
        else:
            to_light = np.asarray(light.vector) - positions
            to_light = to_light / np.linalg.norm(to_light, axis=-1, keepdims=True)
        n_dot_l = _dot(normals, to_light)
        half = to_light + view_dirs
        half = half / np.linalg.norm(half, axis=-1, keepdims=True)
        n_dot_h = np.maximum(_dot(normals, half), 0.0)
        lit = n_dot_l > 0.0
        spec = np.where(lit, specular * n_dot_h ** shininess, 0.0)
        if visibility is not None and visibility[i] is not None:
            radiance = visibility[i][:, None] * radiance
        diffuse += albedo * np.maximum(n_dot_l, 0.0)[:, None] * radiance
        spec_sum += spec[:, None] * radiance
    return diffuse, spec_sum


def schlick(cos, f0):
    """Schlick's approximation: ``f0 + (1 - f0) (1 - cos)**5``, cos clamped to [0, 1]."""
    m = 1.0 - np.clip(cos, 0.0, 1.0)
    return f0 + (1.0 - f0) * m ** 5


def dielectric_fresnel(cos_i, eta_i, eta_t):
    """Reflected share of unpolarised light at a dielectric interface met
    from the side of index ``eta_i`` at incidence cosine ``cos_i``.

    Fresnel's equations (not Schlick's fit, which is not 0 at grazing when
    both indices are equal): ``((n_i c_i - n_t c_t)^2 / (n_i c_i + n_t c_t)^2
    + (n_t c_i - n_i c_t)^2 / (n_t c_i + n_i c_t)^2) / 2``; 1 under total
    internal reflection; ``((n - 1) / (n + 1))^2`` at normal incidence.
    """
    cos_i = np.clip(cos_i, 0.0, 1.0)
    eta_i, eta_t, cos_i = np.broadcast_arrays(np.asarray(eta_i, dtype=np.float64),
                                              np.asarray(eta_t, dtype=np.float64), cos_i)
    sin2_t = (eta_i / eta_t) ** 2 * (1.0 - cos_i ** 2)
    cos_t = np.sqrt(np.maximum(1.0 - sin2_t, 0.0))
    ds = eta_i * cos_i + eta_t * cos_t
    dp = eta_t * cos_i + eta_i * cos_t
    with np.errstate(invalid="ignore", divide="ignore"):
        rs = np.where(ds > 0.0, (eta_i * cos_i - eta_t * cos_t) / ds, 1.0)
        rp = np.where(dp > 0.0, (eta_t * cos_i - eta_i * cos_t) / dp, 1.0)
    return np.where(sin2_t >= 1.0, 1.0, 0.5 * (rs ** 2 + rp ** 2))


def reflect(d, n):
    """GLSL ``reflect``: ``d - 2 (n.d) n``."""
    return d - 2.0 * _dot(n, d)[:, None] * n


def refract(d, n, eta):
    """GLSL ``refract``: ``d`` through the interface with unit normal ``n``
    (facing against ``d``), ``eta = eta_i / eta_t``. Returns (directions,
    total): zero vectors where ``total`` (total internal reflection)."""
    eta = np.broadcast_to(np.asarray(eta, dtype=np.float64), (len(d),))
    cos = _dot(n, d)
    k = 1.0 - eta ** 2 * (1.0 - cos ** 2)
    total = k < 0.0
    out = eta[:, None] * d - (eta * cos + np.sqrt(np.maximum(k, 0.0)))[:, None] * n
    out[total] = 0.0
    return out, total


def interior_exit(hits, points, dirs, ior, max_internal=MAX_INTERNAL):
    """Follow rays inside a closed solid to where they leave it.

    Parameters
    ----------
    hits : callable (origins, dirs, rows) -> (t (R', K), n (R', K, 3))
        Every crossing of the solid along each line, sorted, with outward
        normals (``Primitive.hits``); ``rows`` says which of the R rays
        the R' lines are (a sphere set's rays each meet their own sphere).
    points : (R, 3) float64, on the surface
    dirs : (R, 3) float64, unit, pointing into the solid
    ior : (R,) or float, index inside (outside is 1)

    Returns
    -------
    out_dirs : (R, 3) unit direction of the light leaving the solid (the
        last direction inside where it has not left after ``max_internal``
        crossings)
    reflections : (R,) int, total internal reflections on the way
    """
    ior = np.broadcast_to(np.asarray(ior, dtype=np.float64), (len(points),))
    origin = points.copy()
    d = dirs.copy()
    inside = np.ones(len(points), dtype=bool)
    reflections = np.zeros(len(points), dtype=np.int64)
    for _ in range(max_internal):
        idx = np.flatnonzero(inside)
        if len(idx) == 0:
            break
        t, n = hits(origin[idx], d[idx], idx)
        with np.errstate(invalid="ignore"):
            leaving = (t > 0.0) & np.isfinite(t) & (np.einsum("rkc,rc->rk", n, d[idx]) > 0.0)
        found = leaving.any(axis=1)
        k = np.argmax(leaving, axis=1)
        lost = idx[~found]
        inside[lost] = False            # no exit found (rounding at a grazing edge): keep the direction
        idx, k = idx[found], k[found]
        rows = np.flatnonzero(found)
        q = origin[idx] + t[rows, k, None] * d[idx]
        nq = n[rows, k]
        out, total = refract(d[idx], -nq, ior[idx])
        bounced = reflect(d[idx], -nq)
        origin[idx] = q
        d[idx] = np.where(total[:, None], bounced, out)
        reflections[idx] += total
        inside[idx[~total]] = False
    norm = np.linalg.norm(d, axis=-1, keepdims=True)
    return d / norm, reflections


def shade(positions, facing_normals, dirs, material, lights, environment, transmitted=None, entering=None,
          visibility=None):
    """The whole model of :mod:`gpuobjects.lighting` for surface points of one material.

    Parameters
    ----------
    positions : (R, 3) world-space hit points
    facing_normals : (R, 3) unit normals turned to face the eye
    dirs : (R, 3) unit incoming ray directions
    material : :class:`gpuobjects.lighting.Material`
    environment : callable (R, 3) directions -> (R, 3) radiance
    transmitted : (R, 3) directions in which refracted light leaves the
        object (needed when the material refracts)
    entering : (R,) bool, the ray enters the object's inside here (the
        outward normal faces the eye); needed when the material refracts
    visibility : per light, the share of it each point receives (see :func:`blinn_phong`)
    """
    r = len(positions)
    albedo = np.broadcast_to(np.asarray(material.color, dtype=np.float64), (r, 3))
    diffuse, specular = blinn_phong(positions, facing_normals, -dirs, albedo,
                                    np.full(r, material.specular), np.full(r, material.shininess), lights, visibility)
    color = diffuse
    cos = _dot(facing_normals, -dirs)
    if material.uses_environment:
        mirror = environment(reflect(dirs, facing_normals))
    if material.uses_reflection:
        w = schlick(cos, material.reflect)[:, None]
        color = (1.0 - w) * color + w * mirror
    if material.uses_refraction:
        eta_i = np.where(entering, 1.0, material.ior)
        eta_t = np.where(entering, material.ior, 1.0)
        f = dielectric_fresnel(cos, eta_i, eta_t)[:, None]
        seen = (1.0 - f) * environment(transmitted) + f * mirror
        color = (1.0 - material.refract) * color + material.refract * seen
    return color + specular
