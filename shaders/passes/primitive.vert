// The bounding area of one analytic primitive, drawn without vertex
// attributes: gl_VertexID picks the corner. The primitive's chunk comes
// first in the program (ProgramCache chunks); PRIM_* name its entry points.
#include <common/camera.glsl>
#include <common/uniforms.glsl>
#include <common/primitive.glsl>
#include <common/bounds.glsl>

uniform vec4 u_prim[PRIM_VEC4S];                // view space, see the primitive's chunk

void main() {
#ifdef BOUND_VIEWPORT
    // The variant that casts in double (gpuobjects/precision.py): one triangle over the
    // viewport, which the pass scissors to the object's rectangle found in float64 (a
    // float32 bound of a view narrowed 1e5 times and more would be off by pixels).
    gl_Position = vec4(float(gl_VertexID & 1) * 4.0 - 1.0, float(gl_VertexID >> 1) * 4.0 - 1.0, 0.5, 1.0);
    gl_ClipDistance[0] = 1.0;
#else
    PRIM_TYPE prim = PRIM_UNPACK(u_prim);
    BoundVertex b = PRIM_BOUND(prim, scene_camera(), u_clip_from_view, gl_VertexID);
    gl_Position = b.position;
    gl_ClipDistance[0] = b.near_distance;
#endif
}
