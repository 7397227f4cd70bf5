// The compute splat path of a sphere set (after Schuetz, Kerbl and Wimmer,
// "Rendering Point Clouds with Compute Shaders and Vertex Order
// Optimization", 2021), exact: one invocation per sphere casts the pixel
// centres of its box of pixels (splat_box, primitives/sphere_splat.glsl: the
// projected outline's bounding box) and keeps per pixel the nearest
// window depth with an atomic on its float bits (positive floats order as
// their bits). GL has no 64-bit atomics, so the index of the sphere goes in
// a second word:
//   SPLAT_PASS 0: depth (atomicMax, reversed Z; atomicMin, DEPTH_FORWARD),
//                 and a sphere that made a pixel nearer stores its index + 1
//                 there; one that met its own depth lists the tie for
//                 passes/spheres_ties.comp. Two spheres winning one pixel at
//                 once can leave the earlier one's index beside the later
//                 one's depth; the resolve recomputes every pixel's depth
//                 from its index and marks those (INDEX_MARK) for the repair
//                 below.
//                 Spheres whose square is wider than u_max_side pixels, or
//                 that need the whole viewport, go to the raster path's
//                 indirect draw instead (u_big);
//                 SPLAT_COMPACT: a culled phase in two dispatches; this one
//                 lists the spheres the tiles do not hide, and the second
//                 (SPLAT_LISTED) casts them, 64 to a work group: cast where
//                 they lie, the few survivors among many hidden spheres would
//                 each hold a whole SIMD batch of lanes through its box.
//                 SPLAT_LISTED: the spheres of a list, unculled: the
//                 survivors, or those the last frame of this size showed
//                 (listed by passes/spheres_resolve.frag, SEEN_RECORD), cast first
//                 as the occluders;
//                 SPLAT_SKIP_LISTED: the cells' groups after those, skipping
//                 them, so each sphere is cast once.
//                 SPLAT_MARK_TILES: a sphere that made a pixel nearer also
//                 flags the 8 x 8 tiles of its box (tile_held), for the
//                 resolve drawn tile by tile (passes/spheres_tiles.vert,
//                 TILES_HELD): every pixel some sphere won lies in a flagged
//                 tile.
//   SPLAT_PASS 1: the repair, dispatched indirectly and only when the
//                 resolve marked a pixel: at each marked pixel, the sphere
//                 whose hit equals the stored depth writes its index + 1
//                 (atomicMax: ties resolve by index here too).
// passes/spheres_resolve.frag shades each covered pixel once and writes the
// exact depth into the shared frame, depth-tested with meshes.
// Orthographic boxes are the raster path's square, widened by 1/64 pixel
// (its rounding is 1e-6 of it) where the raster path widens it by half a
// pixel for rasterisation; perspective ones, primitives/sphere_splat.glsl.
#define SPHERE_BOUND_MARGIN (1.0 / 32.0)
#include <common/camera.glsl>
#include <common/uniforms.glsl>
#include <primitives/sphere.glsl>
#include <primitives/sphere_splat.glsl>
#include <primitives/sphere_cull.glsl>


layout(local_size_x = 64) in;

// centre - anchor, radius: the window of the set from sphere u_sphere_base on
// (a set beyond one storage buffer's limit is drawn window by window).
layout(std430, binding = 0) readonly buffer Spheres { vec4 spheres[]; };
#if SPLAT_PASS == 0
layout(std430, binding = 1) buffer Depth { uint depth_bits[]; };
#else
layout(std430, binding = 1) readonly buffer Depth { uint depth_bits[]; };
#endif
// index + 1 of the sphere at each pixel (0: none); the resolve sets
// INDEX_MARK where it is not the sphere of the stored depth
layout(std430, binding = 2) buffer Index { uint sphere_index[]; };
// One bit per sphere: whether it was the nearest (or tied) at some pixel when
// its depth went in (pass 0). Depths only grow nearer, so a sphere that never
// was can be the final one nowhere, and pass 1 skips it.
layout(std430, binding = 4) buffer Won { uint won[]; };
layout(std430, binding = 3) buffer Big {                                  // DrawArraysIndirectCommand + list
    uint big_count;             // 4 vertices per quad
    uint big_instances;
    uint big_first;
    uint big_base_instance;
    uint big[];
};

