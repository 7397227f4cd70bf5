// What the instanced sets' compute splat path (gpuobjects/gl/set_splat.py) shares
// between its depth and index passes (passes/sets_splat.comp) and its resolve
// (passes/sets_resolve.frag), whatever the kind. The kind's own chunk
// (primitives/cylinders_splat.glsl, primitives/ellipsoids_splat.glsl) includes
// this, then gives, for the passes to call:
//   SetMember                 the member in view space;
//   SetMember set_member(mat4 view_from_object, uint i)
//                             member i from its rows (set_rows, below);
//   int set_member_box(Camera cam, SetMember m, out vec2 lo, out vec2 hi)
//                             its box of pixels (centres x + 0.5 in [lo, hi]):
//                             SPHERE_SQUARE, SPHERE_VIEWPORT (not wholly
//                             beyond near: the instanced quads draw it) or
//                             SPHERE_CULLED (wholly before near or beyond far);
//   bool set_member_hit(Camera cam, SetMember m, vec2 pos, out Ray ray, out Hit hit)
//                             the ray through window position pos and its
//                             first hit in [near, far], the quads path's cast;
//   vec3 set_member_albedo(SetMember m, uint i, Ray ray, Hit hit)
//                             (SET_COLORS) the member's colour at the hit.
#include <common/camera.glsl>
#include <common/uniforms.glsl>
#include <common/hit.glsl>
#include <primitives/sphere.glsl>
#include <primitives/sphere_splat.glsl>
// splat_pixels and NEARER, the sphere sets' own:
#include <primitives/sphere_cull.glsl>

// The set's rows (the kind's pack(): its ROWS vec4 a member), in upload order.
layout(std430, binding = 0) readonly buffer SetRows { vec4 set_rows[]; };

#ifdef SET_COLORS
#include <common/set_color.glsl>
// One word a member (SET_COLOR_HALVES: two, the start's half first), as the quads' attribute.
layout(std430, binding = 16) readonly buffer SetColors { uint set_colors[]; };
#endif

// View-space slopes (perspective) or lengths (orthographic) to pixels, per axis.
vec2 set_to_pixels(Camera cam, vec2 v) {
    return (0.5 * v / cam.half_extent + 0.5) * cam.resolution;
}

// The margin every box is widened by, in pixels: float32 rounding of the
// bounds is 1e-6 of them.
#define SET_BOX_MARGIN (1.0 / 32.0)
