// An ellipsoid set (gpuobjects/primitives/ellipsoids.py): one instance per
// ellipsoid, the single ellipsoid of primitives/quadric.glsl (its bound the
// octagon fan around the silhouette ellipse, 18 vertices), ray cast per
// fragment by passes/ellipsoids.frag.
//   PRECISE: the ellipsoids the pass culled on the CPU, in float64, each drawn
//     as the viewport (one triangle), scissored to the set's rectangle.
//   SET_PULLED: the splat path's wide ellipsoids (gpuobjects/gl/set_splat.py).
#include <common/camera.glsl>
#include <common/uniforms.glsl>
#include <common/bounds.glsl>
#include <primitives/ellipsoids.glsl>

#ifdef SET_PULLED
// The splat path's wide ellipsoids (passes/sets_splat.comp): an indirect draw whose
// instances index its list, the rows pulled from the set's buffer.
layout(std430, binding = 0) readonly buffer SetRows { vec4 set_rows[]; };
layout(std430, binding = 3) readonly buffer Big { uint big_header[4]; uint big[]; };
#define a_m0 set_rows[3u * big[gl_InstanceID]]
#define a_m1 set_rows[3u * big[gl_InstanceID] + 1u]
#define a_m2 set_rows[3u * big[gl_InstanceID] + 2u]
uniform mat4 u_view_from_object;
#define VIEW_FROM_OBJECT u_view_from_object
#else
#ifdef PRECISE
layout(location = 0) in dvec4 a_m0;            // (a dvec4 takes two locations)
layout(location = 2) in dvec4 a_m1;
layout(location = 4) in dvec4 a_m2;
uniform dmat4 u_view_from_object_d;
#define VIEW_FROM_OBJECT u_view_from_object_d
#else
layout(location = 0) in vec4 a_m0;              // per instance: the columns of M (xyz), centre - anchor (w)
layout(location = 1) in vec4 a_m1;
layout(location = 2) in vec4 a_m2;
uniform mat4 u_view_from_object;                // camera-relative, includes the anchor
#define VIEW_FROM_OBJECT u_view_from_object
#endif
#endif

flat out real4 v_m0;                            // view space: the columns of M, the centre in w
flat out real4 v_m1;
flat out real4 v_m2;
#ifdef SET_COLORS
#include <common/set_color.glsl>
#ifdef SET_PULLED
layout(std430, binding = 16) readonly buffer SetColors { uint set_colors[]; };
#define a_color set_colors[big[gl_InstanceID]]
#else
layout(location = 6) in uint a_color;
#endif
flat out vec3 v_color;
#endif

void main() {
    realmat3 rot = realmat3(VIEW_FROM_OBJECT);
    real3 center = (VIEW_FROM_OBJECT * real4(a_m0.w, a_m1.w, a_m2.w, 1.0)).xyz;
    v_m0 = real4(rot * a_m0.xyz, center.x);
    v_m1 = real4(rot * a_m1.xyz, center.y);
    v_m2 = real4(rot * a_m2.xyz, center.z);
#ifdef SET_COLORS
    v_color = set_color(a_color);
#endif
#ifdef PRECISE
    gl_Position = vec4(float(gl_VertexID & 1) * 4.0 - 1.0, float(gl_VertexID >> 1) * 4.0 - 1.0, 0.5, 1.0);
    gl_ClipDistance[0] = 1.0;
#else
    Quadric e = ellipsoid_quadric(center, v_m0.xyz, v_m1.xyz, v_m2.xyz);
    BoundVertex b = quadric_bound_vertex(e, scene_camera(), u_clip_from_view, gl_VertexID);
    gl_Position = b.position;
    gl_ClipDistance[0] = b.near_distance;
#endif
}
