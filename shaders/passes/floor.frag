// The floor probe's full-screen pass (gpuobjects/gl/floor.py): every
// attachment of the frame and its depth written at every pixel, with the
// depth test on, and nothing computed. What any pass that covers the frame
// must cost at least (docs/performance.md, "The floor").
layout(location = 0) out vec4 f_color;
layout(location = 1) out int f_object;
#ifdef OUTPUT_NORMAL
layout(location = 2) out vec4 f_normal;
#endif

uniform vec4 u_floor_color;
uniform int u_object_id;
uniform float u_floor_depth;

void main() {
    f_color = u_floor_color;
    f_object = u_object_id;
#ifdef OUTPUT_NORMAL
    f_normal = vec4(0.0, 0.0, 1.0, 0.0);
#endif
    gl_FragDepth = u_floor_depth;
}
