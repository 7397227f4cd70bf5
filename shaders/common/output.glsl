// Fragment outputs of every pass: the frame contract's attachments.
#include <common/uniforms.glsl>

layout(location = 0) out vec4 f_color;    // linear RGBA
layout(location = 1) out int f_object;    // object id, 0 = nothing
#ifdef OUTPUT_NORMAL
layout(location = 2) out vec4 f_normal;   // world-space outward unit normal
#endif

uniform int u_object_id;

#ifdef CONSERVATIVE_DEPTH
// A pass whose rasterised bound lies in front of every hit it writes (the
// sphere quads, primitives/sphere.glsl): reversed Z, the depth written is
// never greater than the fragment's, so the GPU may reject a fragment by
// that depth before running the shader. Declared before any use.
layout(depth_less) out float gl_FragDepth;
#endif

void write_outputs(vec3 color, vec3 normal_view) {
#ifdef OUTPUT_GAMMA
    // Another renderer's 8-bit framebuffer holding display values (pyrender
    // writes pow(linear, 1 / 2.2)): the same encoding, so both match.
    f_color = vec4(pow(max(color, vec3(0.0)), vec3(1.0 / OUTPUT_GAMMA)), 1.0);
#else
    f_color = vec4(color, 1.0);
#endif
    f_object = u_object_id;
#ifdef OUTPUT_NORMAL
    f_normal = vec4(u_world_from_view * normal_view, 0.0);
#endif
}
