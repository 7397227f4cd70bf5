// The operations the generated functions of an implicit surface are written with
// (gpuobjects/primitives/implicit_expr.py, twin value/dual/interval there): scalars in
// the hit code's precision, and intervals real2(lo, hi). GLSL has no double exp, log,
// sin, cos: under PRECISE those four are evaluated in float (docs/implicit.md).
#include <common/primitive.glsl>

real implicit_ipow(real a, int n) {
    real r = 1.0;
    int m = abs(n);
    for (int i = 0; i < m; ++i) r *= a;
    return n < 0 ? 1.0 / r : r;
}
real implicit_sqrt(real a) { return sqrt(a); }
real implicit_abs(real a) { return abs(a); }
real implicit_min(real a, real b) { return min(a, b); }
real implicit_max(real a, real b) { return max(a, b); }
#ifdef PRECISE
real implicit_exp(real a) { return real(exp(float(a))); }
real implicit_log(real a) { return real(log(float(a))); }
real implicit_sin(real a) { return real(sin(float(a))); }
real implicit_cos(real a) { return real(cos(float(a))); }
#else
real implicit_exp(real a) { return exp(a); }
real implicit_log(real a) { return log(a); }
real implicit_sin(real a) { return sin(a); }
real implicit_cos(real a) { return cos(a); }
#endif

// Intervals: conservative, kept finite (+-T_INF stands for the whole line).
const real2 IV_ALL = real2(-T_INF, T_INF);

real2 iv_clamp(real2 a) { return clamp(a, real2(-T_INF), real2(T_INF)); }

// Outward rounding of each operation's result (GLSL has no rounding modes): each end moved by
// IV_EPS of itself, a few ulps of the precision, so a feature at the edge of the precision is
// not dropped (exp, log, sin and cos, approximations in GLSL, are not widened further).
#ifdef PRECISE
const double IV_EPS = 1e-15lf;
const double IV_ABS = 1e-7lf;
#else
const float IV_EPS = 5e-7;
const float IV_ABS = 1e-7;
#endif
real2 iv_out(real2 a) {
    return iv_clamp(a + real2(-1.0, 1.0) * (IV_EPS * abs(a) + IV_ABS * IV_EPS));
}

real2 iv_mul(real2 a, real2 b) {
    real p0 = a.x * b.x, p1 = a.x * b.y, p2 = a.y * b.x, p3 = a.y * b.y;
    return iv_clamp(real2(min(min(p0, p1), min(p2, p3)), max(max(p0, p1), max(p2, p3))));
}

real2 iv_div(real2 a, real2 b) {
    if (b.x <= 0.0 && b.y >= 0.0) return IV_ALL;
    return iv_mul(a, real2(1.0 / b.y, 1.0 / b.x));
}

real2 iv_ipow(real2 a, int n) {
    if (n == 0) return real2(1.0);
    int m = abs(n);
    real2 p = iv_clamp(real2(implicit_ipow(a.x, m), implicit_ipow(a.y, m)));
    real2 r;
    if (m % 2 == 1) {
        r = p;
    } else {
        r = real2(a.x <= 0.0 && a.y >= 0.0 ? 0.0 : min(p.x, p.y), max(p.x, p.y));
    }
    if (n > 0) return r;
    if (r.x <= 0.0 && r.y >= 0.0) return IV_ALL;
    return real2(1.0 / r.y, 1.0 / r.x);
}

real2 iv_sqrt(real2 a) {
    if (a.y < 0.0) return IV_ALL;
    return real2(sqrt(max(a.x, 0.0)), sqrt(a.y));
}

real2 iv_abs(real2 a) {
    real lo = a.x <= 0.0 && a.y >= 0.0 ? 0.0 : min(abs(a.x), abs(a.y));
    return real2(lo, max(abs(a.x), abs(a.y)));
}

real2 iv_min(real2 a, real2 b) { return real2(min(a.x, b.x), min(a.y, b.y)); }
real2 iv_max(real2 a, real2 b) { return real2(max(a.x, b.x), max(a.y, b.y)); }

real2 iv_exp(real2 a) { return iv_clamp(real2(implicit_exp(a.x), implicit_exp(a.y))); }

real2 iv_log(real2 a) {
    if (a.y <= 0.0) return IV_ALL;
    return real2(a.x > 0.0 ? implicit_log(a.x) : -T_INF, implicit_log(a.y));
}

// sin over [a.x, a.y]: the ends' values, widened to -1 or 1 where an extremum lies inside.
real2 iv_sin(real2 a) {
    const real TWO_PI = 6.28318530717958647692;
    const real HALF_PI = 1.57079632679489661923;
    if (!(a.y - a.x < TWO_PI)) return real2(-1.0, 1.0);
    real fa = implicit_sin(a.x), fb = implicit_sin(a.y);
    real lo = min(fa, fb), hi = max(fa, fb);
    if (floor((a.y - HALF_PI) / TWO_PI) >= ceil((a.x - HALF_PI) / TWO_PI)) hi = 1.0;
    if (floor((a.y + HALF_PI) / TWO_PI) >= ceil((a.x + HALF_PI) / TWO_PI)) lo = -1.0;
    return real2(lo, hi);
}

real2 iv_cos(real2 a) { return iv_sin(a + 1.57079632679489661923); }

// The sign of a over an interval (abs's slope).
real2 iv_sign(real2 a) {
    if (a.x <= 0.0 && a.y >= 0.0) return real2(-1.0, 1.0);
    return real2(sign(a.x));
}

// The slope of min (max) of a and b: the one that is the least (greatest) throughout, else both.
real2 iv_min_slope(real2 a, real2 b, real2 da, real2 db) {
    if (a.y < b.x) return da;
    if (b.y < a.x) return db;
    return real2(min(da.x, db.x), max(da.y, db.y));
}

real2 iv_max_slope(real2 a, real2 b, real2 da, real2 db) {
    if (a.x > b.y) return da;
    if (b.x > a.y) return db;
    return real2(min(da.x, db.x), max(da.y, db.y));
}
