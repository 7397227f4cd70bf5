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
const double TORUS_EPS = 1e-15;
#else
const float TORUS_EPS = 3e-7;
#endif

// Where the unit-R torus of minor radius k (axis a) stands at u + t d:
// D - k, h'/2 and h''/2 (h = D^2 - k^2).
void torus_eval(real3 u, real3 d, real3 a, real k, real t, out real g, out real hp, out real hpp) {
    real3 x = u + t * d;
    real z = dot(x, a);
    real dz = dot(d, a);
    real3 xy = x - z * a;
    real3 dxy = d - dz * a;
    real rho = max(length(xy), 1e-30);
    real rp = dot(xy, dxy) / rho;
    real rpp = (dot(dxy, dxy) - rp * rp) / rho;
    real dist = length(real2(rho - 1.0, z));
    g = dist - k;
    hp = (rho - 1.0) * rp + z * dz;
    hpp = rp * rp + (rho - 1.0) * rpp + dz * dz;
}

// Safeguarded Newton in [lo, hi] on the monotone h' (extremum = true) or on
// D - k (a root); the sign at lo decides which end moves.
real torus_bracket(real3 u, real3 d, real3 a, real k, real lo, real hi, bool extremum) {
    real g, hp, hpp;
    torus_eval(u, d, a, k, lo, g, hp, hpp);
    bool lo_positive = (extremum ? hp : g) > 0.0;
    real t = 0.5 * (lo + hi);
    for (int i = 0; i < TORUS_STEPS; ++i) {
        torus_eval(u, d, a, k, t, g, hp, hpp);
        real v = extremum ? hp : g;
        if (v == 0.0) break;
        real s = extremum ? hpp : hp / max(g + k, 1e-30);
        if ((v > 0.0) == lo_positive) lo = t; else hi = t;
        real tn = t - v / s;
        if (!(tn >= lo && tn <= hi)) tn = 0.5 * (lo + hi);
        real scale = TORUS_EPS * max(abs(t), k);
        bool stop = abs(tn - t) <= scale || hi - lo <= scale;
        t = tn;
        if (stop) break;
    }
    return t;
}

// Is u + t d outside the tube?
bool torus_outside(real3 u, real3 d, real3 a, real k, real t) {
    real g, hp, hpp;
    torus_eval(u, d, a, k, t, g, hp, hpp);
    return g > 0.0;
}

real torus_hprime(real3 u, real3 d, real3 a, real k, real t) {
    real g, hp, hpp;
    torus_eval(u, d, a, k, t, g, hp, hpp);
    return hp;
}

// The cube root of x >= 0 (GLSL has no double pow): float's, polished once.
real torus_cbrt(real x) {
    if (x <= 0.0) return real(0.0);
    real y = real(pow(float(x), 1.0 / 3.0));
    return y - (y * y * y - x) / (3.0 * y * y);
}

Hits hits_torus(RRay r, Torus s) {
    Hits hs = no_hits();
    real3 a = s.axis;
    real3 f = r.origin - s.center;
    real tc = -dot(f, r.dir);
    real3 u = (f + tc * r.dir) / s.major;
    real3 d = r.dir;
    real k = s.minor / s.major;
    real big = 1.0 + k;
    real q0 = length(u);
    if (q0 > big) return hs;
    real half_chord = sqrt(max(0.0, (big - q0) * (big + q0)));
    real dz = dot(d, a);
    real3 uxy = u - dot(u, a) * a;
    real3 dxy = d - dz * a;
    real aa = dot(dxy, dxy);
    real tm = aa > 0.0 ? -dot(uxy, dxy) / aa : 0.0;
    real m = length(uxy + tm * dxy);
    real star = aa > 0.0 ? torus_cbrt(aa * m * m) : 0.0;
    real w = aa > 0.0 && star > m ? sqrt(max(0.0, (star - m) * (star + m)) / aa) : 0.0;
    real splits[5] = real[5](-half_chord, clamp(tm - w, -half_chord, half_chord), clamp(tm, -half_chord, half_chord),
                             clamp(tm + w, -half_chord, half_chord), half_chord);
    // The points whose outside state is compared: each piece's start, its extremum, its end.
    real prev_t = splits[0];
    bool prev_out = torus_outside(u, d, a, k, prev_t);
    for (int i = 0; i < 4; ++i) {
        real lo = splits[i];
        real hi = splits[i + 1];
        if (!(hi > lo)) continue;
        real e = lo;
        if ((torus_hprime(u, d, a, k, lo) > 0.0) != (torus_hprime(u, d, a, k, hi) > 0.0)) {
            e = torus_bracket(u, d, a, k, lo, hi, true);
        }
        for (int j = 0; j < 2; ++j) {
            real next_t = j == 0 ? e : hi;
            if (!(next_t > prev_t)) continue;
            bool next_out = torus_outside(u, d, a, k, next_t);
            if (next_out != prev_out) {
                real t = torus_bracket(u, d, a, k, prev_t, next_t, false);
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

bool intersect_torus(RRay r, Torus s, real2 t_range, out RHit h) {
    return hits_first(hits_torus(r, s), t_range, h);
}

int spans_torus(RRay r, Torus s, out Span s_out[2]) {
    return hits_spans(hits_torus(r, s), s_out);
}

#ifndef PRECISE
// The bounding slab: the cylinder of radius R + r and half height r about the axis.
BoundVertex torus_bound_vertex(Torus s, Camera cam, mat4 clip_from_view, int vertex) {
    return axial_bound_vertex(Axial(s.center, s.minor, s.axis, true, s.major + s.minor, s.major + s.minor), cam, vertex);
}
#endif
