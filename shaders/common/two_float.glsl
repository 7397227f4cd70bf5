// Two-float ("double-float") arithmetic: a value is an unevaluated sum hi + lo of
// two floats with |lo| <= ulp(hi) / 2, about 48 bits of significand in float's
// range. The two-float variant of a program (gpuobjects/gl/two_float.py) is its
// double variant with every double rewritten onto these functions: double ->
// vec2, dvecN -> matNx2 (column i is component i), dmatN -> df_matN. Error-free
// transformations after Knuth (two_sum), Dekker (split) and the QD library (Hida,
// Li, Bailey 2001: add, mul, div); sqrt by one Newton correction (Karp).
// GLSL 3.30 has no `precise`; ARB_gpu_shader5 (GL 4.0) brings it, which keeps a
// compiler from reassociating the transformations away. Products are split
// (Dekker) rather than taken by fma: llvmpipe's fma is not always fused
// (DF_FMA selects it where a driver's is).
// DF_PORTABLE (tests) compiles the GLSL 3.30 path where the extension exists.
// Without it, DF_G(x) adds a uniform never set (GL starts it at 0): a compiler cannot fold
// what it cannot see, so (a + b) - a stays a rounding error's carrier and is not simplified to b.
#if defined(GL_ARB_gpu_shader5) && !defined(DF_PORTABLE)
#define DF_EXACT precise
#define DF_FREXP
#define DF_G(x) (x)
#else
#define DF_EXACT
uniform float u_df_zero;
#define DF_G(x) ((x) + u_df_zero)
#endif

struct df_mat3 {
    mat3x2 c[3];
};

struct df_mat4 {
    mat4x2 c[4];
};

vec2 df_two_sum(float a, float b) {
    DF_EXACT float s = a + b;
    DF_EXACT float bb = DF_G(s) - a;
    DF_EXACT float e = (a - (DF_G(s) - bb)) + (b - bb);
    return vec2(s, e);
}

vec2 df_quick_two_sum(float a, float b) {
    DF_EXACT float s = a + b;
    DF_EXACT float e = b - (DF_G(s) - a);
    return vec2(s, e);
}

vec2 df_two_prod(float a, float b) {
    DF_EXACT float p = a * b;
#ifdef DF_FMA
    DF_EXACT float e = fma(a, b, -p);
#else
    const float split = 4097.0;     // 2^12 + 1: a float's 24 bits in two halves
    DF_EXACT float ta = split * a;
    DF_EXACT float ah = DF_G(ta) - (DF_G(ta) - a);
    DF_EXACT float al = a - DF_G(ah);
    DF_EXACT float tb = split * b;
    DF_EXACT float bh = DF_G(tb) - (DF_G(tb) - b);
    DF_EXACT float bl = b - DF_G(bh);
    DF_EXACT float e = ((DF_G(ah * bh) - p) + ah * bl + al * bh) + al * bl;
#endif
    return vec2(p, e);
}

// An overflowed (or infinite) head carries no tail: inf - inf must not turn it into NaN.
vec2 df_finite(vec2 a) {
    return isinf(a.x) || isnan(a.y) ? vec2(a.x, 0.0) : a;
}

vec2 df_neg(vec2 a) { return -a; }

vec2 df_add(vec2 a, vec2 b) {
    vec2 s = df_two_sum(a.x, b.x);
    vec2 t = df_two_sum(a.y, b.y);
    DF_EXACT float sl = s.y + t.x;
    s = df_quick_two_sum(s.x, sl);
    DF_EXACT float sl2 = s.y + t.y;
    return df_finite(df_quick_two_sum(s.x, sl2));
}

vec2 df_sub(vec2 a, vec2 b) { return df_add(a, -b); }

vec2 df_mul(vec2 a, vec2 b) {
    vec2 p = df_two_prod(a.x, b.x);
    DF_EXACT float pl = p.y + (a.x * b.y + a.y * b.x);
    return df_finite(df_quick_two_sum(p.x, pl));
}

vec2 df_div(vec2 a, vec2 b) {
    float q1 = a.x / b.x;
    if (isinf(q1) || isnan(q1) || isinf(b.x)) return vec2(q1, 0.0);
    vec2 r = df_sub(a, df_mul(b, vec2(q1, 0.0)));
    float q2 = r.x / b.x;
    r = df_sub(r, df_mul(b, vec2(q2, 0.0)));
    float q3 = r.x / b.x;
    return df_add(df_quick_two_sum(q1, q2), vec2(q3, 0.0));
}

