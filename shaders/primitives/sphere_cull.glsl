// The splat path's tile cull, shared by its depth pass (passes/spheres_splat.comp,
// per sphere) and its group cull (passes/spheres_groups.comp, per work group's
// bounding sphere): the farthest depth in each 8 x 8 tile after the phases
// before this one (passes/spheres_tiles.comp). A sphere whose nearest point
// lies beyond it in every tile its box of pixels touches is hidden.
#include <common/camera.glsl>
#include <primitives/sphere.glsl>
#include <primitives/sphere_splat.glsl>

layout(std430, binding = 6) readonly buffer Tiles { uint tile_far[]; };

uniform int u_tiles_x;

#ifdef DEPTH_FORWARD
#define NEARER(a, b) ((a) < (b))
#else
#define NEARER(a, b) ((a) > (b))
#endif

// The pixels whose centres x + 0.5 (or, under SAMPLE_PASS, whose drawn samples:
// primitives/sphere_splat.glsl) lie in [lo, hi], within the viewport; false: none.
bool splat_pixels(Camera cam, vec2 lo, vec2 hi, out ivec2 first, out ivec2 last) {
    first = max(ivec2(ceil(lo - SPLAT_SAMPLE)), ivec2(0));
    last = min(ivec2(floor(hi - SPLAT_SAMPLE)), ivec2(cam.resolution) - 1);
    return all(greaterThanEqual(last, first));
}

// Whether the tiles of pixels first..last hide view-space sphere s.
bool splat_hidden(Camera cam, Sphere s, ivec2 first, ivec2 last) {
    uint front_bits = floatBitsToUint(window_depth(cam, max(-s.center.z - s.radius, cam.near)));
    for (int ty = first.y >> 3; ty <= last.y >> 3; ++ty) {
        for (int tx = first.x >> 3; tx <= last.x >> 3; ++tx) {
            if (!NEARER(tile_far[ty * u_tiles_x + tx], front_bits)) return false;
        }
    }
    return true;
}
