// The compute splat path of a sphere set (after Schuetz, Kerbl and Wimmer,
// "Rendering Point Clouds with Compute Shaders and Vertex Order
// Optimization", 2021), exact: one invocation per sphere casts the pixel
// centres of its bounding square (the same square, half a pixel wider, as
// the raster path's, primitives/sphere.glsl) and keeps per pixel the nearest
// window depth with an atomic on its float bits (positive floats order as
// their bits). Two passes, as GL has no 64-bit atomics:
//   SPLAT_PASS 0: depth (atomicMax, reversed Z; atomicMin, DEPTH_FORWARD);
//                 spheres whose square is wider than u_max_side pixels, or
//                 that need the whole viewport, go to the raster path's
//                 indirect draw instead (u_big);
//   SPLAT_PASS 1: the sphere whose hit equals the stored depth writes its
//                 index + 1 (atomicMax: ties resolve the same every frame).
// passes/spheres_resolve.frag then shades each covered pixel once and
// writes the exact depth into the shared frame, depth-tested with meshes.
#include <common/camera.glsl>
#include <common/uniforms.glsl>
#include <primitives/sphere.glsl>

layout(local_size_x = 64) in;

// centre - anchor, radius: the window of the set from sphere u_sphere_base on
// (a set beyond one storage buffer's limit is drawn window by window).
layout(std430, binding = 0) readonly buffer Spheres { vec4 spheres[]; };
#if SPLAT_PASS == 0
layout(std430, binding = 1) buffer Depth { uint depth_bits[]; };
#else
layout(std430, binding = 1) readonly buffer Depth { uint depth_bits[]; };
#endif
layout(std430, binding = 2) buffer Index { uint sphere_index[]; };
// One bit per sphere: whether it was the nearest at some pixel when its depth
// went in (pass 0). Depths only grow nearer, so a sphere that never was can
// be the final one nowhere, and pass 1 skips it.
layout(std430, binding = 4) buffer Won { uint won[]; };
layout(std430, binding = 3) buffer Big {                                  // DrawArraysIndirectCommand + list
    uint big_count;             // 4 vertices per quad
    uint big_instances;
    uint big_first;
    uint big_base_instance;
    uint big[];
};

// Work groups run the spheres cell by cell, nearest cell first (the set is
// stored sorted by cell; the order of its groups comes each frame).
layout(std430, binding = 5) readonly buffer Groups { uvec2 groups[]; };    // first sphere, count (<= 64)
// The farthest depth in each 8 x 8 tile after the phases before this one
// (passes/spheres_tiles.comp): a sphere whose nearest point lies beyond it
// in every tile it touches is hidden, and its rays are not cast.
layout(std430, binding = 6) readonly buffer Tiles { uint tile_far[]; };

uniform mat4 u_view_from_object;
uniform uint u_group_offset;
uniform uint u_sphere_base;
uniform uint u_big_capacity;
uniform float u_max_side;
uniform bool u_cull;
uniform int u_tiles_x;

#ifdef DEPTH_FORWARD
#define NEARER(a, b) ((a) < (b))
#define KEEP_NEAREST atomicMin
#else
#define NEARER(a, b) ((a) > (b))
#define KEEP_NEAREST atomicMax
#endif

