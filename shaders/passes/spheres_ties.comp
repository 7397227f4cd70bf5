// The splat path's ties (passes/spheres_splat.comp, SPLAT_PASS 0 lists them):
// one invocation per sphere that met a stored depth equal to its own, over
// the rectangle of those pixels. Wherever its depth is still the pixel's,
// the larger index wins (atomicMax), so a tie resolves the same every frame,
// whichever sphere came first. A tie at a depth that a nearer sphere later
// replaced fails the test and changes nothing. Run per window; an entry
// whose sphere another window holds waits for that window's run, and a
// pixel whose present sphere another window holds is marked for the repair.
#include <common/camera.glsl>
#include <common/uniforms.glsl>
#include <primitives/sphere.glsl>
#include <primitives/sphere_splat.glsl>


layout(local_size_x = 64) in;

layout(std430, binding = 0) readonly buffer Spheres { vec4 spheres[]; };   // from u_sphere_base on
layout(std430, binding = 1) readonly buffer Depth { uint depth_bits[]; };
layout(std430, binding = 2) buffer Index { uint sphere_index[]; };
layout(std430, binding = 10) readonly buffer Ties {
    uint tie_groups;
    uint tie_groups_y;
    uint tie_groups_z;
    uint tie_count;
    uvec4 ties[];               // sphere, first pixel (x | y << 16), last pixel
};

uniform mat4 u_view_from_object;
uniform uint u_sphere_base;
uniform uint u_sphere_owned;
uniform uint u_tie_capacity;

// Whether the sphere's depth at the pixel is the stored one, bit for bit.
bool splat_at(Camera cam, SplatSphere ss, ivec2 px, uint stored) {
    float d;
    return splat_view_depth(cam, ss, px, d) && splat_depth_bits(cam, d) == stored;
}

void main() {
    uint k = gl_GlobalInvocationID.x;
    if (k >= min(tie_count, u_tie_capacity)) return;
    uvec4 entry = ties[k];
    uint i = entry.x;
    if (i < u_sphere_base || i - u_sphere_base >= u_sphere_owned) return;
    Camera cam = scene_camera();
    vec4 packed_sphere = spheres[i - u_sphere_base];
    SplatSphere ss = splat_sphere(splat_view_sphere(u_view_from_object, packed_sphere));
    int width = int(cam.resolution.x);
    ivec2 first = ivec2(entry.y & 0xffffu, entry.y >> 16);
    ivec2 last = ivec2(entry.z & 0xffffu, entry.z >> 16);
    for (int y = first.y; y <= last.y; ++y) {
        for (int x = first.x; x <= last.x; ++x) {
            uint p = uint(y * width + x);
            if (!splat_at(cam, ss, ivec2(x, y), depth_bits[p])) continue;
            // Raise the index only over one of the tie's own: a wrong index (a lost
            // race) raised to a tied sphere's would pass the resolve's check.
            uint current = sphere_index[p] - 1u;
            if (current - u_sphere_base >= u_sphere_owned) {
                atomicOr(sphere_index[p], INDEX_MARK);      // in another window (or marked): the repair's
                continue;
            }
            vec4 other = spheres[current - u_sphere_base];
            if (splat_at(cam, splat_sphere(splat_view_sphere(u_view_from_object, other)), ivec2(x, y), depth_bits[p])) atomicMax(sphere_index[p], i + 1u);
        }
    }
}
