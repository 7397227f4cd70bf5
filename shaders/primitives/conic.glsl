// Conic region [x y 1] C [x y 1]^T <= 0 of a plane (ellipse, parabola,
// hyperbola), clipped to |x| <= extent.x, |y| <= extent.y when unbounded;
// twin Conic in gpuobjects/primitives/conic.py. Bound: the rectangle around
// the region (the ellipse's principal rectangle, or the extent), widened by
// half a pixel.
#include <common/primitive.glsl>
#include <common/bounds.glsl>

#include <layout/conic.glsl>

real conic_value(Conic q, real x, real y) {
    return q.c0.x * x * x + 2.0 * q.c0.y * x * y + q.c1.x * y * y
         + 2.0 * (q.c0.z * x + q.c1.y * y) + q.c1.z;
}

bool intersect_conic(RRay r, Conic q, real2 t_range, out RHit h) {
    real3 n = normalize(cross(q.dual_u, q.dual_v));
    h = RHit(0.0, n);
    real t;
    real3 rel;
    if (!plane_hit(r, q.origin, n, t, rel)) return false;
    real x = dot(rel, q.dual_u);
    real y = dot(rel, q.dual_v);
    if (conic_value(q, x, y) > 0.0 || t < t_range.x || t > t_range.y) return false;
    if (q.clipped && (abs(x) > q.extent.x || abs(y) > q.extent.y)) return false;
    h.t = t;
    return true;
}

#ifndef PRECISE
BoundVertex conic_bound_vertex(Conic q, Camera cam, mat4 clip_from_view, int vertex) {
    int r = vertex / 6;
    if (r >= q.rects) return bound_culled();
    vec3 c[4];
    for (int k = 0; k < 4; ++k) {
        vec2 s = quad_xy(k);
        c[k] = q.rect_center[r] + s.x * q.rect_a[r] + s.y * q.rect_b[r];
    }
    int i = quad_corner(vertex);
    vec3 p = polygon_push(c[(i + 3) % 4], c[i], c[(i + 1) % 4], half_pixel_at(cam, length(c[i])));
    return bound_at(p, cam, clip_from_view);
}
#endif
