// Shadows (docs/shadows.md): each shadowed light's share of its light at a shaded point,
// by its depth map (SHADOW_MAP_<k>: every pass rendered from the light with the depth it
// writes into the frame, gpuobjects/gl/shadows.py) and by analytic shadow rays against the
// scene's GPU Objects (SHADOW_EXACT_<k>). Twin: gpuobjects/reference.py:light_visibility.
// Included only under USE_SHADOWS: a frame without shadows compiles none of this.
#include <lighting/blinn_phong.glsl>
#include <common/uniforms.glsl>

// A shadow ray starts this far along, times the point's distance from the eye, against the
// object it leaves (= SHADOW_RAY_START in gpuobjects/reference.py): past the rounding of its
// point. Against every other occluder it starts SHADOW_RAY_START_OTHER along (below), so an
// open occluder closer to its receiver than that (a disc, a wall) still casts.
const float SHADOW_RAY_START = 1.0e-4;
// The receiver's point is moved this many map texels along its normal before the lookup
// (normal offset), and compared with a bias of (1 + tan of the light's angle) texels
// (slope-scaled, at most SHADOW_MAX_SLOPE): no acne, and the shadow stays attached.
const float SHADOW_NORMAL_OFFSET = 1.0;
const float SHADOW_MAX_SLOPE = 8.0;

float shadow_slope_bias(float texel, float cos_t) {
    float c = clamp(cos_t, 0.05, 1.0);
    return texel * (1.0 + min(sqrt(1.0 - c * c) / c, SHADOW_MAX_SLOPE));
}

// How a map stores the light's view depth d: forward orthographic z = (d - near) / (far - near)
// (a directional light's), reversed perspective z = near / d (a cube's faces), or OpenGL's
// perspective z = far / (far - near) (1 - near / d) (another renderer's spot light map:
// gpuobjects/pyrender.py); proj.z, proj.w: near, far.
const int SHADOW_ORTHO = 0;
const int SHADOW_REVERSED = 1;
const int SHADOW_OPENGL = 2;

float shadow_z_depth(float z, vec4 proj, int mapping) {
    if (mapping == SHADOW_REVERSED) return z > 0.0 ? proj.z / z : 3.0e38;
    if (mapping == SHADOW_OPENGL) return z < 1.0 ? proj.z / (1.0 - z * (proj.w - proj.z) / proj.w) : 3.0e38;
    return proj.z + z * (proj.w - proj.z);
}

float shadow_depth(sampler2D map, ivec2 q, vec4 proj, int mapping) {
    return shadow_z_depth(texelFetch(map, q, 0).r, proj, mapping);
}

// Percentage-closer filtering: the share of the 3 x 3 texels about st (texel units within the
// tile at lo of side size) whose surface lies beyond d - bias.
float shadow_pcf(sampler2D map, ivec2 lo, ivec2 size, vec2 st, float d, float bias, vec4 proj, int mapping) {
    ivec2 c = ivec2(floor(st));
    float lit = 0.0;
    for (int j = -1; j <= 1; ++j) {
        for (int i = -1; i <= 1; ++i) {
            ivec2 q = clamp(c + ivec2(i, j), ivec2(0), size - 1);
            lit += d - bias <= shadow_depth(map, lo + q, proj, mapping) ? 1.0 : 0.0;
        }
    }
    return lit / 9.0;
}

#ifdef SHADOW_GATHER
// The same share over a map that is one tile (a directional light's, clamped to its edge by
// its sampler as shadow_pcf clamps), its texels read four at a time: textureGather at the
// corner (i, j) returns the 2 x 2 texels from (i - 1, j - 1) as x (i - 1, j), y (i, j),
// z (i, j - 1), w (i - 1, j - 1). Three gathers and one fetch read the nine texels, bit for
// bit those of shadow_pcf (GLSL 4.00: gpuobjects/gl/shadows.py defines it where the context
// has it). On llvmpipe the default scene's frame is about a tenth faster (docs/performance.md).
float shadow_lit(float z, float e, vec4 proj, int mapping) {
    return e <= shadow_z_depth(z, proj, mapping) ? 1.0 : 0.0;
}
float shadow_pcf_gather(sampler2D map, ivec2 size, vec2 st, float d, float bias, vec4 proj, int mapping) {
    ivec2 c = ivec2(floor(st));
    vec2 texel = 1.0 / vec2(size);
    float e = d - bias;
    vec4 a = textureGather(map, vec2(c) * texel);                  // (c-1 .. c, c-1 .. c)
    vec4 b = textureGather(map, vec2(c + ivec2(2, 0)) * texel);    // column c+1: w, x
    vec4 u = textureGather(map, vec2(c + ivec2(0, 2)) * texel);    // row c+1: w, z
    float z = texelFetch(map, clamp(c + 1, ivec2(0), size - 1), 0).r;
    float lit = shadow_lit(a.x, e, proj, mapping) + shadow_lit(a.y, e, proj, mapping)
              + shadow_lit(a.z, e, proj, mapping) + shadow_lit(a.w, e, proj, mapping)
              + shadow_lit(b.w, e, proj, mapping) + shadow_lit(b.x, e, proj, mapping)
              + shadow_lit(u.w, e, proj, mapping) + shadow_lit(u.z, e, proj, mapping)
              + shadow_lit(z, e, proj, mapping);
    return lit / 9.0;
}
#endif

