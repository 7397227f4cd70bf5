// The splat path's group cull (passes/spheres_splat.comp): before each
// phase, one invocation per work group of spheres tests the group's
// bounding sphere: out of view (beside the viewport, wholly before near or
// beyond far), or in a culled phase (u_cull) hidden by the tiles' farthest
// depths (primitives/sphere_cull.glsl), the group is skipped whole; the
// others are listed for the phase's indirect dispatch, which tests their
// spheres one by one as before.
// The bound holds every sphere of the group, so each of them would be
// culled too: the list changes the work, not the frame.
#include <common/camera.glsl>
#include <common/uniforms.glsl>
#include <primitives/sphere.glsl>
#include <primitives/sphere_splat.glsl>
#include <primitives/sphere_cull.glsl>

layout(local_size_x = 64) in;

layout(std430, binding = 5) readonly buffer Groups { uvec2 groups[]; };    // first sphere, count | id << 8
// per group id: the bounding sphere of its spheres (centre - anchor, radius)
layout(std430, binding = 14) readonly buffer GroupBounds { vec4 group_bounds[]; };
// the groups left: a DispatchIndirectCommand (one work group each), then from
// byte 256 (SplatPath.LIVE_OFFSET, where the depth pass binds them) the groups
layout(std430, binding = 15) buffer Live {
    uint live_groups;
    uint live_groups_y;
    uint live_groups_z;
    uint live_pad[61];
    uvec2 live[];
};

uniform mat4 u_view_from_object;
uniform uint u_group_offset;
uniform uint u_group_count;
uniform bool u_cull;

void main() {
    uint g = gl_GlobalInvocationID.x;
    if (g >= u_group_count) return;
    uvec2 group = groups[g + u_group_offset];
    Camera cam = scene_camera();
    vec4 b = group_bounds[group.y >> 8];
    Sphere s = Sphere((u_view_from_object * vec4(b.xyz, 1.0)).xyz, b.w);
    vec2 lo, hi;
    int bound = splat_box(cam, s, u_clip_from_view, lo, hi);
    if (bound == SPHERE_CULLED) return;
    ivec2 first, last;
    if (!splat_pixels(cam, lo, hi, first, last)) return;
    if (u_cull && bound == SPHERE_SQUARE && splat_hidden(cam, s, first, last)) return;
    live[atomicAdd(live_groups, 1u)] = group;
}
