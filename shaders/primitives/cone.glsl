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

// intersect_cone and spans_cone over hits_cone (generated from CSG_LEAF):
#include <generated/casts/cone.glsl>

#ifndef PRECISE
BoundVertex cone_bound_vertex(Cone c, Camera cam, mat4 clip_from_view, int vertex) {
    return axial_bound_vertex(cone_axial(c), cam, vertex);
}
#endif
