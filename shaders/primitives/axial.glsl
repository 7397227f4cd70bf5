// Truncated cones (cylinders when both radii agree): the solid
// |p_perp| <= r(s) between the end planes. Twin axial_hits in
// gpuobjects/primitives/axial.py; cylinder.glsl and cone.glsl build an Axial
// from their own layouts and call it.
#include <common/primitive.glsl>
#include <common/bounds.glsl>

struct Axial {
    real3 mid;           // view space, midpoint of the axis segment
    real half_length;
    real3 axis;          // unit, start -> end
    bool capped;
    real r0;           // radius at start (mid - half_length axis)
    real r1;           // radius at end
};

// The ray r seen from its closest approach to the midpoint MID of the unit axis A
// (twin axis_frame, gpuobjects/primitives/axial.py), declared as locals: the shift tc
// along the ray to that approach fs (relative to the midpoint), the components of fs
// and of the direction along the axis (fa, da) and across it (fp, dp). Quadratics set
// up in it have the object's scale, not the distance's (axial solids, capsules). A
// macro: the same values returned in a struct round differently on llvmpipe.
#define AXIS_FRAME(MID, A) \
    real3 f = r.origin - (MID); \
    real tc = -dot(f, r.dir); \
    real3 fs = f + tc * r.dir; \
    real fa = dot(fs, A); \
    real da = dot(r.dir, A); \
    real3 fp = fs - fa * (A); \
    real3 dp = r.dir - da * (A)

Hits axial_hits(RRay r, Axial c) {
    Hits hs = no_hits();
    real3 a = c.axis;
    real k = (c.r1 - c.r0) / (2.0 * c.half_length);
    real rm = 0.5 * (c.r0 + c.r1);
    AXIS_FRAME(c.mid, a);
    real rho = rm + k * fa;
    real2 p0, p1;
    quadratic_region(dot(dp, dp) - k * k * da * da, dot(fp, dp) - k * da * rho, dot(fp, fp) - rho * rho, p0, p1);
    real2 clip;
    bool upper;
    if (!slab(-c.half_length - fa, c.half_length - fa, da, clip, upper)) return hs;
    real3 n_in = upper ? a : -a;
    real2 pieces[2] = real2[2](p0, p1);
    for (int i = 0; i < 2; ++i) {
        real3 n[2];
        for (int e = 0; e < 2; ++e) {
            real3 p = fs + pieces[i][e] * r.dir;
            real s = dot(p, a);
            n[e] = normalize(p - s * a - k * (rm + k * s) * a);
        }
        add_clipped_piece(hs, pieces[i], n[0], n[1], clip, n_in, -n_in, c.capped);
    }
    hits_shift(hs, tc);
    return hs;
}

#ifndef PRECISE
// The line w = a + b u through two points.
vec2 line_through(vec2 p, vec2 q) {
    float b = (q.y - p.y) / (q.x - p.x);
    return vec2(p.y - b * p.x, b);
}
#endif

#ifndef PRECISE
// Bound: in screen space, along the projected axis (u) and across it (w),
// the quadrilateral between the u-extent of both caps' octagons whose top
// and bottom edges are lines above and below the two caps' (u, w) boxes.
// The solid is the convex hull of its caps, so this holds its outline.
// The whole screen when a cap corner is not in front of the eye.
BoundVertex axial_bound_vertex(Axial c, Camera cam, int vertex) {
    vec2 q = quad_xy(quad_corner(vertex));
    vec3 e1, e2;
    plane_basis(c.axis, e1, e2);
    vec3 ends[2] = vec3[2](c.mid - c.half_length * c.axis, c.mid + c.half_length * c.axis);
    float radii[2] = float[2](c.r0, c.r1);
    float d_min = T_INF, d_max = -T_INF;
    for (int i = 0; i < 2; ++i) {
        for (int k = 0; k < 8; ++k) {
            float ang = (float(k) + 0.5) * PI / 4.0;
            float d = -(ends[i] + radii[i] / cos(PI / 8.0) * (cos(ang) * e1 + sin(ang) * e2)).z;
            d_min = min(d_min, d);
            d_max = max(d_max, d);
        }
    }
    if (d_max < cam.near || d_min > cam.far) return bound_culled();
#ifndef ORTHOGRAPHIC
    if (d_min <= 1e-6 * d_max) return bound_screen(2.0 * q);
#endif
    vec2 s0 = to_pixels(ends[0], cam);
    vec2 s1 = to_pixels(ends[1], cam);
    vec2 u = s1 - s0;
    u = dot(u, u) > 1e-12 ? normalize(u) : vec2(1.0, 0.0);
    vec2 w = vec2(-u.y, u.x);
    vec2 lo[2], hi[2];          // per cap: (u, w) box
    for (int i = 0; i < 2; ++i) {
        lo[i] = vec2(T_INF);
        hi[i] = vec2(-T_INF);
        for (int k = 0; k < 8; ++k) {
            float ang = (float(k) + 0.5) * PI / 4.0;
            vec2 px = to_pixels(ends[i] + radii[i] / cos(PI / 8.0) * (cos(ang) * e1 + sin(ang) * e2), cam);
            vec2 uw = vec2(dot(px, u), dot(px, w));
            lo[i] = min(lo[i], uw);
            hi[i] = max(hi[i], uw);
        }
    }
    vec2 all_lo = min(lo[0], lo[1]) - 1.0;      // one pixel of margin
    vec2 all_hi = max(hi[0], hi[1]) + 1.0;
    if (max(max(abs(all_lo.x), abs(all_lo.y)), max(abs(all_hi.x), abs(all_hi.y))) > 1e7) {
        return bound_screen(2.0 * q);
    }
    // cap a has the smaller u; edges through the box corners that decide each line
    int a = lo[0].x + hi[0].x <= lo[1].x + hi[1].x ? 0 : 1;
    int b = 1 - a;
    vec2 top = vec2(all_hi.y, 0.0);
    vec2 bottom = vec2(all_lo.y, 0.0);
    bool top_rises = hi[b].y > hi[a].y;
    vec2 ta = vec2(top_rises ? lo[a].x : hi[a].x, hi[a].y);
    vec2 tb = vec2(top_rises ? lo[b].x : hi[b].x, hi[b].y);
    bool bottom_rises = lo[b].y > lo[a].y;
    vec2 ba = vec2(bottom_rises ? hi[a].x : lo[a].x, lo[a].y);
    vec2 bb = vec2(bottom_rises ? hi[b].x : lo[b].x, lo[b].y);
    if (tb.x - ta.x > 1.0) top = line_through(ta, tb);
    if (bb.x - ba.x > 1.0) bottom = line_through(ba, bb);
    top.x += sqrt(1.0 + top.y * top.y);         // the edges move out by one pixel
    bottom.x -= sqrt(1.0 + bottom.y * bottom.y);
    float uu = q.x < 0.0 ? all_lo.x : all_hi.x;
    vec2 line = q.y < 0.0 ? bottom : top;
    float ww = line.x + line.y * uu;
    return bound_screen(pixels_to_ndc(uu * u + ww * w, cam));
}
#endif
