#include <common/camera.glsl>
#include <common/uniforms.glsl>
#include <primitives/sphere.glsl>
#include <lighting/shade_hit.glsl>
#ifdef USE_REFRACTION
// Each sphere of a set refracts on its own (its neighbours are not seen through it).
#define PRIM_TYPE Sphere
#define PRIM_HITS hits_sphere
#include <lighting/refraction.glsl>
#endif

flat in real4 v_sphere;                         // (double under PRECISE: spheres.vert)
#ifdef SET_COLORS
#include <lighting/set_material.glsl>
flat in vec3 v_color;                           // the sphere's albedo (spheres.vert)
#endif

void main() {
#ifdef BOUND_ONLY
    f_color = vec4(1.0);                // count fragments (tightness of the bound)
    f_object = u_object_id;
#else
    Camera cam = scene_camera();
    RRay ray = camera_ray_real(cam, fragment_position());
    Sphere sphere = Sphere(v_sphere.xyz, v_sphere.w);
    RHit hit;
    if (!intersect_sphere(ray, sphere, depth_range_t(cam, ray), hit)) discard;
#ifdef USE_REFRACTION
    vec3 transmitted = transmitted_direction(float_ray(ray), float_hit(hit), object_material().ior, sphere);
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
