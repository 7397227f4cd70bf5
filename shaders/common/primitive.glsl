// What every analytic primitive shares: the packed parameter block, the
// sorted list of crossings along a line, spans for CSG, and the robust
// helpers (stable quadratic regions, slabs), in the hit code's precision
// (common/real.glsl). Twin: gpuobjects/primitives/geometry.py.
#include <common/camera.glsl>
#include <common/hit.glsl>
// PRIM_VEC4S, the vec4 per primitive, and the other shared constants: gpuobjects/primitives/layout.py
#include <generated/constants.glsl>

#define MAX_HITS 4
const float T_INF = 3.0e38;     // an end of a line (GLSL 3.30 has no inf literal)
const vec2 EMPTY_PIECE = vec2(T_INF, -T_INF);

// Every crossing of a surface along the whole line, sorted by t, with the
// outward unit normal at each. For a closed solid they alternate entry, exit.
struct Hits {
    int count;
    real t[MAX_HITS];
    real3 n[MAX_HITS];
};

// One span of a closed solid along a ray: entry t0 and exit t1 with normals.
struct Span {
    real t0;
    real t1;
    real3 n0;
    real3 n1;
};

Hits no_hits() {
    Hits hs;
    hs.count = 0;
    for (int i = 0; i < MAX_HITS; ++i) {
        hs.t[i] = T_INF;
        hs.n[i] = real3(0.0);
    }
    return hs;
}

// Append a crossing; every caller adds a solid's crossings in increasing t
// (ordered roots, ordered clips), so the list stays sorted. Constant indices
// only: an index that differs per SIMD lane makes each access to the arrays
// a gather or scatter (llvmpipe).
void hits_add(inout Hits hs, real t, real3 n) {
    for (int i = 0; i < MAX_HITS; ++i) {
        if (i == hs.count) {
            hs.t[i] = t;
            hs.n[i] = n;
        }
    }
    hs.count = min(hs.count + 1, MAX_HITS);
}

void hits_shift(inout Hits hs, real dt) {
    for (int i = 0; i < MAX_HITS; ++i) {
        if (i < hs.count) hs.t[i] += dt;
    }
}

// The first crossing with t in [range.x, range.y].
bool hits_first(Hits hs, real2 range, out RHit h) {
    h = RHit(0.0, real3(0.0));
    for (int i = 0; i < MAX_HITS; ++i) {
        if (i < hs.count && hs.t[i] >= range.x && hs.t[i] <= range.y) {
            h = RHit(hs.t[i], hs.n[i]);
            return true;
        }
    }
    return false;
}

// The first crossing with t > 0 that leaves the solid along direction d.
bool hits_exit(Hits hs, real3 d, out RHit h) {
    h = RHit(0.0, real3(0.0));
    for (int i = 0; i < MAX_HITS; ++i) {
        if (i < hs.count && hs.t[i] > 0.0 && dot(hs.n[i], d) > 0.0) {
            h = RHit(hs.t[i], hs.n[i]);
            return true;
        }
    }
    return false;
}

// Consecutive (entry, exit) pairs of a closed solid's crossings.
int hits_spans(Hits hs, out Span s[2]) {
    int n = hs.count / 2;
    for (int i = 0; i < 2; ++i) {
        int a = min(2 * i, MAX_HITS - 2);
        s[i] = Span(hs.t[a], hs.t[a + 1], hs.n[a], hs.n[a + 1]);
    }
    return n;
}

// Where a t^2 + 2 bh t + c <= 0 along a line: the pieces p0 U p1 (each
// [lo, hi], EMPTY_PIECE when absent, +-T_INF for unbounded ends). Roots from
// the stable quadratic q = -(bh + sign(bh) sqrt(bh^2 - a c)): t = q / a, c / q.
void quadratic_region(real a, real bh, real c, out real2 p0, out real2 p1) {
    p0 = EMPTY_PIECE;
    p1 = EMPTY_PIECE;
    if (a == 0.0) {
        if (bh == 0.0) {
            if (c <= 0.0) p0 = real2(-T_INF, T_INF);
        } else {
            real r = -c / (2.0 * bh);
            p0 = bh > 0.0 ? real2(-T_INF, r) : real2(r, T_INF);
        }
        return;
    }
    real disc = bh * bh - a * c;
    if (disc < 0.0) {
        if (a < 0.0) p0 = real2(-T_INF, T_INF);
        return;
    }
    real s = sqrt(disc);
    real q = -(bh + (bh >= 0.0 ? s : -s));
    real ra = q == 0.0 ? 0.0 : c / q;
    real rb = q / a;
    real t0 = min(ra, rb);
    real t1 = max(ra, rb);
    if (a > 0.0) {
        p0 = real2(t0, t1);
    } else {
        p0 = real2(-T_INF, t0);
        p1 = real2(t1, T_INF);
    }
}

// t range where lo <= t * den <= hi (one slab); false if the line misses it.
// `entry_upper` tells whether the entry is through the upper (+) plane.
bool slab(real lo, real hi, real den, out real2 range, out bool entry_upper) {
    entry_upper = den < 0.0;
    if (den == 0.0) {
        range = real2(-T_INF, T_INF);
        return lo <= 0.0 && hi >= 0.0;
    }
    real ta = lo / den;
    real tb = hi / den;
    range = real2(min(ta, tb), max(ta, tb));
    return true;
}