// Work groups run the spheres cell by cell, nearest cell first (the set is
// stored sorted by cell; the order of its groups comes each frame). Each
// phase runs the groups passes/spheres_groups.comp left, in any order.
// The tiles' farthest depths: primitives/sphere_cull.glsl.
layout(std430, binding = 5) readonly buffer Groups { uvec2 groups[]; };    // first sphere, count (<= 64) | id << 8
#if SPLAT_PASS == 0
// Each tie (below): the sphere and its tied pixels' rectangle; and the work
// groups of the pass that settles them (a DispatchIndirectCommand: 1 group
// per 64 entries).
layout(std430, binding = 10) buffer Ties {
    uint tie_groups;
    uint tie_groups_y;
    uint tie_groups_z;
    uint tie_count;
    uvec4 ties[];               // sphere, first pixel (x | y << 16), last pixel
};
uniform uint u_tie_capacity;
#endif
#ifdef SPLAT_LISTED
// A list of spheres and their count: the survivors of a cull (SPLAT_COMPACT),
// or the spheres the last frame of this size showed (its resolve listed them:
// SEEN_RECORD, passes/spheres_resolve.frag).
layout(std430, binding = 11) readonly buffer Listed {
    uint listed_groups;
    uint listed_groups_y;
    uint listed_groups_z;
    uint listed_count;
    uint listed[];
};
#endif
#ifdef SPLAT_COMPACT
// The spheres this phase's cull leaves, for the SPLAT_LISTED dispatch (a
// DispatchIndirectCommand of one group per 64, the count, the spheres).
// Beyond the capacity a survivor is cast here, as without the list.
layout(std430, binding = 13) buffer Survivors {
    uint survivor_groups;
    uint survivor_groups_y;
    uint survivor_groups_z;
    uint survivor_count;
    uint survivors[];
};
uniform uint u_survivor_capacity;
#endif
#ifdef SPLAT_SKIP_LISTED
// One bit per sphere: whether it is in the last frame's list.
layout(std430, binding = 12) readonly buffer ListedBits { uint listed_bits[]; };
#endif
#if SPLAT_PASS == 1
// Non-zero in each 8 x 8 tile where the resolve marked a pixel.
layout(std430, binding = 7) readonly buffer TileMarks { uint tile_marks[]; };
#endif

#ifdef SPLAT_MARK_TILES
layout(std430, binding = 17) writeonly buffer TileHeld { uint tile_held[]; };
#endif

uniform mat4 u_view_from_object;
uniform uint u_group_offset;
uniform uint u_sphere_base;
uniform uint u_big_capacity;
uniform float u_max_side;
uniform bool u_cull;

#ifdef DEPTH_FORWARD
#define KEEP_NEAREST atomicMin
#else
#define KEEP_NEAREST atomicMax
#endif

