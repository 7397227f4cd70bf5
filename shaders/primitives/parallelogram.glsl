// Parallelogram: twin Parallelogram in gpuobjects/primitives/planar.py.
// Bound: the parallelogram widened by half a pixel.
#include <common/primitive.glsl>
#include <common/bounds.glsl>

#include <layout/parallelogram.glsl>

bool intersect_parallelogram(RRay r, Parallelogram q, real2 t_range, out RHit h) {
    real3 n = q.normal;
    h = RHit(0.0, n);
    real t;
    real3 rel;
    if (!plane_hit(r, q.corner, n, t, rel)) return false;
    real a = dot(rel, q.dual1);
    real b = dot(rel, q.dual2);
    if (a < 0.0 || a > 1.0 || b < 0.0 || b > 1.0 || t < t_range.x || t > t_range.y) return false;
    h.t = t;
    return true;
}

#ifndef PRECISE
BoundVertex parallelogram_bound_vertex(Parallelogram q, Camera cam, mat4 clip_from_view, int vertex) {
    vec3 c[4] = vec3[4](q.corner, q.corner + q.edge1, q.corner + q.edge1 + q.edge2, q.corner + q.edge2);
    int i = quad_corner(vertex);
    vec3 p = polygon_push(c[(i + 3) % 4], c[i], c[(i + 1) % 4], half_pixel_at(cam, length(c[i])));
    return bound_at(p, cam, clip_from_view);
}
#endif
