// Ray cast one analytic primitive per fragment of its bounding area.
//   BOUND_ONLY:   count fragments (additive blending): the bound's tightness;
//   OUTPUT_SPANS: write the first two spans (entry, exit t) instead of colour.
#include <common/camera.glsl>
#include <common/uniforms.glsl>
#include <common/primitive.glsl>
#include <lighting/shade_hit.glsl>
#ifdef USE_REFRACTION
#include <lighting/refraction.glsl>
#endif

#ifdef PRECISE
// The variant that casts in double (gpuobjects/precision.py): the same
// parameters and anchor formed in float64 and kept so.
uniform dvec4 u_prim_d[PRIM_VEC4S];
uniform dvec3 u_anchor_d;
#define PRIM_PARAMS u_prim_d
#define PRIM_ANCHOR u_anchor_d
#else
uniform vec4 u_prim[PRIM_VEC4S];
uniform vec3 u_anchor;      // the object's bounds centre, view space
#define PRIM_PARAMS u_prim
#define PRIM_ANCHOR u_anchor
#endif
uniform bool u_cast_near;   // cast from each ray's point nearest the anchor (a far object; ray_near)

void main() {
#if defined(BOUND_ONLY)
    f_color = vec4(1.0);
    f_object = u_object_id;
#else
    Camera cam = scene_camera();
    RRay ray = camera_ray_real(cam, fragment_position());
    PRIM_TYPE prim = PRIM_UNPACK(PRIM_PARAMS);
    real shift = 0.0;
    RRay local = ray;
    if (u_cast_near) local = ray_near(ray, PRIM_ANCHOR, shift);
#if defined(OUTPUT_SPANS)
    Span s[2];
    int n = PRIM_SPANS(local, prim, s);
    if (n == 0) discard;
    f_color = vec4(s[0].t0 + shift, s[0].t1 + shift, n > 1 ? s[1].t0 + shift : -1.0, n > 1 ? s[1].t1 + shift : -1.0);
    f_object = u_object_id;
    gl_FragDepth = 0.5;
#else
    RHit hit;
    if (!PRIM_INTERSECT(local, prim, depth_range_t(cam, ray) - shift, hit)) discard;
    hit.t += shift;
#ifdef USE_REFRACTION
    vec3 transmitted = transmitted_direction(float_ray(ray), float_hit(hit), object_material().ior, prim);
#else
    vec3 transmitted = vec3(0.0);
#endif
    shade_and_write(cam, ray, hit, transmitted);
#endif
#endif
}
