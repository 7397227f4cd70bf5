// A cylinder set (gpuobjects/primitives/cylinders.py): one instance per
// cylinder, its bound the single cylinder's (primitives/cylinder.glsl,
// cylinder_bound_vertex: six vertices around both caps' outlines on screen),
// ray cast per fragment by passes/cylinders.frag.
//   PRECISE: the variant that casts in double (gpuobjects/precision.py): the
//     cylinders the pass culled on the CPU, in float64, each drawn as the
//     viewport (one triangle), which the pass scissors to the set's rectangle.
//   SET_PULLED: the splat path's wide cylinders (gpuobjects/gl/set_splat.py).
#include <common/camera.glsl>
#include <common/uniforms.glsl>
#include <common/bounds.glsl>
#include <primitives/cylinder.glsl>

#ifdef SET_PULLED
// The splat path's wide cylinders (passes/sets_splat.comp): an indirect draw whose
// instances index its list, the rows pulled from the set's buffer.
layout(std430, binding = 0) readonly buffer SetRows { vec4 set_rows[]; };
layout(std430, binding = 3) readonly buffer Big { uint big_header[4]; uint big[]; };
#define a_mid set_rows[2u * big[gl_InstanceID]]
#define a_half_axis set_rows[2u * big[gl_InstanceID] + 1u]
uniform mat4 u_view_from_object;
#define VIEW_FROM_OBJECT u_view_from_object
#else
#ifdef PRECISE
layout(location = 0) in dvec4 a_mid;            // (a dvec4 takes two locations)
layout(location = 2) in dvec4 a_half_axis;
uniform dmat4 u_view_from_object_d;
#define VIEW_FROM_OBJECT u_view_from_object_d
#else
layout(location = 0) in vec4 a_mid;             // per instance: midpoint - anchor, radius
layout(location = 1) in vec4 a_half_axis;       // midpoint to end (xyz)
uniform mat4 u_view_from_object;                // camera-relative, includes the anchor
#define VIEW_FROM_OBJECT u_view_from_object
#endif
#endif
uniform bool u_capped;

flat out real4 v_mid;                           // view space midpoint, half length
flat out real4 v_axis;                          // view space unit axis, radius
#ifdef SET_COLORS
// Per-cylinder colour, or one per half (SET_COLOR_HALVES: the start's, the end's).
#include <common/set_color.glsl>
#ifdef SET_PULLED
layout(std430, binding = 16) readonly buffer SetColors { uint set_colors[]; };
#ifdef SET_COLOR_HALVES
#define a_color uvec2(set_colors[2u * big[gl_InstanceID]], set_colors[2u * big[gl_InstanceID] + 1u])
flat out vec3 v_color_end;
#else
#define a_color set_colors[big[gl_InstanceID]]
#endif
#else
#ifdef SET_COLOR_HALVES
layout(location = 4) in uvec2 a_color;
flat out vec3 v_color_end;
#else
layout(location = 4) in uint a_color;
#endif
#endif
flat out vec3 v_color;
#endif

void main() {
    real3 mid = (VIEW_FROM_OBJECT * real4(a_mid.xyz, 1.0)).xyz;
    real3 half_axis = realmat3(VIEW_FROM_OBJECT) * a_half_axis.xyz;
    real half_length = length(half_axis);
    Cylinder c = Cylinder(mid, half_length, half_axis / half_length, u_capped, a_mid.w);
    v_mid = real4(c.mid, c.half_length);
    v_axis = real4(c.axis, c.radius);
#ifdef SET_COLORS
#ifdef SET_COLOR_HALVES
    v_color = set_color(a_color.x);
    v_color_end = set_color(a_color.y);
#else
    v_color = set_color(a_color);
#endif
#endif
#ifdef PRECISE
    gl_Position = vec4(float(gl_VertexID & 1) * 4.0 - 1.0, float(gl_VertexID >> 1) * 4.0 - 1.0, 0.5, 1.0);
    gl_ClipDistance[0] = 1.0;
#else
    BoundVertex b = cylinder_bound_vertex(c, scene_camera(), u_clip_from_view, gl_VertexID);
    gl_Position = b.position;
    gl_ClipDistance[0] = b.near_distance;
#endif
}
