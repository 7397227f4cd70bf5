// Circle (disk): twin Circle in gpuobjects/primitives/planar.py.
// Bound: the circumscribed octagon in the disk's plane, widened by half a pixel.
#include <common/primitive.glsl>
#include <common/bounds.glsl>

#include <layout/circle.glsl>

bool intersect_circle(RRay r, Circle c, real2 t_range, out RHit h) {
    h = RHit(0.0, c.normal);
    real t;
    real3 rel;
    if (!plane_hit(r, c.center, c.normal, t, rel)) return false;
    if (dot(rel, rel) > c.radius * c.radius || t < t_range.x || t > t_range.y) return false;
    h.t = t;
    return true;
}

#ifndef PRECISE
BoundVertex circle_bound_vertex(Circle c, Camera cam, mat4 clip_from_view, int vertex) {
    vec3 e1, e2;
    plane_basis(c.normal, e1, e2);
    float a = (float(fan_corner(vertex)) + 0.5) * PI / 4.0;
    vec3 dir = cos(a) * e1 + sin(a) * e2;
    vec3 p = c.center + dir * (c.radius / cos(PI / 8.0));
    p += dir * (half_pixel_at(cam, length(p)) / cos(PI / 8.0));
    return bound_at(p, cam, clip_from_view);
}
#endif
