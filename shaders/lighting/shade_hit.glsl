// Shade a ray-cast hit and write the frame: colour, id, normal, exact depth.
// A pass that refracts includes lighting/refraction.glsl for its primitive
// and passes `transmitted` from transmitted_direction().
#include <common/camera.glsl>
#include <common/hit.glsl>
#include <common/output.glsl>
#include <lighting/uniforms.glsl>

void shade_material_and_write(Camera cam, Ray ray, Hit hit, Material m, vec3 transmitted) {
    vec3 p = ray.origin + hit.t * ray.dir;
    bool entering = dot(hit.normal, ray.dir) <= 0.0;
    vec3 facing = entering ? hit.normal : -hit.normal;
#ifdef DEPTH_ONLY
    // A light's shadow map (gpuobjects/gl/shadows.py): the depth alone matters.
    vec3 color = vec3(0.0);
#else
    vec3 color = shade(Surface(p, facing, -ray.dir), m, lighting_at(p, facing), entering, transmitted);
#endif
    write_outputs(color, hit.normal);
    gl_FragDepth = window_depth(cam, -p.z);
}

// With the object's material (one material per pass).
void shade_and_write(Camera cam, Ray ray, Hit hit, vec3 transmitted) {
    shade_material_and_write(cam, ray, hit, object_material(), transmitted);
}