vec3 shadow_to_light(vec3 p, vec4 lv) {
    return lv.w == 0.0 ? lv.xyz : normalize(lv.xyz - p);
}

// A directional light's orthographic map: from_view takes this view's points to the light's
// view space; proj = (half width, half height, near, far).
float map_visibility(sampler2D map, mat4 from_view, vec4 proj, vec3 p, vec3 n, vec4 lv) {
    float cos_t = dot(n, shadow_to_light(p, lv));
    if (cos_t <= 0.0) return 1.0;           // facing away: unlit by Blinn-Phong already
    ivec2 size = textureSize(map, 0);
    float texel = 2.0 * proj.x / float(size.x);
    vec3 q = (from_view * vec4(p + n * (SHADOW_NORMAL_OFFSET * texel), 1.0)).xyz;
    vec2 uv = 0.5 * q.xy / proj.xy + 0.5;
    if (any(lessThan(uv, vec2(0.0))) || any(greaterThan(uv, vec2(1.0)))) return 1.0;
#ifdef SHADOW_GATHER
    return shadow_pcf_gather(map, size, uv * vec2(size), -q.z, shadow_slope_bias(texel, cos_t), proj,
                             SHADOW_ORTHO);
#else
    return shadow_pcf(map, ivec2(0), size, uv * vec2(size), -q.z, shadow_slope_bias(texel, cos_t), proj,
                      SHADOW_ORTHO);
#endif
}

// Another renderer's perspective map of a spot light in OpenGL's depth mapping (pyrender's,
// gpuobjects/pyrender.py): proj = (tan of the half angles, near, far).
float spot_visibility(sampler2D map, mat4 from_view, vec4 proj, vec3 p, vec3 n, vec4 lv) {
    float cos_t = dot(n, shadow_to_light(p, lv));
    if (cos_t <= 0.0) return 1.0;
    ivec2 size = textureSize(map, 0);
    float d0 = -(from_view * vec4(p, 1.0)).z;
    if (d0 <= proj.z) return 1.0;
    float texel = 2.0 * proj.x * d0 / float(size.x);
    vec3 q = (from_view * vec4(p + n * (SHADOW_NORMAL_OFFSET * texel), 1.0)).xyz;
    vec2 uv = 0.5 * q.xy / (-q.z * proj.xy) + 0.5;
    if (any(lessThan(uv, vec2(0.0))) || any(greaterThan(uv, vec2(1.0)))) return 1.0;
    return shadow_pcf(map, ivec2(0), size, uv * vec2(size), -q.z, shadow_slope_bias(texel, cos_t), proj,
                      SHADOW_OPENGL);
}

#ifdef SHADOW_CUBES
// The faces' rotations, light-centred world axes to each face's view (+X, -X, +Y, -Y, +Z, -Z:
// gpuobjects/gl/shadows.py CUBE_FACES), and their tiles in the map's 3 x 2 atlas.
// (u_cube_rotation[6], declared in generated/shadow_uniforms.glsl)

// A point light's cube: from_view takes this view's points to world axes about the light;
// proj = (1, 1, near, far) of the faces' 90-degree perspective.
float cube_visibility(sampler2D map, mat4 from_view, vec4 proj, vec3 p, vec3 n, vec4 lv) {
    float cos_t = dot(n, shadow_to_light(p, lv));
    if (cos_t <= 0.0) return 1.0;
    int side = textureSize(map, 0).y / 2;
    vec3 w = (from_view * vec4(p, 1.0)).xyz;
    vec3 a = abs(w);
    float texel = 2.0 * max(a.x, max(a.y, a.z)) / float(side);
    w = (from_view * vec4(p + n * (SHADOW_NORMAL_OFFSET * texel), 1.0)).xyz;
    a = abs(w);
    int f = a.x >= a.y && a.x >= a.z ? (w.x > 0.0 ? 0 : 1) : a.y >= a.z ? (w.y > 0.0 ? 2 : 3) : (w.z > 0.0 ? 4 : 5);
    vec3 v = u_cube_rotation[f] * w;
    float d = -v.z;
    vec2 uv = clamp(0.5 * v.xy / d + 0.5, 0.0, 1.0);
    return shadow_pcf(map, ivec2(f % 3, f / 3) * side, ivec2(side), uv * float(side), d,
                      shadow_slope_bias(texel, cos_t), proj, SHADOW_REVERSED);
}
#endif

