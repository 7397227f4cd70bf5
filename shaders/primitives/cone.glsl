// Cone (truncated, or with an apex where a radius is 0): twin Cone in
// gpuobjects/primitives/axial.py (shared solver in axial.glsl).
#include <primitives/axial.glsl>

struct Cone {
    Axial shape;
};

Cone unpack_cone(vec4 p[PRIM_VEC4S]) {
    return Cone(unpack_axial(p));
}

Hits hits_cone(Ray r, Cone c) {
    return axial_hits(r, c.shape);
}

bool intersect_cone(Ray r, Cone c, vec2 t_range, out Hit h) {
    return hits_first(axial_hits(r, c.shape), t_range, h);
}

int spans_cone(Ray r, Cone c, out Span s[2]) {
    return hits_spans(axial_hits(r, c.shape), s);
}

BoundVertex cone_bound_vertex(Cone c, Camera cam, mat4 clip_from_view, int vertex) {
    return axial_bound_vertex(c.shape, cam, vertex);
}
