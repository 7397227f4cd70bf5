// Triangle: the watertight test of Woop, Benthin and Wald (JCGT 2013);
// twin watertight_triangle in gpuobjects/primitives/planar.py.
// Bound: the triangle, each edge moved out by half a pixel (the paper's
// "one pixel wider triangle").
#include <common/primitive.glsl>
#include <common/bounds.glsl>

#include <layout/triangle.glsl>

bool intersect_triangle(RRay r, Triangle tri, real2 t_range, out RHit h) {
    h = RHit(0.0, tri.normal);
    if (!line_through_triangle(r, tri.v0, tri.v1, tri.v2)) return false;
    // t from the plane rather than from the barycentric weights: for a sliver
    // their sum is a small difference of products, off by percents.
    real den = dot(tri.normal, r.dir);
    if (den == 0.0) return false;
    real t = dot(tri.normal, tri.v0 - r.origin) / den;
    if (t < t_range.x || t > t_range.y) return false;
    h.t = t;
    return true;
}

#ifndef PRECISE
BoundVertex triangle_bound_vertex(Triangle tri, Camera cam, mat4 clip_from_view, int vertex) {
    vec3 v[3] = vec3[3](tri.v0, tri.v1, tri.v2);
    int i = vertex % 3;
    vec3 cur = v[i];
    vec3 p = polygon_push(v[(i + 2) % 3], cur, v[(i + 1) % 3], half_pixel_at(cam, length(cur)));
    return bound_at(p, cam, clip_from_view);
}
#endif
