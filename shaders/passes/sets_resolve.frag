// Shade what the instanced sets' splat path (passes/sets_splat.comp) left per
// pixel: the nearest member's index + 1 and exact window depth; the kind's chunk
// leads (common/set_splat.glsl). One full-screen triangle (passes/background.vert)
// with the depth test on, so meshes and other GPU Objects occlude it and it them.
// The hit is cast again for its normal and colour; the depth written is the
// splat's own, bit for bit. Each pixel's words are left cleared behind it.
#include <common/camera.glsl>
#include <common/uniforms.glsl>
#include <lighting/shade_hit.glsl>
#ifdef SET_COLORS
#include <lighting/set_material.glsl>
#endif

layout(std430, binding = 1) buffer Depth { uint depth_bits[]; };
layout(std430, binding = 2) buffer Index { uint member_index[]; };

uniform mat4 u_view_from_object;
uniform uint u_depth_clear;         // the bits of the camera's depth clear value

void main() {
    Camera cam = scene_camera();
    ivec2 px = ivec2(gl_FragCoord.xy);
    uint p = uint(px.y * int(cam.resolution.x) + px.x);
    uint id = member_index[p];
    if (id == 0u) discard;
    SetMember m = set_member(u_view_from_object, id - 1u);
    float z = uintBitsToFloat(depth_bits[p]);
    // cleared for the next draw (a pixel some member hit always has its index)
    member_index[p] = 0u;
    depth_bits[p] = u_depth_clear;
    Ray ray;
    Hit hit;
    if (!set_member_hit(cam, m, fragment_position(), ray, hit)) {
        // (the same cast found it in compute; a compiler's rounding apart can lose a
        // grazing hit here) the point of the stored depth, facing the ray
        ray = camera_ray(cam, fragment_position());
        hit.t = view_depth_of(cam, z) / -ray.dir.z;
        hit.normal = -ray.dir;
    }
#ifdef SET_COLORS
    shade_material_and_write(cam, ray, hit, set_material(set_member_albedo(m, id - 1u, ray, hit)), vec3(0.0));
#else
    shade_and_write(cam, ray, hit, vec3(0.0));
#endif
    gl_FragDepth = z;
}
