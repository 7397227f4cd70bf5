// Cone (truncated, or with an apex where a radius is 0): twin Cone in
// gpuobjects/primitives/cone.py (shared solver in axial.glsl).
#include <primitives/axial.glsl>
#include <layout/cone.glsl>

Axial cone_axial(Cone c) {
    return Axial(c.mid, c.half_length, c.axis, c.capped, c.r0, c.r1);
}

Hits hits_cone(RRay r, Cone c) {
    return axial_hits(r, cone_axial(c));
}

bool intersect_cone(RRay r, Cone c, real2 t_range, out RHit h) {
    return hits_first(axial_hits(r, cone_axial(c)), t_range, h);
}

int spans_cone(RRay r, Cone c, out Span s[2]) {
    return hits_spans(axial_hits(r, cone_axial(c)), s);
}

#ifndef PRECISE
BoundVertex cone_bound_vertex(Cone c, Camera cam, mat4 clip_from_view, int vertex) {
    return axial_bound_vertex(cone_axial(c), cam, vertex);
}
#endif
