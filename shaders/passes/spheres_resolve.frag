// Shade what the compute splat path (passes/spheres_splat.comp) left per
// pixel: the nearest sphere's index and exact window depth. Drawn as one
// full-screen triangle (passes/background.vert) with the depth test on, so
// meshes and other GPU Objects occlude it and it them.
//
// Twice, the second time only where the first marked a pixel:
//   RESOLVE_REPAIRED undefined: recomputes each pixel's depth from its
//     sphere (primitives/sphere_splat.glsl, the compute pass's very
//     expressions). Where it differs from the stored depth (two spheres won
//     the pixel at once and the earlier one's index stayed), where the ties
//     pass marked the pixel, or where the ties overflowed their list, the
//     pixel is marked (INDEX_MARK) and left to the repair. The first pixel
//     marked in a tile flags and lists the tile (tile_marks, tile_list) and
//     adds an instance to every window's second draw; any marked pixel arms
//     the repair's dispatch (commands: five words of draw per window, then
//     three of dispatch, whose y count it sets to 1).
//   RESOLVE_REPAIRED (drawn by passes/spheres_tiles.vert over the listed
//     tiles): shades the marked pixels, whose index the repair pass found.
#include <common/camera.glsl>
#include <common/uniforms.glsl>
#include <primitives/sphere.glsl>
#include <primitives/sphere_splat.glsl>
#include <lighting/shade_hit.glsl>
#ifdef USE_REFRACTION
#define PRIM_TYPE Sphere
#define PRIM_HITS hits_sphere
#include <lighting/refraction.glsl>
#endif


layout(std430, binding = 0) readonly buffer Spheres { vec4 spheres[]; };   // from u_sphere_base on
layout(std430, binding = 1) readonly buffer Depth { uint depth_bits[]; };
layout(std430, binding = 2) buffer Index { uint sphere_index[]; };
layout(std430, binding = 7) buffer TileMarks { uint tile_marks[]; };
layout(std430, binding = 8) buffer Commands { uint commands[]; };
layout(std430, binding = 9) buffer TileList { uint tile_list[]; };
layout(std430, binding = 10) readonly buffer Ties {     // only the count is read here
    uint tie_groups;
    uint tie_groups_y;
    uint tie_groups_z;
    uint tie_count;
};

#ifdef SET_COLORS
// Per-sphere colour (common/set_color.glsl), bound window by window as the spheres are.
#include <lighting/set_material.glsl>
layout(std430, binding = 16) readonly buffer SetColors { uint set_colors[]; };
#endif

#ifdef SEEN_RECORD
// The spheres this frame shows, each once, for the next frame of this size
// (gpuobjects/gl/sphere_seen.py): a DispatchIndirectCommand of one group per
// 64 entries, the count, the entries; and a bit per sphere. Recorded at each
// pixel shaded, with its settled index (here or, for a marked pixel, in the
// repaired draw).
layout(std430, binding = 11) buffer Seen {
    uint seen_groups;
    uint seen_groups_y;
    uint seen_groups_z;
    uint seen_count;
    uint seen[];
};
layout(std430, binding = 12) buffer SeenBits { uint seen_bits[]; };

void record_seen(uint i) {
    uint bit = 1u << (i & 31u);
    if ((seen_bits[i >> 5] & bit) != 0u) return;                // listed already: a read, no atomic
    if ((atomicOr(seen_bits[i >> 5], bit) & bit) == 0u) {       // its first pixel: listed once
        uint slot = atomicAdd(seen_count, 1u);                  // < spheres and < pixels: no overflow
        seen[slot] = i;
        if (slot % 64u == 0u) atomicAdd(seen_groups, 1u);
    }
}
#endif

uniform mat4 u_view_from_object;
uniform uint u_sphere_base;     // this draw resolves the pixels won by spheres
uniform uint u_sphere_owned;    // u_sphere_base .. u_sphere_base + u_sphere_owned - 1
uniform int u_tiles_x;
uniform int u_windows;
uniform uint u_tie_capacity;

void main() {
    Camera cam = scene_camera();
    ivec2 px = ivec2(gl_FragCoord.xy);
    uint p = uint(px.y * int(cam.resolution.x) + px.x);
    uint id = sphere_index[p];
    if (id == 0u) discard;
#ifdef RESOLVE_REPAIRED
    if ((id & INDEX_MARK) == 0u) discard;
    id &= ~INDEX_MARK;
    bool marked = false;
#else
    // Marked already (by the ties pass, or by another window's draw), or the
    // ties overflowed their list: every pixel to the repair.
    bool marked = (id & INDEX_MARK) != 0u || tie_count > u_tie_capacity;
#ifdef RESOLVE_MARK_ALL
    marked = true;              // tests: every pixel through the repair
#endif
#endif
    bool owned = id - 1u >= u_sphere_base && id - 1u - u_sphere_base < u_sphere_owned;
    if (!marked && !owned) discard;
    vec4 packed_sphere = spheres[owned ? id - 1u - u_sphere_base : 0u];
    Sphere s = splat_view_sphere(u_view_from_object, packed_sphere);
    uint z_bits = depth_bits[p];
    float d;
    bool hit_here = splat_view_depth(cam, splat_sphere(s), px, d);
#ifndef RESOLVE_REPAIRED
    if (marked || !hit_here || splat_depth_bits(cam, d) != z_bits) {
        sphere_index[p] = INDEX_MARK;
        uint tile = uint((px.y >> 3) * u_tiles_x + (px.x >> 3));
        if (atomicExchange(tile_marks[tile], 1u) == 0u) {  // the first pixel marked in this tile
            tile_list[atomicAdd(commands[1], 1u)] = tile;
            for (int w = 1; w < u_windows; ++w) atomicAdd(commands[5 * w + 1], 1u);
        }
        for (int w = 0; w < u_windows; ++w) commands[5 * u_windows + 3 * w + 1] = 1u;
        discard;
    }
#endif
#ifdef SEEN_RECORD
    record_seen(id - 1u);
#endif
    // The hit from the splat's depth (the repaired pixels' too: the repair
    // matched these bits exactly).
    float z = uintBitsToFloat(z_bits);
    Ray ray = camera_ray(cam, fragment_position());
    Hit hit;
    hit.t = view_depth_of(cam, z) / -ray.dir.z;
    if (hit_here) hit.t = d / -ray.dir.z;
    hit.normal = normalize(ray.origin + hit.t * ray.dir - s.center);
#ifdef USE_REFRACTION
    vec3 transmitted = transmitted_direction(ray, hit, object_material().ior, s);
#else
    vec3 transmitted = vec3(0.0);
#endif
#ifdef SET_COLORS
    shade_material_and_write(cam, ray, hit, set_material(set_color(set_colors[owned ? id - 1u - u_sphere_base : 0u])),
                             transmitted);
#else
    shade_and_write(cam, ray, hit, transmitted);
#endif
    gl_FragDepth = z;           // the splat's own depth, bit for bit
}
