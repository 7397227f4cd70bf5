#include <common/camera.glsl>
#include <common/uniforms.glsl>
#include <common/output.glsl>
#include <lighting/uniforms.glsl>

in vec3 v_position;
in vec3 v_normal;

void main() {
    Camera cam = scene_camera();
    Ray ray = camera_ray(cam, gl_FragCoord.xy);
    vec3 n = normalize(v_normal);
    vec3 color = blinn_phong(Surface(v_position, gl_FrontFacing ? n : -n, -ray.dir),
                             object_material(), scene_lighting());
    write_outputs(color, n);
#ifdef MESH_WRITES_DEPTH
    // Fallback without glClipControl: the same reversed-Z mapping as GPU Objects.
    gl_FragDepth = window_depth(cam, -v_position.z);
#endif
}
