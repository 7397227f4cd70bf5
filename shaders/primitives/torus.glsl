// Torus: the solid D <= r, D the distance to the core circle of radius R;
// twin Torus in gpuobjects/primitives/torus.py (the steps are explained
// there). The ray origin is moved to its closest approach to the centre and
// lengths are divided by R; h = D^2 - r^2 along the line has at most one
// inflection on each side of the line's closest approach to the axis, in
// closed form, so those points cut it into at most four convex or concave
// pieces; each piece's extremum is isolated on the monotone h' and each
// root between points of opposite sign of D - r, by safeguarded Newton in
// the hit code's precision (common/real.glsl). Bound: the bounding slab's
// screen area (axial.glsl), not the whole square.
#include <primitives/axial.glsl>
#include <layout/torus.glsl>

#define TORUS_STEPS 48
#ifdef PRECISE
const double TORUS_EPS = 1e-15lf;
const double TORUS_M0 = 1e-20lf;
#else
const float TORUS_EPS = 3e-7;
const float TORUS_M0 = 1e-10;
#endif

// One line seen from the torus (R = 1, minor radius k): its distance from the axis
// rho(t) = sqrt(aa (t - tm)^2 + m^2) in the closed form (no cancellation near the axis,
// where a kink in rho would spoil the sign of h'), its height z(t) = uz + t dz.
struct TorusLine {
    real aa;
    real tm;
    real m;
    real uz;
    real dz;
    real k;
};

// D - k, h'/2 and h''/2 (h = D^2 - k^2) at t.
void torus_eval(TorusLine l, real t, out real g, out real hp, out real hpp) {
    real s = t - l.tm;
    real rho = sqrt(l.aa * s * s + l.m * l.m);
    real rp = l.aa * s / rho;
    real rpp = l.aa * l.m * l.m / (rho * rho * rho);
    real z = l.uz + t * l.dz;
    g = length(real2(rho - 1.0, z)) - l.k;
    hp = (rho - 1.0) * rp + z * l.dz;
    hpp = rp * rp + (rho - 1.0) * rpp + l.dz * l.dz;
}

// Safeguarded Newton in [lo, hi] on the monotone h' (extremum = true) or on
// D - k (a root); the sign at lo decides which end moves.
real torus_bracket(TorusLine l, real lo, real hi, bool extremum) {
    real g, hp, hpp;
    torus_eval(l, lo, g, hp, hpp);
    bool lo_positive = (extremum ? hp : g) > 0.0;
    real t = 0.5 * (lo + hi);
    for (int i = 0; i < TORUS_STEPS; ++i) {
        torus_eval(l, t, g, hp, hpp);
        real v = extremum ? hp : g;
        if (v == 0.0) break;
        real s = extremum ? hpp : hp / max(g + l.k, 1e-30);
        if ((v > 0.0) == lo_positive) lo = t; else hi = t;
        // A Newton step is taken inside the bracket; a tiny one only where the value is at
        // its rounding floor too: else the bracket is halved.
        real tn = t - v / s;
        real scale = TORUS_EPS * max(abs(t), l.k);
        bool small_step = abs(tn - t) <= scale;
        bool at_floor = abs(v) <= 8.0 * TORUS_EPS * (1.0 + abs(t));
        if (!(tn >= lo && tn <= hi) || (small_step && !at_floor)) tn = 0.5 * (lo + hi);
        bool stop = (small_step && at_floor) || hi - lo <= scale;
        t = tn;
        if (stop) break;
    }
    return t;
}

// Is the line outside the tube at t?
bool torus_outside(TorusLine l, real t) {
    real g, hp, hpp;
    torus_eval(l, t, g, hp, hpp);
    return g > 0.0;
}

real torus_hprime(TorusLine l, real t) {
    real g, hp, hpp;
    torus_eval(l, t, g, hp, hpp);
    return hp;
}

// The cube root of x >= 0 (GLSL has no double pow): float's of x brought into
// float's range, polished by Newton; 0 where even that underflows.
real torus_cbrt(real x) {
    if (x <= 0.0) return real(0.0);
    real scale = 1.0;
#if defined(PRECISE) && !defined(TWO_FLOAT)
    // (two-float has float's range: no room to scale into)
    if (x < 1e-30) {
        x *= 1e60lf;
        scale = 1e-20lf;
    }
#endif
    real y = real(pow(float(x), 1.0 / 3.0));
    if (y <= 0.0) return real(0.0);
    y -= (y * y * y - x) / (3.0 * y * y);
    y -= (y * y * y - x) / (3.0 * y * y);
    return y * scale;
}

Hits hits_torus(RRay r, Torus s) {
    Hits hs = no_hits();
    real3 a = s.axis;
    real3 f = r.origin - s.center;
    real tc = -dot(f, r.dir);
    real3 u = (f + tc * r.dir) / s.major;
    real3 d = r.dir;
    real k = s.minor / s.major;
    real big = (1.0 + k) * (1.0 + 16.0 * TORUS_EPS);   // the bounding sphere, a little wider: its ends are outside
    real q0 = length(u);
    if (q0 > big) return hs;
    real half_chord = sqrt(max(0.0, (big - q0) * (big + q0)));
    real dz = dot(d, a);
    real3 uxy = u - dot(u, a) * a;
    real3 dxy = d - dz * a;
    real aa = dot(dxy, dxy);
    real tm = aa > 0.0 ? -dot(uxy, dxy) / aa : 0.0;
    // m > 0: the kink of rho at the axis becomes two inflections the pieces split at
    real m = max(length(uxy + tm * dxy), TORUS_M0);
    TorusLine l = TorusLine(aa, tm, m, dot(u, a), dz, k);
    real star = aa > 0.0 ? torus_cbrt(aa * m * m) : 0.0;
    real w = aa > 0.0 && star > m ? sqrt(max(0.0, (star - m) * (star + m)) / aa) : 0.0;
    real splits[5] = real[5](-half_chord, clamp(tm - w, -half_chord, half_chord), clamp(tm, -half_chord, half_chord),
                             clamp(tm + w, -half_chord, half_chord), half_chord);
    // The points whose outside state is compared: each piece's start, its extremum, its end.
    real prev_t = splits[0];
    bool prev_out = torus_outside(l, prev_t);
    for (int i = 0; i < 4; ++i) {
        real lo = splits[i];
        real hi = splits[i + 1];
        if (!(hi > lo)) continue;
        real e = lo;
        if ((torus_hprime(l, lo) > 0.0) != (torus_hprime(l, hi) > 0.0)) {
            e = torus_bracket(l, lo, hi, true);
        }
        for (int j = 0; j < 2; ++j) {
            real next_t = j == 0 ? e : hi;
            if (!(next_t > prev_t)) continue;
            bool next_out = torus_outside(l, next_t);
            if (next_out != prev_out) {
                real t = torus_bracket(l, prev_t, next_t, false);
                real3 x = u + t * d;
                real3 xy = x - dot(x, a) * a;
                hits_add(hs, t * s.major + tc, normalize(x - normalize(xy)));
            }
            prev_t = next_t;
            prev_out = next_out;
        }
    }
    return hs;
}

// intersect_torus and spans_torus over hits_torus (generated from CSG_LEAF):
#include <generated/casts/torus.glsl>

#ifndef PRECISE
// The bounding slab: the cylinder of radius R + r and half height r about the axis.
BoundVertex torus_bound_vertex(Torus s, Camera cam, mat4 clip_from_view, int vertex) {
    return axial_bound_vertex(Axial(s.center, s.minor, s.axis, true, s.major + s.minor, s.major + s.minor), cam, vertex);
}
#endif
