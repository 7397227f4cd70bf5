// Cylinder: twin Cylinder in gpuobjects/primitives/axial.py (shared solver in axial.glsl).
#include <primitives/axial.glsl>

struct Cylinder {
    Axial shape;        // r0 == r1
};

Cylinder unpack_cylinder(vec4 p[PRIM_VEC4S]) {
    return Cylinder(unpack_axial(p));
}

Hits hits_cylinder(Ray r, Cylinder c) {
    return axial_hits(r, c.shape);
}

bool intersect_cylinder(Ray r, Cylinder c, vec2 t_range, out Hit h) {
    return hits_first(axial_hits(r, c.shape), t_range, h);
}

int spans_cylinder(Ray r, Cylinder c, out Span s[2]) {
    return hits_spans(axial_hits(r, c.shape), s);
}

BoundVertex cylinder_bound_vertex(Cylinder c, Camera cam, mat4 clip_from_view, int vertex) {
    return axial_bound_vertex(c.shape, cam, vertex);
}
