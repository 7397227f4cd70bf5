// Superquadric (Barr's superellipsoid): the solid h <= 1 in the unit frame,
// h = ||(||(x, y)||_p2, z)||_p1 with p1 = 2 / e1, p2 = 2 / e2 >= 1 (a norm:
// convex along a line); twin Superquadric in gpuobjects/primitives/superquadric.py
// (the steps are explained there). The ray origin is moved to its closest
// approach to the centre, taken to the unit frame and clipped to the box
// [-1, 1]^3 that holds the solid; Newton on h - 1 from the box entry forwards
// and from its exit backwards converges monotonically to the entry and the
// exit (no overshoot on a convex function), a slope pointing away being a
// miss. p-norms hypot-style: m (1 + (s / m)^p)^(1 / p). Under PRECISE the
// powers are this chunk's own exp2 and log2 in double (GLSL has no double
// pow). Bound: the rotated box's back faces (as the box kind's).
#include <common/primitive.glsl>
#include <common/bounds.glsl>
#include <layout/superquadric.glsl>

#define SQ_STEPS 48
#ifdef PRECISE
const double SQ_EPS = 4e-16lf;
const double SQ_FLOOR = 1.4e-14lf;
const double SQ_LN2 = 0.69314718055994530942lf;

// log2 of x > 0: frexp's mantissa brought into [sqrt(1/2), sqrt(2)), then
// ln f = 2 z (1 + z^2 / 3 + z^4 / 5 + ...), z = (f - 1) / (f + 1), |z| <= 0.172.
double sq_log2(double x) {
    int e;
    double f = frexp(x, e);
    if (f < 0.70710678118654752lf) {
        f *= 2.0lf;
        e -= 1;
    }
    double z = (f - 1.0lf) / (f + 1.0lf);
    double z2 = z * z;
    double s = 1.0lf / 25.0lf;
    for (int k = 11; k >= 0; --k) s = s * z2 + 1.0lf / double(2 * k + 1);
    return double(e) + 2.0lf * z * s / SQ_LN2;
}

// 2^y: y = n + r, |r| <= 1/2, e^(r ln 2) by its Taylor series to r^18, times 2^n.
double sq_exp2(double y) {
    if (y < -1070.0lf) return 0.0lf;
    double n = floor(y + 0.5lf);
    double r = (y - n) * SQ_LN2;
    double s = 1.0lf;
    for (int k = 18; k >= 1; --k) s = 1.0lf + s * r / double(k);
    return ldexp(s, int(n));
}

// x^y for x >= 0, y >= 0 (1 where y = 0).
double sq_pow(double x, double y) {
    if (y == 0.0lf || x == 1.0lf) return 1.0lf;
    if (x <= 0.0lf) return 0.0lf;
    return sq_exp2(y * sq_log2(x));
}
#else
const float SQ_EPS = 3e-7;
const float SQ_FLOOR = 5e-7;

float sq_pow(float x, float y) {
    if (y == 0.0) return 1.0;
    if (x <= 0.0) return 0.0;
    return pow(x, y);
}
#endif

// ||(u, v)||_p for u, v >= 0 and p >= 1, hypot-style.
real sq_pnorm(real u, real v, real p) {
    real m = max(u, v);
    if (m <= 0.0) return real(0.0);
    return m * sq_pow(1.0 + sq_pow(min(u, v) / m, p), 1.0 / p);
}

// (u / n)^q for 0 <= u <= n (0 where n = 0, 1 where q = 0).
real sq_ratio_pow(real u, real n, real q) {
    if (q == 0.0) return real(1.0);
    return n > 0.0 ? sq_pow(min(u / n, real(1.0)), q) : real(0.0);
}

// h at the unit-frame point x, and its gradient g.
real sq_gauge(real3 x, real p1, real p2, out real3 g) {
    real3 a = abs(x);
    real n2 = sq_pnorm(a.x, a.y, p2);
    real h = sq_pnorm(n2, a.z, p1);
    real outer = sq_ratio_pow(n2, h, p1 - 1.0);
    g = real3(outer * sq_ratio_pow(a.x, n2, p2 - 1.0) * sign(x.x), outer * sq_ratio_pow(a.y, n2, p2 - 1.0) * sign(x.y),
              sq_ratio_pow(a.z, h, p1 - 1.0) * sign(x.z));
    return h;
}