void main() {
#ifdef SPLAT_LISTED
    if (gl_GlobalInvocationID.x >= listed_count) return;
    uint i = listed[gl_GlobalInvocationID.x];
#else
    uvec2 group = groups[gl_WorkGroupID.x + u_group_offset];
    if (gl_LocalInvocationID.x >= (group.y & 0xffu)) return;
    uint i = group.x + gl_LocalInvocationID.x;
#endif
#ifdef SPLAT_SKIP_LISTED
    if ((listed_bits[i >> 5] & (1u << (i & 31u))) != 0u) return;     // cast already, from the list
#endif
#if SPLAT_PASS == 1
    if ((won[i >> 5] & (1u << (i & 31u))) == 0u) return;     // before its bounds: most spheres end here
#endif
    Camera cam = scene_camera();
    vec4 packed_sphere = spheres[i - u_sphere_base];
    Sphere s = splat_view_sphere(u_view_from_object, packed_sphere);
    vec2 lo, hi;
    int bound = splat_box(cam, s, u_clip_from_view, lo, hi);
    if (bound == SPHERE_CULLED) return;                 // before near or beyond far
    bool whole_view = bound == SPHERE_VIEWPORT;
    ivec2 first, last;
    if (!splat_pixels(cam, lo, hi, first, last)) return;
#if SPLAT_PASS == 0
    if (whole_view || float(max(last.x - first.x, last.y - first.y) + 1) > u_max_side) {
        uint slot = atomicAdd(big_instances, 1u);
        if (slot < u_big_capacity) big[slot] = i;
        return;
    }
#else
    if (whole_view || float(max(last.x - first.x, last.y - first.y) + 1) > u_max_side) return;
#endif
#if SPLAT_PASS == 0
    bool nearest = false;
#endif
#if SPLAT_PASS == 0
    if (u_cull) {
        if (splat_hidden(cam, s, first, last)) return;
#ifdef SPLAT_COMPACT
        uint slot = atomicAdd(survivor_count, 1u);
        if (slot < u_survivor_capacity) {
            survivors[slot] = i;
            if (slot % 64u == 0u) atomicAdd(survivor_groups, 1u);
            return;
        }
#endif
    }
#endif
#if SPLAT_PASS == 1
    bool marked = false;
    for (int ty = first.y >> 3; ty <= last.y >> 3 && !marked; ++ty) {
        for (int tx = first.x >> 3; tx <= last.x >> 3; ++tx) {
            if (tile_marks[ty * u_tiles_x + tx] != 0u) {
                marked = true;
                break;
            }
        }
    }
    if (!marked) return;
#endif
    int width = int(cam.resolution.x);
    SplatSphere ss = splat_sphere(s);
#if SPLAT_PASS == 0
    ivec2 tie_lo = ivec2(1 << 30), tie_hi = ivec2(-1);     // the pixels where this sphere tied
#endif
    for (int y = first.y; y <= last.y; ++y) {
        for (int x = first.x; x <= last.x; ++x) {
            float d;
            if (!splat_view_depth(cam, ss, ivec2(x, y), d)) continue;
            uint bits = splat_depth_bits(cam, d);
            uint p = uint(y * width + x);
#if SPLAT_PASS == 0
            uint before = KEEP_NEAREST(depth_bits[p], bits);
#ifdef SPLAT_LATE_STORES
            // tests: every sphere's index lands as if its store came last, as a lost
            // race leaves one (a tied sphere stores nothing, here as in a race); the
            // resolve must find and mark every index left wrong
            if (bits != before) sphere_index[p] = i + 1u;
#endif
            if (NEARER(bits, before)) {
                sphere_index[p] = i + 1u;
                nearest = true;
            } else if (bits == before) {
                tie_lo = min(tie_lo, ivec2(x, y));
                tie_hi = max(tie_hi, ivec2(x, y));
            }
#else
            if (bits == depth_bits[p] && (sphere_index[p] & INDEX_MARK) != 0u)
                atomicMax(sphere_index[p], (i + 1u) | INDEX_MARK);
#endif
        }
    }
#if SPLAT_PASS == 0
    // A tie: this sphere met a stored depth equal to its own. The first of the
    // spheres tied there stored its index; this one lists itself and the
    // rectangle of its tied pixels for passes/spheres_ties.comp, which keeps
    // the larger index wherever the depth stayed theirs, so ties resolve by
    // index, not by timing. Handled after the loop (a store in it would cost
    // every pixel a masked scatter). Beyond the list's capacity (the count
    // still grows), the resolve sends every pixel to the repair instead. A
    // tied sphere counts as won, so the repair sees it.
    if (tie_hi.x >= 0) {
        uint slot = atomicAdd(tie_count, 1u);
        if (slot < u_tie_capacity) {
            ties[slot] = uvec4(i, uint(tie_lo.x) | (uint(tie_lo.y) << 16), uint(tie_hi.x) | (uint(tie_hi.y) << 16), 0u);
            if (slot % 64u == 0u) atomicAdd(tie_groups, 1u);
        }
    }
    if (nearest || tie_hi.x >= 0) atomicOr(won[i >> 5], 1u << (i & 31u));
#ifdef SPLAT_MARK_TILES
    if (nearest) {
        for (int ty = first.y >> 3; ty <= last.y >> 3; ++ty)
            for (int tx = first.x >> 3; tx <= last.x >> 3; ++tx) tile_held[ty * u_tiles_x + tx] = 1u;
    }
#endif
#endif
}
