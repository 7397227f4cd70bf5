// The environment seen along each primary ray where no object is drawn
// (drawn first, no depth test or write; alpha 0 and object id 0 say "nothing").
#include <common/camera.glsl>
#include <common/uniforms.glsl>
#include <common/output.glsl>
#include <lighting/environment.glsl>

void main() {
    Ray ray = camera_ray(scene_camera(), gl_FragCoord.xy);
    f_color = vec4(environment(ray.dir), 0.0);
    f_object = 0;
#ifdef OUTPUT_NORMAL
    f_normal = vec4(0.0);
#endif
}
