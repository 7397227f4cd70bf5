// Shade a ray-cast hit and write the frame: colour, id, normal, exact depth.
#include <common/camera.glsl>
#include <common/hit.glsl>
#include <common/output.glsl>
#include <lighting/uniforms.glsl>

void shade_and_write(Camera cam, Ray ray, Hit hit) {
    vec3 p = ray.origin + hit.t * ray.dir;
    vec3 facing = dot(hit.normal, ray.dir) > 0.0 ? -hit.normal : hit.normal;
    vec3 color = blinn_phong(Surface(p, facing, -ray.dir), object_material(), scene_lighting());
    write_outputs(color, hit.normal);
    gl_FragDepth = window_depth(cam, -p.z);
}
