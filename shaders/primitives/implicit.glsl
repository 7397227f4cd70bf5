// Implicit surfaces: the solid f <= 0 inside a box, f an expression in object
// space; twin Implicit in gpuobjects/primitives/implicit.py. The chunk that
// includes this one is generated from the expressions (implicit_expr.py) and
// gives implicit_value, implicit_dual and implicit_range (f, f with its
// gradient by dual numbers, f's bounds over a box by interval arithmetic),
// each dispatching on the object's `which`.
//
// The ray is clipped to the box; [t0, t1] is cut in halves depth first,
// nearer half first (Mitchell 1990; Knoll et al. 2009): a piece whose box of
// points has 0 outside f's interval holds no root and is dropped, so no
// feature is stepped over; a piece where the interval of f's derivative along
// the ray excludes 0 (monotone), or of 2^-IMPLICIT_DEPTH of the chord, holds a
// crossing where its ends differ in sign, found by bisection. The box's faces
// are crossings where f < 0 on them.
#include <common/primitive.glsl>
#include <common/bounds.glsl>
#include <layout/implicit.glsl>

#define IMPLICIT_DEPTH 22
#define IMPLICIT_STEPS 768

real3 implicit_local(Implicit s, real3 p) {
    real3 q = p - s.anchor;
    return real3(dot(s.m[0], q), dot(s.m[1], q), dot(s.m[2], q)) + s.anchor_local;
}

real3 implicit_local_dir(Implicit s, real3 d) {
    return real3(dot(s.m[0], d), dot(s.m[1], d), dot(s.m[2], d));
}

// The outward normal in view space from the object-space gradient g: A^T g.
real3 implicit_normal(Implicit s, real3 g) {
    return normalize(g.x * s.m[0] + g.y * s.m[1] + g.z * s.m[2]);
}

// Every crossing in increasing t (at most MAX_HITS); for a shadow ray (`first`), the first
// in `keep` alone, searched from keep.x, not from where the ray enters the box
// (occludes_implicit).
Hits implicit_crossings(RRay r, Implicit s, real2 keep, bool first) {
    Hits hs = no_hits();
    real3 o = implicit_local(s, r.origin);
    real3 d = implicit_local_dir(s, r.dir);
    // the box, three slabs in object space
    real t0 = -T_INF, t1 = T_INF;
    real3 n0 = real3(0.0), n1 = real3(0.0);
    for (int i = 0; i < 3; ++i) {
        if (d[i] == 0.0) {
            if (o[i] < s.lo[i] || o[i] > s.hi[i]) return hs;
            continue;
        }
        real ta = (s.lo[i] - o[i]) / d[i];
        real tb = (s.hi[i] - o[i]) / d[i];
        real3 e = real3(0.0);
        e[i] = 1.0;
        real3 na = d[i] > 0.0 ? -e : e;         // the face entered
        if (min(ta, tb) > t0) {
            t0 = min(ta, tb);
            n0 = na;
        }
        if (max(ta, tb) < t1) {
            t1 = max(ta, tb);
            n1 = -na;
        }
    }
    if (first && keep.x > t0) t0 = keep.x;     // (a start inside the solid blocks: n0 is not read)
    if (!(t0 < t1)) return hs;
    real f0 = implicit_value(s.which, o + t0 * d);
    if (f0 <= 0.0 && (!first || (t0 >= keep.x && t0 <= keep.y))) {
        hits_add(hs, t0, implicit_normal(s, n0));
        if (first) return hs;
    }
    real eps = (t1 - t0) * exp2(-float(IMPLICIT_DEPTH));
    // depth-first over halves: the stack holds the pieces' far ends
    real stack[IMPLICIT_DEPTH + 2];
    int top = 0;
    stack[0] = t1;
    real a = t0;
    real c = t1;
    for (int step = 0; step < IMPLICIT_STEPS && hs.count < MAX_HITS; ++step) {
        if (first && a > keep.y) return hs;     // every crossing left lies beyond
        real3 pa = o + a * d;
        real3 pc = o + c * d;
        real4 range = implicit_range(s.which, min(pa, pc), max(pa, pc), d);
        bool may_hold = range.x <= 0.0 && range.y >= 0.0;
        bool monotone = range.z > 0.0 || range.w < 0.0;      // one crossing at most: the ends decide
        if (may_hold && !monotone && c - a > eps && top < IMPLICIT_DEPTH) {
            ++top;
            c = 0.5 * (a + c);
            stack[top] = c;                     // a deeper far end
            continue;
        }
        if (may_hold) {
            real fa = implicit_value(s.which, pa);
            real fc = implicit_value(s.which, pc);
            if ((fa > 0.0) != (fc > 0.0)) {
                real lo = a, hi = c;
                bool lo_out = fa > 0.0;
                for (int i = 0; i < 64; ++i) {
                    real mid = 0.5 * (lo + hi);
                    if (mid <= lo || mid >= hi) break;
                    if ((implicit_value(s.which, o + mid * d) > 0.0) == lo_out) lo = mid; else hi = mid;
                }
                real t = 0.5 * (lo + hi);
                if (!first || (t >= keep.x && t <= keep.y)) {
                    real3 g;
                    implicit_dual(s.which, o + t * d, g);
                    hits_add(hs, t, implicit_normal(s, g));
                    if (first) return hs;
                }
            }
        }
        // the piece is done: the next is the one from its far end to the far end below it
        if (top == 0) break;
        a = c;
        --top;
        c = stack[top];
        // (stack[top] is the far end of the piece that began at the one just done)
    }
    real f1 = implicit_value(s.which, o + t1 * d);
    if (f1 <= 0.0 && (!first || (t1 >= keep.x && t1 <= keep.y))) hits_add(hs, t1, implicit_normal(s, n1));
    return hs;
}

Hits hits_implicit(RRay r, Implicit s) {
    return implicit_crossings(r, s, real2(-T_INF, T_INF), false);
}

// An exact shadow ray's test (generated/occluders.glsl, OWN_SHADOW_TEST): whether the segment
// t_range meets the solid. The search starts at t_range.x: a ray leaving the object's own
// surface would otherwise cut the pieces about its start, where f is 0, to the full depth
// (the genus-2 surface's shadow on itself cost 15 us a ray on llvmpipe, docs/performance.md).
// A start inside the solid blocks, as its way out of it would.
bool occludes_implicit(RRay r, Implicit s, real2 t_range, out RHit h) {
    return hits_first(implicit_crossings(r, s, t_range, true), t_range, h);
}

// intersect_implicit and spans_implicit over hits_implicit (generated from CSG_LEAF):
#include <generated/casts/implicit.glsl>

#ifndef PRECISE
// The box's back faces (quadric.glsl's clipped form).
BoundVertex implicit_bound_vertex(Implicit s, Camera cam, mat4 clip_from_view, int vertex) {
    if (vertex >= 36) return bound_culled();
    return back_face_vertex(s.center, s.half_axis, cam, clip_from_view, vertex);
}
#endif
