#include <common/camera.glsl>
#include <common/uniforms.glsl>
#include <primitives/sphere.glsl>
#include <lighting/shade_hit.glsl>

flat in vec4 v_sphere;

void main() {
#ifdef BOUND_ONLY
    f_color = vec4(1.0);                // count fragments (tightness of the bound)
    f_object = u_object_id;
#else
    Camera cam = scene_camera();
    Ray ray = camera_ray(cam, gl_FragCoord.xy);
    Hit hit;
    if (!intersect_sphere(ray, Sphere(v_sphere.xyz, v_sphere.w), depth_range_t(cam, ray), hit)) {
        discard;
    }
    shade_and_write(cam, ray, hit);
#endif
}