// The line q + t v in the unit frame, and the exponents.
struct SqLine {
    real3 q;
    real3 v;
    real p1;
    real p2;
};

// Newton on h - 1 from t towards t_end (forwards or backwards): the crossing and
// h's gradient there, or false (a slope pointing away with h > 1, or a step
// past t_end: a miss). Stops on a step under SQ_EPS in the unit frame; out of
// steps (a grazing ray), a crossing where h is within SQ_FLOOR of 1.
bool sq_newton(SqLine l, real t, real t_end, bool forward, out real t_out, out real3 grad) {
    real dir = forward ? 1.0 : -1.0;
    real vmax = max(abs(l.v.x), max(abs(l.v.y), abs(l.v.z)));
    bool converged = false;
    t_out = t;
    grad = real3(0.0);
    for (int i = 0; i < SQ_STEPS; ++i) {
        real3 g;
        real f = sq_gauge(l.q + t * l.v, l.p1, l.p2, g) - 1.0;
        if (f <= 0.0) {
            converged = true;
            break;
        }
        real slope = dot(g, l.v);
        if (dir * slope >= 0.0) return false;
        real step = -f / slope;
        real tn = t + step;
        if (dir * (tn - t_end) > 0.0) return false;
        t = tn;
        if (abs(step) * vmax <= SQ_EPS * max(real(1.0), abs(t) * vmax)) {
            converged = true;
            break;
        }
    }
    real3 g;
    real f = sq_gauge(l.q + t * l.v, l.p1, l.p2, g) - 1.0;
    t_out = t;
    grad = g;
    return converged || f <= SQ_FLOOR;
}

real3 sq_normal(Superquadric s, real3 g) {
    return normalize(g.x / s.axes.x * s.axis[0] + g.y / s.axes.y * s.axis[1] + g.z / s.axes.z * s.axis[2]);
}

Hits hits_superquadric(RRay r, Superquadric s) {
    Hits hs = no_hits();
    real3 f = r.origin - s.center;
    real tc = -dot(f, r.dir) / dot(r.dir, r.dir);
    real3 u = f + tc * r.dir;
    real3 q = real3(dot(u, s.axis[0]), dot(u, s.axis[1]), dot(u, s.axis[2])) / s.axes;
    real3 v = real3(dot(r.dir, s.axis[0]), dot(r.dir, s.axis[1]), dot(r.dir, s.axis[2])) / s.axes;
    // the box [-1, 1]^3, which holds the solid (h >= the max norm)
    real lo = -T_INF;
    real hi = T_INF;
    for (int i = 0; i < 3; ++i) {
        if (v[i] != 0.0) {
            real a = (-1.0 - q[i]) / v[i];
            real b = (1.0 - q[i]) / v[i];
            lo = max(lo, min(a, b));
            hi = min(hi, max(a, b));
        } else if (abs(q[i]) > 1.0) {
            return hs;
        }
    }
    if (!(lo <= hi)) return hs;
    SqLine l = SqLine(q, v, s.p1, s.p2);
    real t0;
    real t1;
    real3 g0;
    real3 g1;
    if (!sq_newton(l, lo, hi, true, t0, g0)) return hs;
    if (!sq_newton(l, hi, lo, false, t1, g1)) return hs;
    if (t1 < t0) return hs;
    hits_add(hs, t0 + tc, sq_normal(s, g0));
    hits_add(hs, t1 + tc, sq_normal(s, g1));
    return hs;
}

// intersect_superquadric and spans_superquadric over hits_superquadric (generated from CSG_LEAF):
#include <generated/casts/superquadric.glsl>

#ifndef PRECISE
// The rotated box [-a, a] x [-b, b] x [-c, c]: its back faces.
BoundVertex superquadric_bound_vertex(Superquadric s, Camera cam, mat4 clip_from_view, int vertex) {
    vec3 h[3] = vec3[3](s.axis[0] * s.axes.x, s.axis[1] * s.axes.y, s.axis[2] * s.axes.z);
    return back_face_vertex(s.center, h, cam, clip_from_view, vertex);
}
#endif