#ifdef SHADOW_EXACT
// The scene's analytic GPU Objects: u_occluders, PRIM_VEC4S vec4 each in view space, ordered
// by kind (generated/shadow_uniforms.glsl); dvec4 under SHADOW_PRECISE, formed in float64.
// Its sphere sets under OCC_SETS: a grid of their spheres (lighting/set_occluders.glsl).
#include <common/primitive.glsl>
#include <generated/occluders.glsl>
#ifdef OCC_SETS
#include <lighting/set_occluders.glsl>
#endif

// (only the ROWS rows its layout uses are read: a copy of all PRIM_VEC4S rows per point and
// occluder cost a tenth of the default scene's frame on llvmpipe, docs/performance.md)
// (u_occluder_ids[k]: the occluder's object id, u_object_id the receiver's: the ray starts
// own_start along against the object it leaves, other_start against the others)
#define OCC_TEST(BEGIN, END, INTERSECT, UNPACK, ROWS) \
    for (int k = BEGIN; k < END; ++k) { \
        real4 q[PRIM_VEC4S]; \
        for (int i = 0; i < ROWS; ++i) q[i] = real4(u_occluders[k * PRIM_VEC4S + i]); \
        RHit h; \
        real2 range = real2(u_occluder_ids[k] == u_object_id ? own_start : other_start, t_max); \
        if (INTERSECT(r, UNPACK(q), range, h)) return 0.0; \
    }

// Under SHADOW_PRECISE (a frame zoomed past float32's rounding of the shaded points: a program
// that casts in double, PRECISE, gpuobjects/gl/shadows.py) the ray leaves from the point in
// double towards the light's vector in double (u_light_vector_d), against the occluders'
// float64 rows: each rounding would otherwise move the shadow's edge by pixels.
// Against the others a ray starts a few hundred of its precision's steps along
// (SHADOW_RAY_START_OTHER in gpuobjects/reference.py: the twin takes double's).
#ifdef SHADOW_PRECISE
#define shadow_real double
#define shadow_real3 dvec3
#define shadow_light_vector dvec4
#define exact_light(index, lv) u_light_vector_d[index]
const double SHADOW_RAY_START_OTHER = 9.094947017729282e-13LF;     // 2^-40
#else
#define shadow_real float
#define shadow_real3 vec3
#define shadow_light_vector vec4
#define exact_light(index, lv) (lv)
const float SHADOW_RAY_START_OTHER = 3.814697265625e-06;           // 2^-18
#endif

// 0 where the segment from p towards the light meets an occluder, else 1: the exact shadow.
float exact_visibility(shadow_point p, vec3 n, shadow_light_vector lv) {
    shadow_real3 dir = lv.xyz;
    shadow_real t_max = 3.0e38;
    if (lv.w != 0.0) {
        shadow_real3 to = lv.xyz - p;
        t_max = length(to);
        dir = to / t_max;
    }
    if (dot(n, vec3(dir)) <= 0.0) return 1.0;     // facing away: unlit by Blinn-Phong already
    RRay r = RRay(real3(p), real3(dir));
    real own_start = SHADOW_RAY_START * length(p);
    real other_start = SHADOW_RAY_START_OTHER * length(p);
    OCC_FOR_EACH_TYPE(OCC_TEST)
#ifdef OCC_CSG_COUNT
    for (int j = 0; j < OCC_CSG_COUNT; ++j) {
        real2 range = real2(u_occluder_csg_ids[j] == u_object_id ? own_start : other_start, t_max);
        if (occluder_csg_blocks(j, r, range)) return 0.0;
    }
#endif
#ifdef OCC_SETS
    if (occ_sets_block(r, own_start, other_start, t_max)) return 0.0;
#endif
    return 1.0;
}
#endif

// The point as the maps take it (float: a map's texels are far coarser than its rounding).
#ifdef SHADOW_PRECISE
#define float_point(p) vec3(p)
#else
#define float_point(p) (p)
#endif

#include <generated/shadow_apply.glsl>
