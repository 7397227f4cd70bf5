// Ray cast one ellipsoid of a set per fragment of its bound (passes/ellipsoids.vert).
//   BOUND_ONLY: count fragments (additive blending): the bound's tightness.
#include <common/camera.glsl>
#include <common/uniforms.glsl>
#include <primitives/ellipsoids.glsl>
#include <lighting/shade_hit.glsl>
#ifdef USE_REFRACTION
// Each ellipsoid refracts on its own (its neighbours are not seen through it).
#define PRIM_TYPE Quadric
#define PRIM_HITS hits_quadric
#include <lighting/refraction.glsl>
#endif
#ifdef SET_COLORS
#include <lighting/set_material.glsl>
flat in vec3 v_color;
#endif

flat in real4 v_m0;                             // view space: the columns of M, the centre in w
flat in real4 v_m1;
flat in real4 v_m2;

void main() {
#ifdef BOUND_ONLY
    f_color = vec4(1.0);
    f_object = u_object_id;
#else
    Camera cam = scene_camera();
    RRay ray = camera_ray_real(cam, fragment_position());
    Quadric e = ellipsoid_quadric(real3(v_m0.w, v_m1.w, v_m2.w), v_m0.xyz, v_m1.xyz, v_m2.xyz);
    // cast from the ray's point nearest the centre: the unit frame's origin then has the
    // ellipsoid's scale, not the distance's (an ellipsoid 1e6 of its sizes away)
    real shift;
    RRay local = ray_near(ray, e.anchor, shift);
    RHit hit;
    if (!intersect_quadric(local, e, depth_range_t(cam, ray) - shift, hit)) discard;
    hit.t += shift;
#ifdef USE_REFRACTION
    vec3 transmitted = transmitted_direction(float_ray(ray), float_hit(hit), object_material().ior, e);
#else
    vec3 transmitted = vec3(0.0);
#endif
#ifdef SET_COLORS
    shade_material_and_write(cam, ray, hit, set_material(v_color), transmitted);
#else
    shade_and_write(cam, ray, hit, transmitted);
#endif
#endif
}
