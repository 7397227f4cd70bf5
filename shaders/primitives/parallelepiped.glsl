// Parallelepiped: three slabs with non-orthogonal normals; twin
// Parallelepiped in gpuobjects/primitives/polytope.py. Bound: the back faces.
#include <common/primitive.glsl>
#include <common/bounds.glsl>

struct Parallelepiped {
    vec3 center;        // view space
    vec3 normal[3];     // unit face normals: |dot(normal[i], x - center)| <= width[i]
    vec3 width;
    vec3 half_edge[3];  // edge_i / 2
};

Parallelepiped unpack_parallelepiped(vec4 p[PRIM_VEC4S]) {
    return Parallelepiped(p[0].xyz, vec3[3](p[1].xyz, p[2].xyz, p[3].xyz), vec3(p[1].w, p[2].w, p[3].w),
                          vec3[3](p[4].xyz, p[5].xyz, p[6].xyz));
}

Hits hits_parallelepiped(Ray r, Parallelepiped q) {
    return slab_hits(r, q.center, q.normal, q.width);
}

bool intersect_parallelepiped(Ray r, Parallelepiped q, vec2 t_range, out Hit h) {
    return hits_first(hits_parallelepiped(r, q), t_range, h);
}

int spans_parallelepiped(Ray r, Parallelepiped q, out Span s[2]) {
    return hits_spans(hits_parallelepiped(r, q), s);
}

BoundVertex parallelepiped_bound_vertex(Parallelepiped q, Camera cam, mat4 clip_from_view, int vertex) {
    return back_face_vertex(q.center, q.half_edge, cam, clip_from_view, vertex);
}
