// The spheres a splat frame shows (passes/spheres_splat.comp): after the
// repair, every sphere whose index some pixel holds goes once into a list
// (and a bit per sphere), which the next frame of the same size draws first,
// unculled, as its occluders (SPLAT_LISTED). Two-phase occlusion culling:
// what was in front a frame ago mostly still is, so the tiles' farthest
// depths are tight before the rest of the set is tested against them. The
// list changes only which spheres are cast before which: the frame is the
// same with any list.
//
// One invocation per SEEN_ROWS pixels of a column (gpuobjects/gl/sphere_seen.py
// sets it), within the set's screen rectangle; a run of pixels held by one
// sphere costs one atomic.
#include <common/camera.glsl>
#include <common/uniforms.glsl>
#include <primitives/sphere_splat.glsl>

layout(local_size_x = 64) in;

layout(std430, binding = 2) readonly buffer Index { uint sphere_index[]; };
// this frame's list: a DispatchIndirectCommand of one group per 64 entries, the count, the entries
layout(std430, binding = 11) buffer Seen {
    uint seen_groups;
    uint seen_groups_y;
    uint seen_groups_z;
    uint seen_count;
    uint seen[];
};
layout(std430, binding = 12) buffer SeenBits { uint seen_bits[]; };

uniform ivec4 u_rect;           // x, y, width, height of the set's pixels

void main() {
    Camera cam = scene_camera();
    int k = int(gl_GlobalInvocationID.x);
    int bands = (u_rect.w + SEEN_ROWS - 1) / SEEN_ROWS;
    if (k >= bands * u_rect.z) return;
    int x = u_rect.x + k % u_rect.z;        // neighbouring invocations, neighbouring columns
    int y0 = u_rect.y + (k / u_rect.z) * SEEN_ROWS;
    int y1 = min(y0 + SEEN_ROWS, u_rect.y + u_rect.w);
    int width = int(cam.resolution.x);
    uint last = 0u;
    for (int y = y0; y < y1; ++y) {
        uint id = sphere_index[y * width + x] & ~INDEX_MARK;
        if (id == 0u || id == last) continue;
        last = id;
        uint i = id - 1u;
        uint bit = 1u << (i & 31u);
        if ((atomicOr(seen_bits[i >> 5], bit) & bit) == 0u) {     // its first pixel: listed once
            uint slot = atomicAdd(seen_count, 1u);              // < spheres and < pixels: no overflow
            seen[slot] = i;
            if (slot % 64u == 0u) atomicAdd(seen_groups, 1u);
        }
    }
}
