// Screen-space ambient occlusion (docs/shadows.md, gpuobjects/gl/ambient.py), from the frame's
// exact depth and normals: per pixel, AO_SAMPLES directions of the hemisphere about the
// surface's normal facing the eye (cosine-distributed, turned by one of 4 x 4 per-pixel
// rotations), each marched in AO_STEPS steps out to u_ao_radius (world units); a direction is
// occluded where a step lies behind the frame's surface at its pixel by less than the radius
// (the surface taken as that thick). Writes the occluded share of directions, 0 for background.
// Twin: gpuobjects/reference.py:ambient_occlusion (ray traced).
#include <common/uniforms.glsl>

uniform sampler2D u_depth;
uniform sampler2D u_normal;           // world-space outward unit normal
uniform vec3 u_ao_kernel[AO_SAMPLES];  // unit directions of the hemisphere about +z
#define AO_STEPS 4
uniform float u_ao_radius;
uniform mat3 u_view_from_world;

layout(location = 0) out vec4 f_occlusion;

// The view-space point a pixel shows at window depth z.
vec3 view_point(Camera cam, vec2 frag, float z) {
    Ray r = camera_ray(cam, frag);
    float d = view_depth_of(cam, z);
    return r.origin + r.dir * (d / -r.dir.z);
}

void main() {
    Camera cam = scene_camera();
    ivec2 px = ivec2(gl_FragCoord.xy);
    float z = texelFetch(u_depth, px, 0).r;
#ifdef DEPTH_FORWARD
    bool empty = z >= 1.0;
#else
    bool empty = z <= 0.0;
#endif
    if (empty) {
        f_occlusion = vec4(0.0);
        return;
    }
    vec3 p = view_point(cam, gl_FragCoord.xy, z);
    vec3 n = normalize(u_view_from_world * texelFetch(u_normal, px, 0).xyz);
    vec3 to_eye = -camera_ray(cam, gl_FragCoord.xy).dir;
    if (dot(n, to_eye) < 0.0) n = -n;
    // 4 x 4 interleaved rotations about n (undone by the 4 x 4 blur, passes/ao_apply.frag)
    float a = 6.2831853 * (float((px.x & 3) + 4 * (px.y & 3)) + 0.5) / 16.0;
    vec3 t0 = normalize(abs(n.x) < 0.9 ? cross(n, vec3(1.0, 0.0, 0.0)) : cross(n, vec3(0.0, 1.0, 0.0)));
    vec3 b0 = cross(n, t0);
    vec3 t = cos(a) * t0 + sin(a) * b0;
    vec3 b = cross(n, t);
    float occluded = 0.0;
    // A step this far behind the surface at its pixel's centre counts: the surface's depth
    // moves by up to about a pixel's size there between the centre and the step (a plane seen
    // at a grazing angle), so a flat floor occludes nothing.
#ifdef ORTHOGRAPHIC
    float pixel = 2.0 * u_half_extent.y / u_resolution.y;
#else
    float pixel = 2.0 * u_half_extent.y / u_resolution.y * -p.z;
#endif
    float bias = 1e-3 * u_ao_radius + 2.0 * pixel;
    // The projection is linear in the step: clip(p + s dir) = clip(p) + s clip(dir, 0).
    vec4 clip_p = u_clip_from_view * vec4(p, 1.0);
    for (int i = 0; i < AO_SAMPLES; ++i) {
        vec3 k = u_ao_kernel[i];
        vec3 dir = k.x * t + k.y * b + k.z * n;
        vec4 clip_d = u_clip_from_view * vec4(dir, 0.0);
        for (int j = 0; j < AO_STEPS; ++j) {
            float s = u_ao_radius * (float(j) + 0.75) / float(AO_STEPS);
            vec3 q = p + s * dir;
            vec4 clip = clip_p + s * clip_d;
            vec2 ndc = clip.xy / clip.w;
            if (clip.w <= 0.0 || any(greaterThan(abs(ndc), vec2(1.0)))) break;
            float zs = texelFetch(u_depth, ivec2((0.5 * ndc + 0.5) * u_resolution), 0).r;
#ifdef DEPTH_FORWARD
            if (zs >= 1.0) continue;
#else
            if (zs <= 0.0) continue;
#endif
            float behind = -q.z - view_depth_of(cam, zs);
            if (behind > bias && behind < u_ao_radius) {
                occluded += 1.0;
                break;
            }
        }
    }
    f_occlusion = vec4(occluded / float(AO_SAMPLES), 0.0, 0.0, 1.0);
}
