// Capsule: the points within radius of a segment; twin Capsule in
// gpuobjects/primitives/capsule.py. Convex, so a line crosses it at most
// twice: the entry is the lateral surface's where that lies between the
// end planes, else the earlier of the end spheres' entries; the exit
// likewise. The lateral quadratic is the cylinder's (set up at the
// ray's closest approach to the midpoint), the spheres' the stable forms of
// sphere.glsl; the bound is the axial solids' around the cylinder that
// reaches radius beyond both ends. The hit code is in the types of
// common/real.glsl (double under PRECISE); the bound stays float.
#include <primitives/axial.glsl>
#include <primitives/sphere.glsl>
#include <layout/capsule.glsl>

Hits hits_capsule(RRay r, Capsule c) {
    Hits hs = no_hits();
    real3 a = c.axis;
    AXIS_FRAME(c.mid, a);
    real2 p0, p1;
    quadratic_region(dot(dp, dp), dot(fp, dp), dot(fp, fp) - c.radius * c.radius, p0, p1);
    real t_in = T_INF, t_out = -T_INF;
    real3 n_in = real3(0.0), n_out = real3(0.0);
    if (p0.x <= p0.y) {
        if (abs(p0.x) < T_INF && abs(fa + p0.x * da) <= c.half_length) {
            t_in = p0.x;
            n_in = normalize(fp + p0.x * dp);
        }
        if (abs(p0.y) < T_INF && abs(fa + p0.y * da) <= c.half_length) {
            t_out = p0.y;
            n_out = normalize(fp + p0.y * dp);
        }
    }
    // Where the lateral crossing lies between the end planes it is the capsule's (the
    // spheres lie inside the infinite cylinder); elsewhere the spheres' own. Deciding by
    // place, not by comparing t: near a seam the crossings agree to second order, their
    // normals only to first.
    bool lateral_in = t_in < T_INF, lateral_out = t_out > -T_INF;
    RRay shifted = RRay(fs, r.dir);
    for (int e = 0; e < 2; ++e) {
        real3 center = (e == 0 ? -c.half_length : c.half_length) * a;
        real s0, s1;
        if (intersect_sphere_all(shifted, Sphere(center, c.radius), s0, s1)) {
            if (!lateral_in && s0 < t_in) {
                t_in = s0;
                n_in = normalize(fs + s0 * r.dir - center);
            }
            if (!lateral_out && s1 > t_out) {
                t_out = s1;
                n_out = normalize(fs + s1 * r.dir - center);
            }
        }
    }
    if (t_in < T_INF) {
        hits_add(hs, t_in + tc, n_in);
        hits_add(hs, t_out + tc, n_out);
    }
    return hs;
}

// intersect_capsule and spans_capsule over hits_capsule (generated from CSG_LEAF):
#include <generated/casts/capsule.glsl>

#ifndef PRECISE
BoundVertex capsule_bound_vertex(Capsule c, Camera cam, mat4 clip_from_view, int vertex) {
    return axial_bound_vertex(Axial(c.mid, c.half_length + c.radius, c.axis, true, c.radius, c.radius), cam, vertex);
}
#endif
