// Radiance from infinitely far away, by view-space direction: the
// equirectangular environment image (HAS_ENVMAP) or, without one, the
// background colour. Twin: gpuobjects/environment.py (mapping and lookup).
#include <common/uniforms.glsl>

#ifdef HAS_ENVMAP
const float ENV_PI = 3.14159265358979;
uniform sampler2D u_env_map;        // linear RGB, read texel by texel
uniform float u_env_intensity;

// u = 0.5 + atan2(w.x, -w.z) / 2 pi, v = acos(w.y) / pi (row 0 = +y). The
// polar angle is taken as atan2(|w.xz|, w.y): GLSL's acos is far less
// accurate (1.6e-4 rad on llvmpipe, a sixth of a texel of a 1024 x 512 map).
vec2 environment_uv(vec3 w) {
    float r = length(w.xz);
    float u = r == 0.0 ? 0.5 : 0.5 + atan(w.x, -w.z) / (2.0 * ENV_PI);
    return vec2(u, atan(r, w.y) / ENV_PI);
}

// Bilinear between texel centres, repeating in u and clamped in v, done
// here in float rather than by the texture unit: filtering hardware weighs
// texels with 8-bit fractions (llvmpipe, most GPUs), up to 1/512 of the
// contrast between neighbours off. texelFetch also needs no derivatives,
// which the casters' non-uniform control flow leaves undefined.
vec3 environment(vec3 dir_view) {
    vec2 uv = environment_uv(u_world_from_view * dir_view);
    ivec2 size = textureSize(u_env_map, 0);
    vec2 x = vec2(fract(uv.x) * float(size.x), uv.y * float(size.y)) - 0.5;
    vec2 x0 = floor(x);
    vec2 f = x - x0;
    int i0 = int(x0.x) < 0 ? size.x - 1 : int(x0.x);
    int i1 = i0 + 1 >= size.x ? 0 : i0 + 1;
    int j0 = clamp(int(x0.y), 0, size.y - 1);
    int j1 = clamp(int(x0.y) + 1, 0, size.y - 1);
    vec3 top = mix(texelFetch(u_env_map, ivec2(i0, j0), 0).rgb, texelFetch(u_env_map, ivec2(i1, j0), 0).rgb, f.x);
    vec3 bottom = mix(texelFetch(u_env_map, ivec2(i0, j1), 0).rgb, texelFetch(u_env_map, ivec2(i1, j1), 0).rgb, f.x);
    return u_env_intensity * mix(top, bottom, f.y);
}
#else
uniform vec3 u_env_color;

vec3 environment(vec3 dir_view) {
    return u_env_color;
}
#endif
