// A member of an ellipsoid set (twin EllipsoidSet in gpuobjects/primitives/ellipsoids.py):
// the single ellipsoid of primitives/quadric.glsl, centre + M u with |u| <= 1.
#include <primitives/quadric.glsl>

// The Quadric of the ellipsoid with view-space centre and orthogonal semi-axis columns of M.
Quadric ellipsoid_quadric(real3 center, real3 m0, real3 m1, real3 m2) {
    Quadric q;
    q.anchor = center;
    q.ellipsoid = true;
    q.m[0] = m0;
    q.m[1] = m1;
    q.m[2] = m2;
    q.a_diag = real3(0.0);
    q.k = 0.0;
    q.a_off = real3(0.0);
    q.capped = true;
    q.q = real3(0.0);
    q.half_axis[0] = real3(0.0);
    q.half_axis[1] = real3(0.0);
    q.half_axis[2] = real3(0.0);
    return q;
}

// Whether a crossing of the ellipsoid (hits_quadric's, formed the same way) lies in t_range,
// without the Hits or the normals: the sets' exact shadow walk (lighting/set_occluders.glsl).
bool blocks_ellipsoid(RRay r, Quadric s, real2 t_range) {
    RRay unit_ray;
    real scale, t0, t1;
    if (!ellipsoid_roots(r, s, unit_ray, scale, t0, t1)) return false;
    real2 t = real2(t0, t1) / scale;
    return (t.x >= t_range.x && t.x <= t_range.y) || (t.y >= t_range.x && t.y <= t_range.y);
}