vec2 df_sqrt(vec2 a) {
    if (!(a.x > 0.0)) return vec2(a.x == 0.0 ? 0.0 : sqrt(a.x), 0.0);     // 0, or NaN as double's sqrt
    if (isinf(a.x)) return vec2(a.x, 0.0);
    float s = sqrt(a.x);
    vec2 r = df_sub(a, df_two_prod(s, s));
    return df_quick_two_sum(s, r.x / (2.0 * s));
}

bool df_lt(vec2 a, vec2 b) { return a.x < b.x || (a.x == b.x && a.y < b.y); }
bool df_le(vec2 a, vec2 b) { return a.x < b.x || (a.x == b.x && a.y <= b.y); }
bool df_gt(vec2 a, vec2 b) { return df_lt(b, a); }
bool df_ge(vec2 a, vec2 b) { return df_le(b, a); }
bool df_eq(vec2 a, vec2 b) { return a.x == b.x && a.y == b.y; }
bool df_ne(vec2 a, vec2 b) { return !df_eq(a, b); }

vec2 df_abs(vec2 a) { return df_lt(a, vec2(0.0)) ? -a : a; }
vec2 df_min(vec2 a, vec2 b) { return df_lt(b, a) ? b : a; }
vec2 df_max(vec2 a, vec2 b) { return df_lt(a, b) ? b : a; }
vec2 df_clamp(vec2 x, vec2 lo, vec2 hi) { return df_min(df_max(x, lo), hi); }
vec2 df_sign(vec2 a) { return vec2(a.x != 0.0 ? sign(a.x) : sign(a.y), 0.0); }

vec2 df_floor(vec2 a) {
    float h = floor(a.x);
    return h == a.x ? df_quick_two_sum(h, floor(a.y)) : vec2(h, 0.0);
}

vec2 df_ceil(vec2 a) {
    float h = ceil(a.x);
    return h == a.x ? df_quick_two_sum(h, ceil(a.y)) : vec2(h, 0.0);
}

// frexp and ldexp are GLSL 4.00 (or ARB_gpu_shader5); before, by powers of two (exact
// products) from exp2 and log2.
float df_pow2(int e) {
    return e > 127 ? exp2(127.0) * exp2(float(e - 127)) : e < -126 ? exp2(-126.0) * exp2(float(e + 126))
                                                         : exp2(float(e));
}

vec2 df_frexp(vec2 a, out int e) {
#ifdef DF_FREXP
    float m = frexp(a.x, e);
    return vec2(m, ldexp(a.y, -e));
#else
    if (a.x == 0.0 || isinf(a.x) || isnan(a.x)) {
        e = 0;
        return a;
    }
    e = int(floor(log2(abs(a.x)))) + 1;
    float m = a.x * df_pow2(-e);
    if (abs(m) >= 1.0) { m *= 0.5; e += 1; }       // log2's rounding at a power of two
    if (abs(m) < 0.5) { m *= 2.0; e -= 1; }
    return vec2(m, a.y * df_pow2(-e));
#endif
}

vec2 df_ldexp(vec2 a, int e) {
#ifdef DF_FREXP
    return vec2(ldexp(a.x, e), ldexp(a.y, e));
#else
    return vec2(a.x * df_pow2(e), a.y * df_pow2(e));
#endif
}

vec2 df_mix(vec2 a, vec2 b, vec2 t) { return df_add(a, df_mul(df_sub(b, a), t)); }

float df_to_float(vec2 a) { return a.x + a.y; }
int df_to_int(vec2 a) { return int(a.x) + int(a.y); }     // integral values (frexp, floor)
vec2 df_of(float a) { return vec2(a, 0.0); }

// Vectors, column by column.
#define DF_UNARY(NAME, T, N) T NAME(T a) { T r; for (int i = 0; i < N; ++i) r[i] = NAME(a[i]); return r; }
#define DF_BINARY(NAME, T, N) T NAME(T a, T b) { T r; for (int i = 0; i < N; ++i) r[i] = NAME(a[i], b[i]); return r; } \
    T NAME(vec2 a, T b) { T r; for (int i = 0; i < N; ++i) r[i] = NAME(a, b[i]); return r; } \
    T NAME(T a, vec2 b) { T r; for (int i = 0; i < N; ++i) r[i] = NAME(a[i], b); return r; }
