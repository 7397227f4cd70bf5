// Cylinder: twin Cylinder in gpuobjects/primitives/cylinder.py (shared solver in axial.glsl).
#include <primitives/axial.glsl>
#include <layout/cylinder.glsl>

// axial_hits with equal radii, written out: the same closest-approach
// quadratic (with k = 0 its coefficients are identical), one lateral piece
// only, and the crossings stored at fixed places instead of inserted. This
// is the form CSG leans on: three bores cost what one did before.
Hits hits_cylinder(RRay r, Cylinder s) {
    Hits hs = no_hits();
    real3 a = s.axis;
    AXIS_FRAME(s.mid, a);
    real2 p0, p1;
    quadratic_region(dot(dp, dp), dot(fp, dp), dot(fp, fp) - s.radius * s.radius, p0, p1);
    if (p0.x > p0.y) return hs;                 // a = |dp|^2 >= 0: one piece at most
    real2 clip;
    bool upper;
    if (!slab(-s.half_length - fa, s.half_length - fa, da, clip, upper)) return hs;
    real3 n_in = upper ? a : -a;
    real3 n_lo = normalize(fp + p0.x * dp);      // the lateral normal: the offset from the axis
    real3 n_hi = normalize(fp + p0.y * dp);
    if (s.capped) {
        real t0 = max(p0.x, clip.x);
        real t1 = min(p0.y, clip.y);
        if (t0 > t1) return hs;
        hs.count = 2;
        hs.t[0] = t0 + tc;
        hs.n[0] = p0.x >= clip.x ? n_lo : n_in;
        hs.t[1] = t1 + tc;
        hs.n[1] = p0.y <= clip.y ? n_hi : -n_in;
        return hs;
    }
    bool lo_in = abs(p0.x) < T_INF && p0.x >= clip.x && p0.x <= clip.y;
    bool hi_in = abs(p0.y) < T_INF && p0.y >= clip.x && p0.y <= clip.y;
    if (lo_in) hits_add(hs, p0.x + tc, n_lo);
    if (hi_in) hits_add(hs, p0.y + tc, n_hi);
    return hs;
}

// intersect_cylinder and spans_cylinder over hits_cylinder (generated from CSG_LEAF):
#include <generated/casts/cylinder.glsl>

// Whether a crossing of hits_cylinder lies in t_range, the same crossings formed the same way,
// without the Hits (arrays the compiler keeps in memory) or the normals: what the sets' exact
// shadow walk asks of each cylinder it meets (lighting/set_occluders.glsl), where
// intersect_cylinder cost 20 times the walk itself on llvmpipe.
bool blocks_cylinder(RRay r, Cylinder s, real2 t_range) {
    real3 a = s.axis;
    AXIS_FRAME(s.mid, a);
    real2 p0, p1;
    quadratic_region(dot(dp, dp), dot(fp, dp), dot(fp, fp) - s.radius * s.radius, p0, p1);
    if (p0.x > p0.y) return false;
    real2 clip;
    bool upper;
    if (!slab(-s.half_length - fa, s.half_length - fa, da, clip, upper)) return false;
    bool lo_in, hi_in;
    real2 t;
    if (s.capped) {
        t = real2(max(p0.x, clip.x), min(p0.y, clip.y));
        if (t.x > t.y) return false;
        lo_in = hi_in = true;
    } else {
        t = p0;
        lo_in = abs(p0.x) < T_INF && p0.x >= clip.x && p0.x <= clip.y;
        hi_in = abs(p0.y) < T_INF && p0.y >= clip.x && p0.y <= clip.y;
    }
    t += tc;
    return (lo_in && t.x >= t_range.x && t.x <= t_range.y) || (hi_in && t.y >= t_range.x && t.y <= t_range.y);
}

#ifndef PRECISE
BoundVertex cylinder_bound_vertex(Cylinder c, Camera cam, mat4 clip_from_view, int vertex) {
    return axial_bound_vertex(Axial(c.mid, c.half_length, c.axis, c.capped, c.radius, c.radius), cam, vertex);
}
#endif
