#include <common/camera.glsl>
#include <common/uniforms.glsl>
#include <primitives/sphere.glsl>

layout(location = 0) in vec4 a_sphere;          // per instance: centre - anchor, radius
uniform mat4 u_view_from_object;                // camera-relative, includes the anchor

flat out vec4 v_sphere;                         // view-space centre, radius

void main() {
    Camera cam = scene_camera();
    Sphere s = Sphere((u_view_from_object * vec4(a_sphere.xyz, 1.0)).xyz, a_sphere.w);
    v_sphere = vec4(s.center, s.radius);
    gl_Position = sphere_bound_vertex(s, cam, u_clip_from_view, gl_VertexID);
}