#define DF_COMPARE(NAME, OP, T, B, N) B NAME(T a, T b) { B r; for (int i = 0; i < N; ++i) r[i] = OP(a[i], b[i]); return r; }
#define DF_VECTOR(T, V, B, N, SPLAT) \
    DF_UNARY(df_neg, T, N) DF_UNARY(df_abs, T, N) DF_UNARY(df_sqrt, T, N) DF_UNARY(df_floor, T, N) \
    DF_UNARY(df_ceil, T, N) DF_UNARY(df_sign, T, N) \
    DF_BINARY(df_add, T, N) DF_BINARY(df_sub, T, N) DF_BINARY(df_mul, T, N) DF_BINARY(df_div, T, N) \
    DF_BINARY(df_min, T, N) DF_BINARY(df_max, T, N) \
    T df_clamp(T x, T lo, T hi) { return df_min(df_max(x, lo), hi); } \
    T df_clamp(T x, vec2 lo, vec2 hi) { return df_min(df_max(x, lo), hi); } \
    T df_mix(T a, T b, vec2 t) { return df_add(a, df_mul(df_sub(b, a), t)); } \
    vec2 df_dot(T a, T b) { vec2 s = df_mul(a[0], b[0]); for (int i = 1; i < N; ++i) s = df_add(s, df_mul(a[i], b[i])); return s; } \
    vec2 df_length(T a) { return df_sqrt(df_dot(a, a)); } \
    T df_normalize(T a) { return df_div(a, df_length(a)); } \
    V df_to_float(T a) { V r; for (int i = 0; i < N; ++i) r[i] = df_to_float(a[i]); return r; } \
    T df_of(V a) { T r; for (int i = 0; i < N; ++i) r[i] = vec2(a[i], 0.0); return r; } \
    T SPLAT(vec2 s) { T r; for (int i = 0; i < N; ++i) r[i] = s; return r; } \
    DF_COMPARE(df_lessThan, df_lt, T, B, N) DF_COMPARE(df_lessThanEqual, df_le, T, B, N) \
    DF_COMPARE(df_greaterThan, df_gt, T, B, N) DF_COMPARE(df_greaterThanEqual, df_ge, T, B, N) \
    DF_COMPARE(df_equal, df_eq, T, B, N) DF_COMPARE(df_notEqual, df_ne, T, B, N)

DF_VECTOR(mat2x2, vec2, bvec2, 2, df_splat2)
DF_VECTOR(mat3x2, vec3, bvec3, 3, df_splat3)
DF_VECTOR(mat4x2, vec4, bvec4, 4, df_splat4)

mat3x2 df_cross(mat3x2 a, mat3x2 b) {
    return mat3x2(df_sub(df_mul(a[1], b[2]), df_mul(a[2], b[1])),
                  df_sub(df_mul(a[2], b[0]), df_mul(a[0], b[2])),
                  df_sub(df_mul(a[0], b[1]), df_mul(a[1], b[0])));
}

// dmat3(m) of a dmat4: its upper left 3 x 3.
df_mat3 df_mat3_of(df_mat4 m) {
    df_mat3 r;
    for (int i = 0; i < 3; ++i) r.c[i] = mat3x2(m.c[i][0], m.c[i][1], m.c[i][2]);
    return r;
}

mat3x2 df_mul(df_mat3 m, mat3x2 v) {
    return df_add(df_add(df_mul(m.c[0], v[0]), df_mul(m.c[1], v[1])), df_mul(m.c[2], v[2]));
}

mat4x2 df_mul(df_mat4 m, mat4x2 v) {
    return df_add(df_add(df_mul(m.c[0], v[0]), df_mul(m.c[1], v[1])),
                  df_add(df_mul(m.c[2], v[2]), df_mul(m.c[3], v[3])));
}

// A value's heads and tails (a two-float stage output is written as two float ones).
float df_hi(vec2 a) { return a.x; }
float df_lo(vec2 a) { return a.y; }
#define DF_HALVES(T, V, N) V df_hi(T a) { V r; for (int i = 0; i < N; ++i) r[i] = a[i].x; return r; } \
    V df_lo(T a) { V r; for (int i = 0; i < N; ++i) r[i] = a[i].y; return r; }
DF_HALVES(mat2x2, vec2, 2)
DF_HALVES(mat3x2, vec3, 3)
DF_HALVES(mat4x2, vec4, 4)

// A uniform's value from its float halves (the CPU splits each float64: hi = float(x),
// lo = float(x - hi)).
vec2 df_join(float hi, float lo) { return vec2(hi, lo); }
#define DF_JOIN(T, V, N) T df_join(V hi, V lo) { T r; for (int i = 0; i < N; ++i) r[i] = vec2(hi[i], lo[i]); return r; }
DF_JOIN(mat2x2, vec2, 2)
DF_JOIN(mat3x2, vec3, 3)
DF_JOIN(mat4x2, vec4, 4)

df_mat3 df_join(mat3 hi, mat3 lo) {
    df_mat3 m;
    for (int i = 0; i < 3; ++i) m.c[i] = df_join(hi[i], lo[i]);
    return m;
}

df_mat4 df_join(mat4 hi, mat4 lo) {
    df_mat4 m;
    for (int i = 0; i < 4; ++i) m.c[i] = df_join(hi[i], lo[i]);
    return m;
}