// Where o + t d lies in lo[i] <= dot(n[i], x) <= hi[i] for three slabs (x
// relative to their common reference point): the span and the outward
// normals where it enters and leaves.
bool slabs3(real3 o, real3 d, real3 n[3], real3 lo, real3 hi, out real2 span, out real3 n_lo, out real3 n_hi) {
    span = real2(-T_INF, T_INF);
    n_lo = real3(0.0);
    n_hi = real3(0.0);
    for (int i = 0; i < 3; ++i) {
        real oi = dot(o, n[i]);
        real2 r;
        bool upper;
        if (!slab(lo[i] - oi, hi[i] - oi, dot(d, n[i]), r, upper)) return false;
        real3 entry_n = upper ? n[i] : -n[i];
        if (r.x > span.x) {
            span.x = r.x;
            n_lo = entry_n;
        }
        if (r.y < span.y) {
            span.y = r.y;
            n_hi = -entry_n;
        }
    }
    return span.x <= span.y;
}

// A convex solid's crossing of one face at t, seen by a line through it:
// keeps the nearest entry and the farthest exit (faces decided from the
// vertices, parallelepiped.glsl and tetrahedron.glsl).
void face_crossing(real t, real den, real3 n, inout real2 span, inout real3 n_in, inout real3 n_out) {
    if (den < 0.0 && t < span.x) {
        span.x = t;
        n_in = n;
    }
    if (den > 0.0 && t > span.y) {
        span.y = t;
        n_out = n;
    }
}

// The entry and exit kept by face_crossing, ordered (rounding can swap a
// sliver's), or nothing when the line did not both enter and leave.
Hits face_span_hits(real2 span, real3 n_in, real3 n_out) {
    Hits hs = no_hits();
    if (span.x < T_INF && span.y > -T_INF) {
        hits_add(hs, min(span.x, span.y), n_in);
        hits_add(hs, max(span.x, span.y), n_out);
    }
    return hs;
}

// Whether the line o + t d passes through triangle (v0, v1, v2), either side:
// the watertight test of Woop, Benthin and Wald (JCGT 2013), twin
// watertight_triangle in gpuobjects/primitives/planar.py. It decides from
// the vertices alone (edge functions in the ray's sheared frame), so a
// sliver's edges stay where its vertices put them, and a line through a
// shared edge passes through at least one of the two triangles.
bool line_through_triangle(RRay r, real3 v0, real3 v1, real3 v2) {
    real3 d = r.dir;
    real3 ad = abs(d);
    int kz = (ad.x >= ad.y && ad.x >= ad.z) ? 0 : (ad.y >= ad.z ? 1 : 2);
    int kx = (kz + 1) % 3;
    int ky = (kx + 1) % 3;
    if (d[kz] < 0.0) {
        int tmp = kx;
        kx = ky;
        ky = tmp;
    }
    real sx = d[kx] / d[kz];
    real sy = d[ky] / d[kz];
    real3 a = v0 - r.origin;
    real3 b = v1 - r.origin;
    real3 c = v2 - r.origin;
    real ax = a[kx] - sx * a[kz], ay = a[ky] - sy * a[kz];
    real bx = b[kx] - sx * b[kz], by = b[ky] - sy * b[kz];
    real cx = c[kx] - sx * c[kz], cy = c[ky] - sy * c[kz];
    real u = cx * by - cy * bx;
    real v = ax * cy - ay * cx;
    real w = bx * ay - by * ax;
    if ((u < 0.0 || v < 0.0 || w < 0.0) && (u > 0.0 || v > 0.0 || w > 0.0)) return false;
    return u + v + w != 0.0;
}

// The crossings of a line with three slabs lo[i] <= dot(n[i], x - ref) <= hi[i]
// (box, parallelepiped): entry, exit. The offsets are formed in float64
// relative to the view's reference point (ViewTransform.reference: the eye,
// or for a far object its anchor), so that from the eye a face's tiny
// distance keeps its relative precision.
Hits slab_hits(RRay r, real3 ref, real3 n[3], real3 lo, real3 hi) {
    Hits hs = no_hits();
    real2 span;
    real3 n0, n1;
    if (slabs3(r.origin - ref, r.dir, n, lo, hi, span, n0, n1)) {
        hits_add(hs, span.x, n0);
        hits_add(hs, span.y, n1);
    }
    return hs;
}

// Where a ray meets the plane through `point` with unit normal `n`: its t and
// the hit relative to `point`; false when the ray is parallel to the plane.
bool plane_hit(RRay r, real3 point, real3 n, out real t, out real3 rel) {
    real den = dot(r.dir, n);
    real3 f = point - r.origin;
    t = den == 0.0 ? 0.0 : dot(f, n) / den;
    rel = t * r.dir - f;
    return den != 0.0;
}

// Add the crossings of (a lateral region piece) clipped to `clip`. Capped:
// the boundary of the solid (lateral surface inside the clip, clip faces
// inside the region); open: only the lateral surface inside the clip.
void add_clipped_piece(inout Hits hs, real2 piece, real3 n_lo, real3 n_hi,
                       real2 clip, real3 clip_lo, real3 clip_hi, bool capped) {
    if (piece.x > piece.y) return;
    if (capped) {
        real a = max(piece.x, clip.x);
        real b = min(piece.y, clip.y);
        if (a > b) return;
        hits_add(hs, a, piece.x >= clip.x ? n_lo : clip_lo);
        hits_add(hs, b, piece.y <= clip.y ? n_hi : clip_hi);
    } else {
        if (abs(piece.x) < T_INF && piece.x >= clip.x && piece.x <= clip.y) hits_add(hs, piece.x, n_lo);
        if (abs(piece.y) < T_INF && piece.y >= clip.x && piece.y <= clip.y) hits_add(hs, piece.y, n_hi);
    }
}
