// The bounding area of one analytic primitive, drawn without vertex
// attributes: gl_VertexID picks the corner. The primitive's chunk comes
// first in the program (ProgramCache chunks); PRIM_* name its entry points.
#include <common/camera.glsl>
#include <common/uniforms.glsl>
#include <common/primitive.glsl>
#include <common/bounds.glsl>

uniform vec4 u_prim[PRIM_VEC4S];                // view space, see the primitive's chunk

void main() {
    PRIM_TYPE prim = PRIM_UNPACK(u_prim);
    BoundVertex b = PRIM_BOUND(prim, scene_camera(), u_clip_from_view, gl_VertexID);
    gl_Position = b.position;
    gl_ClipDistance[0] = b.near_distance;
}