void main() {
    uvec2 group = groups[gl_WorkGroupID.x + u_group_offset];
    if (gl_LocalInvocationID.x >= group.y) return;
    uint i = group.x + gl_LocalInvocationID.x;
    Camera cam = scene_camera();
    vec4 packed_sphere = spheres[i - u_sphere_base];
    Sphere s = Sphere((u_view_from_object * vec4(packed_sphere.xyz, 1.0)).xyz, packed_sphere.w);
    vec2 lo = vec2(1e30), hi = vec2(-1e30);
    bool whole_view = false;
    for (int k = 0; k < 4; ++k) {
        int bound;
        vec4 clip = sphere_bound_corner(s, cam, u_clip_from_view, k, bound);
        if (bound == SPHERE_CULLED) return;             // before near or beyond far
        whole_view = whole_view || bound == SPHERE_VIEWPORT;
        vec2 px = (0.5 * clip.xy / clip.w + 0.5) * cam.resolution;
        lo = min(lo, px);
        hi = max(hi, px);
    }
    // pixel centres x + 0.5 inside [lo, hi], within the viewport
    ivec2 first = max(ivec2(ceil(lo - 0.5)), ivec2(0));
    ivec2 last = min(ivec2(floor(hi - 0.5)), ivec2(cam.resolution) - 1);
    if (any(lessThan(last, first))) return;
#if SPLAT_PASS == 0
    if (whole_view || float(max(last.x - first.x, last.y - first.y) + 1) > u_max_side) {
        uint slot = atomicAdd(big_instances, 1u);
        if (slot < u_big_capacity) big[slot] = i;
        return;
    }
#else
    if (whole_view || float(max(last.x - first.x, last.y - first.y) + 1) > u_max_side) return;
#endif
#if SPLAT_PASS == 1
    if ((won[i >> 5] & (1u << (i & 31u))) == 0u) return;
#else
    bool nearest = false;
#endif
#if SPLAT_PASS == 0
    if (u_cull) {
        uint front_bits = floatBitsToUint(window_depth(cam, max(-s.center.z - s.radius, cam.near)));
        bool hidden = true;
        for (int ty = first.y >> 3; ty <= last.y >> 3 && hidden; ++ty) {
            for (int tx = first.x >> 3; tx <= last.x >> 3; ++tx) {
                if (!NEARER(tile_far[ty * u_tiles_x + tx], front_bits)) {
                    hidden = false;
                    break;
                }
            }
        }
        if (hidden) return;
    }
#endif
    int width = int(cam.resolution.x);
#ifndef ORTHOGRAPHIC
    // Per sphere, what every pixel's cast shares (see splat_view_depth).
    float c_len = length(s.center);
    float c_power = (c_len - s.radius) * (c_len + s.radius);
    float r2 = s.radius * s.radius;
    vec2 scale = 2.0 * cam.half_extent / cam.resolution;
#endif
    for (int y = first.y; y <= last.y; ++y) {
        for (int x = first.x; x <= last.x; ++x) {
#ifdef ORTHOGRAPHIC
            Ray ray = camera_ray(cam, vec2(x, y) + 0.5);
            Hit hit;
            if (!intersect_sphere(ray, s, depth_range_t(cam, ray), hit)) continue;
            float d = -(ray.origin.z + hit.t * ray.dir.z);
#else
            // The ray D = (ndc * half_extent, -1), not normalised: its t is the
            // view depth itself. Roots of |t D - c|^2 = r^2 in the stable forms:
            // the discriminant from the cross product (the closest approach),
            // the near root c_power / q, the far one q / |D|^2.
            vec3 dir = vec3((vec2(x, y) + 0.5) * scale - cam.half_extent, -1.0);
            float a = dot(dir, dir);
            float b = dot(dir, s.center);
            vec3 cr = cross(dir, s.center);
            float disc = a * r2 - dot(cr, cr);
            if (disc < 0.0) continue;
            float q = b + sqrt(disc);
            float d = c_power / q;
            if (d < cam.near) d = q / a;
            if (d < cam.near || d > cam.far) continue;
#endif
            uint bits = floatBitsToUint(window_depth(cam, d));
            uint p = uint(y * width + x);
#if SPLAT_PASS == 0
            uint before = KEEP_NEAREST(depth_bits[p], bits);
            nearest = nearest || NEARER(bits, before);
#else
            if (bits == depth_bits[p]) atomicMax(sphere_index[p], i + 1u);
#endif
        }
    }
#if SPLAT_PASS == 0
    if (nearest) atomicOr(won[i >> 5], 1u << (i & 31u));
#endif
}
