#include <common/camera.glsl>
#include <common/uniforms.glsl>

layout(location = 0) in vec3 a_position;        // object space - anchor
layout(location = 1) in vec3 a_normal;          // object space
uniform mat4 u_view_from_object;                // camera-relative, includes the anchor
uniform mat3 u_normal_view_from_object;

out vec3 v_position;                            // view space
out vec3 v_normal;                              // view space, not normalised

void main() {
    vec4 p = u_view_from_object * vec4(a_position, 1.0);
    v_position = p.xyz;
    v_normal = u_normal_view_from_object * a_normal;
    gl_Position = u_clip_from_view * p;
    gl_ClipDistance[0] = u_far + p.z;           // far - view depth
}
