// The compute splat path of an instanced set (gpuobjects/gl/set_splat.py), any kind:
// the kind's chunk leads (common/set_splat.glsl says what it gives). One invocation
// per member casts the pixels of its box (set_member_box) with the quads path's
// cast (set_member_hit) and keeps per pixel the nearest window depth by an atomic
// on its float bits (positive floats order as their bits). GL has no 64-bit
// atomics, so the member goes in a second word, by a second pass of the same
// program (u_pass: one program, so both passes get the same bits from the same
// code):
//   u_pass 0: the depths; a member nearest or tied at some pixel when its depth
//             went in is flagged (won). Depths only grow nearer, so a member
//             never flagged is the final one nowhere. Members whose box is
//             wider than u_max_side pixels, or that are not wholly beyond near,
//             are listed for the instanced quads instead (big: an indirect draw).
//   u_pass 1: the flagged members again: where a member's depth is the pixel's
//             final depth, atomicMax of its index + 1 (ties go to the larger
//             index: the frame never depends on timing).
// passes/sets_resolve.frag then shades each pixel once. Every buffer is left as
// it was found, cleared (the won bits here, the pixels' words by the resolve): no
// clear between the draws of a multisampled frame's samples (gpuobjects/gl/set_splat.py
// says why).
#include <common/camera.glsl>
#include <common/uniforms.glsl>

layout(local_size_x = 64) in;

layout(std430, binding = 1) buffer Depth { uint depth_bits[]; };
layout(std430, binding = 2) buffer Index { uint member_index[]; };
layout(std430, binding = 3) buffer Big {            // DrawArraysIndirectCommand + list
    uint big_count;
    uint big_instances;
    uint big_first;
    uint big_base_instance;
    uint big[];
};
layout(std430, binding = 4) buffer Won { uint won[]; };

uniform mat4 u_view_from_object;
uniform uint u_count;
uniform uint u_pass;
uniform float u_max_side;

#ifdef DEPTH_FORWARD
#define KEEP_NEAREST atomicMin
#else
#define KEEP_NEAREST atomicMax
#endif

void main() {
    uint i = (gl_WorkGroupID.y * gl_NumWorkGroups.x + gl_WorkGroupID.x) * 64u + gl_LocalInvocationID.x;
    if (i >= u_count) return;
    if (u_pass == 1u) {
        uint bit = 1u << (i & 31u);
        if ((won[i >> 5] & bit) == 0u) return;
        atomicAnd(won[i >> 5], ~bit);                 // left clear for the next frame
    }
    Camera cam = scene_camera();
    SetMember m = set_member(u_view_from_object, i);
    vec2 lo, hi;
    int bound = set_member_box(cam, m, lo, hi);
    if (bound == SPHERE_CULLED) return;
    ivec2 first, last;
    if (!splat_pixels(cam, lo, hi, first, last)) return;
    if (bound == SPHERE_VIEWPORT || float(max(last.x - first.x, last.y - first.y) + 1) > u_max_side) {
        if (u_pass == 0u) big[atomicAdd(big_instances, 1u)] = i;     // the list holds every member
        return;
    }
    int width = int(cam.resolution.x);
    bool nearest = false;
    for (int y = first.y; y <= last.y; ++y) {
        for (int x = first.x; x <= last.x; ++x) {
            Ray ray;
            Hit hit;
            if (!set_member_hit(cam, m, vec2(x, y) + SPLAT_SAMPLE, ray, hit)) continue;
            // the view depth as shade_material_and_write forms it (lighting/shade_hit.glsl)
            uint bits = floatBitsToUint(window_depth(cam, -(ray.origin.z + hit.t * ray.dir.z)));
            uint p = uint(y * width + x);
            if (u_pass == 0u) {
                if (!NEARER(KEEP_NEAREST(depth_bits[p], bits), bits)) nearest = true;
            } else if (bits == depth_bits[p]) {
                atomicMax(member_index[p], i + 1u);
            }
        }
    }
    if (nearest) atomicOr(won[i >> 5], 1u << (i & 31u));
}
