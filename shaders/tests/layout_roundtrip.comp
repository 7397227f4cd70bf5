// A primitive's parameters through its generated unpack and back (the
// layout's round-trip test, tests/test_protocol.py): what the GLSL struct
// holds must be what Python packed. The kind's <layout/NAME_flatten.glsl>
// comes first (ProgramCache chunks); PRIM_UNPACK and PRIM_FLATTEN name its
// functions.
layout(local_size_x = 1) in;

uniform vec4 u_prim[PRIM_VEC4S];
layout(std430, binding = 0) buffer Result {
    vec4 result[PRIM_VEC4S];
};

void main() {
    vec4 p[PRIM_VEC4S];
    PRIM_FLATTEN(PRIM_UNPACK(u_prim), p);
    for (int i = 0; i < PRIM_VEC4S; ++i) result[i] = p[i];
}
