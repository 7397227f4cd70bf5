// An ellipsoid set's member for the instanced sets' splat path (common/set_splat.glsl
// says what a kind gives; twin EllipsoidSet in gpuobjects/primitives/ellipsoids.py).
// Its cast is the quads path's (passes/ellipsoids.frag); its box the exact
// bounding box of its outline.
#include <common/set_splat.glsl>
#include <primitives/ellipsoids.glsl>

struct SetMember {
    Quadric e;
};

// Rows: the columns of M, the centre - anchor in their w (passes/ellipsoids.vert).
SetMember set_member(mat4 view_from_object, uint i) {
    vec4 m0 = set_rows[3u * i], m1 = set_rows[3u * i + 1u], m2 = set_rows[3u * i + 2u];
    mat3 rot = mat3(view_from_object);
    vec3 center = (view_from_object * vec4(m0.w, m1.w, m2.w, 1.0)).xyz;
    return SetMember(ellipsoid_quadric(center, rot * m0.xyz, rot * m1.xyz, rot * m2.xyz));
}

// The outline's box. With r_k = M^T e_k (row k of M), the ellipsoid c + M u reaches
// c_k +- |r_k| along view axis k. Perspective: a plane x_k + s z = 0 through the eye
// touches it where (c_k + s c_z)^2 = |r_k + s r_z|^2, a quadratic in the slope s =
// x_k / -z whose two roots are the outline's extreme slopes (the dual quadric's
// bounding box); its leading coefficient c_z^2 - |r_z|^2 > 0 for an ellipsoid wholly
// beyond the eye.
int set_member_box(Camera cam, SetMember m, out vec2 lo, out vec2 hi) {
    vec3 c = m.e.anchor;
    mat3 rows = transpose(mat3(m.e.m[0], m.e.m[1], m.e.m[2]));     // rows[k]: row k of M
    vec3 reach = vec3(length(rows[0]), length(rows[1]), length(rows[2]));
    lo = vec2(0.0);
    hi = cam.resolution;
    if (-c.z + reach.z < cam.near || -c.z - reach.z > cam.far) return SPHERE_CULLED;
#ifdef ORTHOGRAPHIC
    lo = set_to_pixels(cam, c.xy - reach.xy) - SET_BOX_MARGIN;
    hi = set_to_pixels(cam, c.xy + reach.xy) + SET_BOX_MARGIN;
#else
    if (-c.z - reach.z < cam.near) return SPHERE_VIEWPORT;
    float a = (c.z - reach.z) * (c.z + reach.z);
    vec2 b = c.xy * c.z - vec2(dot(rows[0], rows[2]), dot(rows[1], rows[2]));
    vec2 k = (c.xy - reach.xy) * (c.xy + reach.xy);
    vec2 root = sqrt(max(b * b - a * k, 0.0));
    // s = (-b +- root) / a; a > 0
    lo = set_to_pixels(cam, (-b - root) / a) - SET_BOX_MARGIN;
    hi = set_to_pixels(cam, (-b + root) / a) + SET_BOX_MARGIN;
#endif
    return SPHERE_SQUARE;
}

bool set_member_hit(Camera cam, SetMember m, vec2 pos, out Ray ray, out Hit hit) {
    ray = camera_ray(cam, pos);
    // cast from the ray's point nearest the centre, as passes/ellipsoids.frag
    float shift;
    Ray local = ray_near(ray, m.e.anchor, shift);
    if (!intersect_quadric(local, m.e, depth_range_t(cam, ray) - shift, hit)) return false;
    hit.t += shift;
    return true;
}

#ifdef SET_COLORS
vec3 set_member_albedo(SetMember m, uint i, Ray ray, Hit hit) {
    return set_color(set_colors[i]);
}
#endif
