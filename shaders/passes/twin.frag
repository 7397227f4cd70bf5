// An object this context cannot cast precisely enough, cast on the CPU by its
// float64 twin (gpuobjects/gl/twin_pass.py): its colour, normal and window
// depth for the pixels of its rectangle (u_twin_origin: the lower left),
// written as every ray cast pass writes them.
#include <common/output.glsl>

uniform sampler2D u_twin_color;     // linear RGB; alpha 1 where the twin hit
uniform sampler2D u_twin_depth;     // window depth
uniform sampler2D u_twin_normal;    // world-space outward normal
uniform ivec2 u_twin_origin;

void main() {
    ivec2 p = ivec2(gl_FragCoord.xy) - u_twin_origin;
    vec4 c = texelFetch(u_twin_color, p, 0);
    if (c.a == 0.0) discard;
    vec3 n = texelFetch(u_twin_normal, p, 0).xyz;
    write_outputs(c.rgb, transpose(u_world_from_view) * n);     // outputs take the view-space normal
    gl_FragDepth = texelFetch(u_twin_depth, p, 0).r;
}
