// Shade a ray-cast hit and write the frame: colour, id, normal, exact depth.
// A pass that refracts includes lighting/refraction.glsl for its primitive
// and passes `transmitted` from transmitted_direction().
#include <common/camera.glsl>
#include <common/hit.glsl>
#include <common/output.glsl>
#include <lighting/uniforms.glsl>

// The ray and hit in the hit code's precision (double under PRECISE): shading takes them as
// float, and exact shadow rays leave from the hit's point in double under SHADOW_PRECISE
// (a frame zoomed past float32's rounding of it: gpuobjects/gl/shadows.py).
void shade_material_and_write(Camera cam, RRay cast_ray, RHit cast_hit, Material m, vec3 transmitted) {
    Ray ray = float_ray(cast_ray);
    Hit hit = float_hit(cast_hit);
    vec3 p = ray.origin + hit.t * ray.dir;
    bool entering = dot(hit.normal, ray.dir) <= 0.0;
    vec3 facing = entering ? hit.normal : -hit.normal;
#ifdef DEPTH_ONLY
    // A light's shadow map (gpuobjects/gl/shadows.py): the depth alone matters.
    vec3 color = vec3(0.0);
#else
#ifdef SHADOW_PRECISE
    shadow_point lit_at = cast_ray.origin + cast_hit.t * cast_ray.dir;
#else
    shadow_point lit_at = p;
#endif
    vec3 color = shade(Surface(p, facing, -ray.dir), m, lighting_at(lit_at, facing), entering, transmitted);
#endif
    write_outputs(color, hit.normal);
    gl_FragDepth = window_depth(cam, -p.z);
}

// With the object's material (one material per pass).
void shade_and_write(Camera cam, RRay cast_ray, RHit cast_hit, vec3 transmitted) {
    shade_material_and_write(cam, cast_ray, cast_hit, object_material(), transmitted);
}
