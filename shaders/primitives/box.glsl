// Box: centre, unit axes and half extents; the slab test in the box's own
// frame (Majercik et al. 2018, pbrt), twin Box in gpuobjects/primitives/polytope.py.
// Bound: the back faces (front faces culled in the vertex stage).
#include <common/primitive.glsl>
#include <common/bounds.glsl>

struct Box {
    vec3 center;        // view space
    vec3 axis[3];       // unit
    vec3 half_extents;
    vec3 ref;           // the slabs: lo[i] <= dot(axis[i], x - ref) <= hi[i] (slab_hits)
    vec3 lo;
    vec3 hi;
};

Box unpack_box(vec4 p[PRIM_VEC4S]) {
    return Box(p[0].xyz, vec3[3](p[1].xyz, p[2].xyz, p[3].xyz), vec3(p[1].w, p[2].w, p[3].w),
               p[4].xyz, vec3(p[5].x, p[5].z, p[6].x), vec3(p[5].y, p[5].w, p[6].y));
}

Hits hits_box(Ray r, Box b) {
    return slab_hits(r, b.ref, b.axis, b.lo, b.hi);
}

bool intersect_box(Ray r, Box b, vec2 t_range, out Hit h) {
    return hits_first(hits_box(r, b), t_range, h);
}

int spans_box(Ray r, Box b, out Span s[2]) {
    return hits_spans(hits_box(r, b), s);
}

BoundVertex box_bound_vertex(Box b, Camera cam, mat4 clip_from_view, int vertex) {
    vec3 h[3] = vec3[3](b.axis[0] * b.half_extents.x, b.axis[1] * b.half_extents.y,
                        b.axis[2] * b.half_extents.z);
    return back_face_vertex(b.center, h, cam, clip_from_view, vertex);
}
