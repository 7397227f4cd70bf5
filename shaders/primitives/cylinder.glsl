// Cylinder: twin Cylinder in gpuobjects/primitives/cylinder.py (shared solver in axial.glsl).
#include <primitives/axial.glsl>
#include <layout/cylinder.glsl>

// The cylinder's crossings along a ray before their normals (cylinder_cut): what hits_cylinder
// adds its normals to and blocks_cylinder asks no more of.
struct CylinderCut {
    real2 t;            // the crossings' t along the ray
    bvec2 exists;       // which of them there are
    real2 p0;           // the lateral piece, about the frame's point nearest the axis' midpoint
    real2 clip;         // the caps' slab, the same
    bool upper;         // the slab is entered through the upper cap
    real3 fp;           // AXIS_FRAME's offset and direction off the axis
    real3 dp;
};

// axial_hits with equal radii, written out: the same closest-approach quadratic (with k = 0
// its coefficients are identical), one lateral piece only. False where the ray misses.
bool cylinder_cut(RRay r, Cylinder s, out CylinderCut k) {
    real3 a = s.axis;
    AXIS_FRAME(s.mid, a);
    real2 p1;
    k.fp = fp;
    k.dp = dp;
    quadratic_region(dot(dp, dp), dot(fp, dp), dot(fp, fp) - s.radius * s.radius, k.p0, p1);
    if (k.p0.x > k.p0.y) return false;          // a = |dp|^2 >= 0: one piece at most
    if (!slab(-s.half_length - fa, s.half_length - fa, da, k.clip, k.upper)) return false;
    if (s.capped) {
        k.t = real2(max(k.p0.x, k.clip.x), min(k.p0.y, k.clip.y));
        if (k.t.x > k.t.y) return false;
        k.exists = bvec2(true);
    } else {
        k.t = k.p0;
        k.exists = bvec2(abs(k.p0.x) < T_INF && k.p0.x >= k.clip.x && k.p0.x <= k.clip.y,
                         abs(k.p0.y) < T_INF && k.p0.y >= k.clip.x && k.p0.y <= k.clip.y);
    }
    k.t += tc;
    return true;
}

// The crossings with their normals, stored at fixed places instead of inserted where capped.
// This is the form CSG leans on: three bores cost what one did before.
Hits hits_cylinder(RRay r, Cylinder s) {
    Hits hs = no_hits();
    CylinderCut k;
    if (!cylinder_cut(r, s, k)) return hs;
    real3 n_in = k.upper ? s.axis : -s.axis;
    real3 n_lo = normalize(k.fp + k.p0.x * k.dp);      // the lateral normal: the offset from the axis
    real3 n_hi = normalize(k.fp + k.p0.y * k.dp);
    if (s.capped) {
        hs.count = 2;
        hs.t[0] = k.t.x;
        hs.n[0] = k.p0.x >= k.clip.x ? n_lo : n_in;
        hs.t[1] = k.t.y;
        hs.n[1] = k.p0.y <= k.clip.y ? n_hi : -n_in;
        return hs;
    }
    if (k.exists.x) hits_add(hs, k.t.x, n_lo);
    if (k.exists.y) hits_add(hs, k.t.y, n_hi);
    return hs;
}

// intersect_cylinder and spans_cylinder over hits_cylinder (generated from CSG_LEAF):
#include <generated/casts/cylinder.glsl>

// Whether a crossing of hits_cylinder lies in t_range, without the Hits (arrays the compiler
// keeps in memory) or the normals: what the sets' exact shadow walk asks of each cylinder it
// meets (lighting/set_occluders.glsl), where intersect_cylinder cost 20 times the walk itself
// on llvmpipe.
bool blocks_cylinder(RRay r, Cylinder s, real2 t_range) {
    CylinderCut k;
    if (!cylinder_cut(r, s, k)) return false;
    return (k.exists.x && k.t.x >= t_range.x && k.t.x <= t_range.y) ||
           (k.exists.y && k.t.y >= t_range.x && k.t.y <= t_range.y);
}

#ifndef PRECISE
BoundVertex cylinder_bound_vertex(Cylinder c, Camera cam, mat4 clip_from_view, int vertex) {
    return axial_bound_vertex(Axial(c.mid, c.half_length, c.axis, c.capped, c.radius, c.radius), cam, vertex);
}
#endif
