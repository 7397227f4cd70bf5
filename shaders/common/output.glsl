// Fragment outputs of every pass: the frame contract's attachments.
#include <common/uniforms.glsl>

layout(location = 0) out vec4 f_color;    // linear RGBA
layout(location = 1) out int f_object;    // object id, 0 = nothing
#ifdef OUTPUT_NORMAL
layout(location = 2) out vec4 f_normal;   // world-space outward unit normal
#endif

uniform int u_object_id;

void write_outputs(vec3 color, vec3 normal_view) {
    f_color = vec4(color, 1.0);
    f_object = u_object_id;
#ifdef OUTPUT_NORMAL
    f_normal = vec4(u_world_from_view * normal_view, 0.0);
#endif
}
