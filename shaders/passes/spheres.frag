#include <common/camera.glsl>
#include <common/uniforms.glsl>
#include <common/output.glsl>
#include <primitives/sphere.glsl>
#include <lighting/uniforms.glsl>

flat in vec4 v_sphere;

void main() {
    Camera cam = scene_camera();
    Ray ray = camera_ray(cam, gl_FragCoord.xy);
    Hit hit;
    if (!intersect_sphere(ray, Sphere(v_sphere.xyz, v_sphere.w), depth_range_t(cam, ray), hit)) {
        discard;
    }
    vec3 p = ray.origin + hit.t * ray.dir;
    vec3 facing = dot(hit.normal, ray.dir) > 0.0 ? -hit.normal : hit.normal;
    vec3 color = blinn_phong(Surface(p, facing, -ray.dir), object_material(), scene_lighting());
    write_outputs(color, hit.normal);
    gl_FragDepth = window_depth(cam, -p.z);
}
