// The precision of the ray casting code: float, or double where the frame
// needs it (PRECISE, defined for the stages that cast in double:
// gpuobjects/precision.py decides per object and frame, docs/precision.md).
// Hit code is written once in these types; without PRECISE they are the
// float types themselves, so a float program's source is what it always was.
// Shading, bounds and outputs stay float (GLSL has no double pow, exp, sin), but for exact
// shadow rays in a frame zoomed past float32's rounding (SHADOW_PRECISE, lighting/shadows.glsl).
#ifdef PRECISE
#define real double
#define real2 dvec2
#define real3 dvec3
#define real4 dvec4
#define realmat3 dmat3
#define realmat4 dmat4
#else
#define real float
#define real2 vec2
#define real3 vec3
#define real4 vec4
#define realmat3 mat3
#define realmat4 mat4
#endif
