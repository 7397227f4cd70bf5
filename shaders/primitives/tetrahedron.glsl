// Tetrahedron: its four faces crossed by the line; twin
// Tetrahedron in gpuobjects/primitives/polytope.py. Bound: the back faces.
#include <common/primitive.glsl>
#include <common/bounds.glsl>

#include <layout/tetrahedron.glsl>

// Which faces the line passes through is decided from the vertices (the
// watertight triangle test), where it meets them from the planes (offsets
// formed in float64): a sliver's faces meet at tiny dihedral angles, and
// clipping by half-spaces would move its edges by float32's rounding of the
// normals divided by that angle.
const int TETRA_FACES[12] = int[12](1, 2, 3, 0, 3, 2, 0, 1, 3, 0, 2, 1);

Hits hits_tetrahedron(RRay r, Tetrahedron q) {
    real2 span = real2(T_INF, -T_INF);     // nearest entry, farthest exit
    real3 n_in = real3(0.0), n_out = real3(0.0);
    for (int i = 0; i < 4; ++i) {
        if (!line_through_triangle(r, q.vertex[TETRA_FACES[3 * i]], q.vertex[TETRA_FACES[3 * i + 1]],
                                   q.vertex[TETRA_FACES[3 * i + 2]])) continue;
        real3 n = q.plane[i].xyz;
        real den = dot(n, r.dir);
        if (den == 0.0) continue;
        real t = (q.plane[i].w - dot(n, r.origin - q.ref)) / den;
        face_crossing(t, den, n, span, n_in, n_out);
    }
    return face_span_hits(span, n_in, n_out);
}

// intersect_tetrahedron and spans_tetrahedron over hits_tetrahedron (generated from CSG_LEAF):
#include <generated/casts/tetrahedron.glsl>

#ifndef PRECISE
// Faces as in Tetrahedron.FACES: face i is opposite vertex i. Scaling about
// the incentre by 1 + m / inradius moves every face out by m (half a pixel).
BoundVertex tetrahedron_bound_vertex(Tetrahedron q, Camera cam, mat4 clip_from_view, int vertex) {
    int face = vertex / 3;
    vec3 corner = q.vertex[TETRA_FACES[face * 3]];
    if (faces_viewer(q.plane[face].xyz, corner)) return bound_culled();
    vec3 p = q.vertex[TETRA_FACES[vertex]];
    float margin = half_pixel_at(cam, length(p));
    return bound_at(q.incenter + (p - q.incenter) * (1.0 + margin / q.inradius), cam, clip_from_view);
}
#endif
