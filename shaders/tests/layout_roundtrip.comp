// A primitive's parameters through its generated unpack and back (the
// layout's round-trip test, tests/test_protocol.py): what the GLSL struct
// holds must be what Python packed, in float and, under PRECISE, in double.
// The kind's <layout/NAME_flatten.glsl> comes first (ProgramCache chunks);
// PRIM_UNPACK and PRIM_FLATTEN name its functions.
#include <common/real.glsl>
#include <generated/constants.glsl>
layout(local_size_x = 1) in;

#ifdef PRECISE
uniform dvec4 u_prim_d[PRIM_VEC4S];
#define PRIM_PARAMS u_prim_d
#else
uniform vec4 u_prim[PRIM_VEC4S];
#define PRIM_PARAMS u_prim
#endif
layout(std430, binding = 0) buffer Result {
    real4 result[PRIM_VEC4S];
};

void main() {
    real4 p[PRIM_VEC4S];
    PRIM_FLATTEN(PRIM_UNPACK(PRIM_PARAMS), p);
    for (int i = 0; i < PRIM_VEC4S; ++i) result[i] = p[i];
}
