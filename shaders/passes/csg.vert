// The bounding area of a CSG object: the back faces of the box around its
// tree's extent (unions join leaf boxes, intersections meet them).
#include <common/camera.glsl>
#include <common/uniforms.glsl>
#include <common/primitive.glsl>
#include <common/bounds.glsl>
#include <primitives/box.glsl>

uniform vec4 u_prim[PRIM_VEC4S];                // the box, view space

void main() {
#ifdef BOUND_VIEWPORT
    // The variant that casts in double: the viewport, scissored to the tree's rectangle (primitive.vert).
    gl_Position = vec4(float(gl_VertexID & 1) * 4.0 - 1.0, float(gl_VertexID >> 1) * 4.0 - 1.0, 0.5, 1.0);
    gl_ClipDistance[0] = 1.0;
#else
    BoundVertex b = box_bound_vertex(unpack_box(u_prim), scene_camera(), u_clip_from_view, gl_VertexID);
    gl_Position = b.position;
    gl_ClipDistance[0] = b.near_distance;
#endif
}
