// A cylinder set's member for the instanced sets' splat path (common/set_splat.glsl
// says what a kind gives; twin CylinderSet in gpuobjects/primitives/cylinders.py).
// Its cast is the quads path's (passes/cylinders.frag); its box the capsule's
// around it, the box of its two end spheres of the cylinder's radius.
#include <common/set_splat.glsl>
#include <primitives/cylinder.glsl>

uniform bool u_capped;

struct SetMember {
    Cylinder c;
};

// Rows: midpoint - anchor, radius; half axis (midpoint to end), 0 (passes/cylinders.vert).
SetMember set_member(mat4 view_from_object, uint i) {
    vec4 mid_radius = set_rows[2u * i];
    vec3 mid = (view_from_object * vec4(mid_radius.xyz, 1.0)).xyz;
    vec3 half_axis = mat3(view_from_object) * set_rows[2u * i + 1u].xyz;
    float half_length = length(half_axis);
    return SetMember(Cylinder(mid, half_length, half_axis / half_length, u_capped, mid_radius.w));
}

int set_member_box(Camera cam, SetMember m, out vec2 lo, out vec2 hi) {
    Cylinder c = m.c;
    vec3 a = c.mid - c.half_length * c.axis;
    vec3 b = c.mid + c.half_length * c.axis;
    float r = c.radius;
    float nearest = min(-a.z, -b.z) - r, farthest = max(-a.z, -b.z) + r;
    lo = vec2(0.0);
    hi = cam.resolution;
    if (farthest < cam.near || nearest > cam.far) return SPHERE_CULLED;
#ifdef ORTHOGRAPHIC
    lo = set_to_pixels(cam, min(a.xy, b.xy) - r) - SET_BOX_MARGIN;
    hi = set_to_pixels(cam, max(a.xy, b.xy) + r) + SET_BOX_MARGIN;
#else
    if (nearest < cam.near) return SPHERE_VIEWPORT;
    // each end sphere's outline box (splat_box, Mara and McGuire 2013), far left open:
    // the capsule's outline is the hull of theirs
    Camera open = cam;
    open.far = 3.0e38;
    vec2 lo_b, hi_b;
    splat_box(open, Sphere(a, r), u_clip_from_view, lo, hi);
    splat_box(open, Sphere(b, r), u_clip_from_view, lo_b, hi_b);
    lo = min(lo, lo_b) - SET_BOX_MARGIN;
    hi = max(hi, hi_b) + SET_BOX_MARGIN;
#endif
    return SPHERE_SQUARE;
}

bool set_member_hit(Camera cam, SetMember m, vec2 pos, out Ray ray, out Hit hit) {
    ray = camera_ray(cam, pos);
    return intersect_cylinder(ray, m.c, depth_range_t(cam, ray), hit);
}

#ifdef SET_COLORS
vec3 set_member_albedo(SetMember m, uint i, Ray ray, Hit hit) {
#ifdef SET_COLOR_HALVES
    // the end's half from the middle on, as passes/cylinders.frag
    bool end_half = dot(ray.origin + hit.t * ray.dir - m.c.mid, m.c.axis) >= 0.0;
    return set_color(set_colors[2u * i + (end_half ? 1u : 0u)]);
#else
    return set_color(set_colors[i]);
#endif
}
#endif
