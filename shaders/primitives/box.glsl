// Box: centre, unit axes and half extents; the slab test in the box's own
// frame (Majercik et al. 2018, pbrt), twin Box in gpuobjects/primitives/polytope.py.
// Bound: the back faces (front faces culled in the vertex stage).
#include <common/primitive.glsl>
#include <common/bounds.glsl>

#include <layout/box.glsl>

Hits hits_box(RRay r, Box b) {
    return slab_hits(r, b.ref, b.axis, b.lo, b.hi);
}

// intersect_box and spans_box over hits_box (generated from CSG_LEAF):
#include <generated/casts/box.glsl>

#ifndef PRECISE
BoundVertex box_bound_vertex(Box b, Camera cam, mat4 clip_from_view, int vertex) {
    vec3 h[3] = vec3[3](b.axis[0] * b.half_extents.x, b.axis[1] * b.half_extents.y,
                        b.axis[2] * b.half_extents.z);
    return back_face_vertex(b.center, h, cam, clip_from_view, vertex);
}
#endif
