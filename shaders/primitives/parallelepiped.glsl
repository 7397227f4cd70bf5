// Parallelepiped: its six faces crossed by the line; twin
// Parallelepiped in gpuobjects/primitives/polytope.py. Bound: the back faces.
#include <common/primitive.glsl>
#include <common/bounds.glsl>

#include <layout/parallelepiped.glsl>

// Which faces the line passes through is decided from the corners (two
// watertight triangle tests per face), where it meets them from the slabs'
// planes: a sheared sliver's faces meet at tiny dihedral angles, where
// clipping by slabs would move its edges by float32's rounding of the
// normals divided by that angle (tetrahedron.glsl does the same).
Hits hits_parallelepiped(RRay r, Parallelepiped q) {
    Hits hs = no_hits();
    real3 corner[8];
    for (int k = 0; k < 8; ++k) {
        real3 s = real3(real(k & 1), real((k >> 1) & 1), real(k >> 2)) * 2.0 - 1.0;
        corner[k] = q.center + (s.x * q.half_edge[0] + s.y * q.half_edge[1] + s.z * q.half_edge[2]);
    }
    real2 span = real2(T_INF, -T_INF);     // nearest entry, farthest exit
    real3 n_in = real3(0.0), n_out = real3(0.0);
    for (int f = 0; f < 6; ++f) {
        int i = f >> 1;                 // slab i, side 0 (lo) or 1 (hi)
        int side = f & 1;
        int j = (i + 1) % 3, k = (i + 2) % 3;
        int base = side << i;
        int c00 = base, c10 = base | (1 << j), c11 = base | (1 << j) | (1 << k), c01 = base | (1 << k);
        if (!line_through_triangle(r, corner[c00], corner[c10], corner[c11]) &&
            !line_through_triangle(r, corner[c00], corner[c11], corner[c01])) continue;
        real3 n = side == 1 ? q.normal[i] : -q.normal[i];
        real den = dot(n, r.dir);
        if (den == 0.0) continue;
        real offset = side == 1 ? q.hi[i] : -q.lo[i];
        real t = (offset - dot(n, r.origin - q.ref)) / den;
        face_crossing(t, den, n, span, n_in, n_out);
    }
    return face_span_hits(span, n_in, n_out);
}

// intersect_parallelepiped and spans_parallelepiped over hits_parallelepiped (generated from CSG_LEAF):
#include <generated/casts/parallelepiped.glsl>

#ifndef PRECISE
BoundVertex parallelepiped_bound_vertex(Parallelepiped q, Camera cam, mat4 clip_from_view, int vertex) {
    return back_face_vertex(q.center, q.half_edge, cam, clip_from_view, vertex);
}
#endif
