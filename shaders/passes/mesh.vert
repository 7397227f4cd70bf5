#include <common/camera.glsl>
#include <common/uniforms.glsl>

layout(location = 0) in vec3 a_position;        // object space - anchor
layout(location = 1) in vec3 a_normal;          // object space
uniform mat4 u_view_from_object;                // camera-relative, includes the anchor
uniform mat3 u_normal_view_from_object;

#ifdef MESH_CLIP
// Triangles far wider than the view go through passes/mesh_clip.geom, which clips them to
// just beyond it in double: this stage's outputs are its inputs, and their clip position in
// double beside them.
#define v_position vs_position
#define v_normal vs_normal
uniform dmat4 u_clip_from_object_d;             // clip_from_view * view_from_object, float64
out dvec4 vs_clip;
#endif

out vec3 v_position;                            // view space
out vec3 v_normal;                              // view space, not normalised

void main() {
    vec4 p = u_view_from_object * vec4(a_position, 1.0);
    v_position = p.xyz;
    v_normal = u_normal_view_from_object * a_normal;
    gl_Position = u_clip_from_view * p;
    gl_ClipDistance[0] = u_far + p.z;           // far - view depth
#ifdef MESH_CLIP
    vs_clip = u_clip_from_object_d * dvec4(a_position, 1.0);
#endif
}
