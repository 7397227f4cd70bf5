// Ray cast one cylinder of a set per fragment of its bound (passes/cylinders.vert).
//   BOUND_ONLY: count fragments (additive blending): the bound's tightness.
#include <common/camera.glsl>
#include <common/uniforms.glsl>
#include <primitives/cylinder.glsl>
#include <lighting/shade_hit.glsl>
#ifdef USE_REFRACTION
// Each cylinder refracts on its own (its neighbours are not seen through it); an
// open set is a thin sheet (CYLINDERS_OPEN: no PRIM_HITS).
#define PRIM_TYPE Cylinder
#ifndef CYLINDERS_OPEN
#define PRIM_HITS hits_cylinder
#endif
#include <lighting/refraction.glsl>
#endif
#ifdef SET_COLORS
#include <lighting/set_material.glsl>
flat in vec3 v_color;                           // the cylinder's albedo, or its start half's
#ifdef SET_COLOR_HALVES
flat in vec3 v_color_end;                       // its end half's
#endif
#endif

flat in real4 v_mid;                            // view space midpoint, half length (double under PRECISE)
flat in real4 v_axis;                           // view space unit axis, radius
uniform bool u_capped;

void main() {
#ifdef BOUND_ONLY
    f_color = vec4(1.0);
    f_object = u_object_id;
#else
    Camera cam = scene_camera();
    RRay ray = camera_ray_real(cam, fragment_position());
    Cylinder c = Cylinder(v_mid.xyz, v_mid.w, v_axis.xyz, u_capped, v_axis.w);
    RHit hit;
    if (!intersect_cylinder(ray, c, depth_range_t(cam, ray), hit)) discard;
#ifdef USE_REFRACTION
    vec3 transmitted = transmitted_direction(float_ray(ray), float_hit(hit), object_material().ior, c);
#else
    vec3 transmitted = vec3(0.0);
#endif
#ifdef SET_COLORS
    vec3 albedo = v_color;
#ifdef SET_COLOR_HALVES
    if (dot(ray.origin + hit.t * ray.dir - c.mid, c.axis) >= 0.0) albedo = v_color_end;
#endif
    shade_material_and_write(cam, ray, hit, set_material(albedo), transmitted);
#else
    shade_and_write(cam, ray, hit, transmitted);
#endif
#endif
}
