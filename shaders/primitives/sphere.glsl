// Sphere: ray casting in the stable forms and the bounding area of the
// paper's Algorithm 3 (the projected tangent circle), float64 twin in
// gpuobjects/primitives/sphere.py.
#include <common/camera.glsl>
#include <common/hit.glsl>
#include <common/primitive.glsl>

#include <layout/sphere.glsl>

// Both roots of |o + t d - c| = r, t0 <= t1. False on a miss.
// Discriminant from the closest-approach vector (Ray Tracing Gems ch. 7),
// roots from the stable quadratic (half-b form, |d| = 1).
bool intersect_sphere_all(Ray r, Sphere s, out float t0, out float t1) {
    vec3 f = r.origin - s.center;
    float b = dot(f, r.dir);
    vec3 v = f - b * r.dir;
    float vlen = length(v);
    float disc = (s.radius - vlen) * (s.radius + vlen);
    if (disc < 0.0) {
        t0 = t1 = 0.0;
        return false;
    }
    float flen = length(f);
    float c = (flen - s.radius) * (flen + s.radius);
    float q = -(b + (b >= 0.0 ? sqrt(disc) : -sqrt(disc)));
    float ta = q == 0.0 ? 0.0 : c / q;
    t0 = min(ta, q);
    t1 = max(ta, q);
    return true;
}

// Both crossings along the whole line with outward normals (refraction's
// exit).
Hits hits_sphere(Ray r, Sphere s) {
    Hits hs = no_hits();
    float t0, t1;
    if (intersect_sphere_all(r, s, t0, t1)) {
        hits_add(hs, t0, normalize(r.origin + t0 * r.dir - s.center));
        hits_add(hs, t1, normalize(r.origin + t1 * r.dir - s.center));
    }
    return hs;
}

// The nearest hit with t in [t_range.x, t_range.y].
bool intersect_sphere(Ray r, Sphere s, vec2 t_range, out Hit h) {
    float t0, t1;
    h.t = 0.0;
    h.normal = vec3(0.0);
    if (!intersect_sphere_all(r, s, t0, t1)) return false;
    float t = t0 >= t_range.x ? t0 : t1;
    if (t < t_range.x || t > t_range.y) return false;
    h.t = t;
    h.normal = normalize(r.origin + t * r.dir - s.center);
    return true;
}

// Corner `corner` (0..3, triangle-strip order) of the sphere's bounding area,
// in clip space. Outside the near plane: the square circumscribing the
// tangent circle (centre C2 = (1 - r^2/|c|^2) c, radius r2 = r sqrt(1 - r^2/|c|^2)),
// in the plane facing the eye, widened by half a pixel so that rasterisation
// never loses a covered pixel centre. Camera inside the sphere, or square
// crossing the near plane: the whole viewport. Wholly before near or beyond
// far: culled (a degenerate quad outside the clip volume). `bound` says
// which: SPHERE_SQUARE, SPHERE_VIEWPORT or SPHERE_CULLED.
//
// CONSERVATIVE_DEPTH (perspective): the square is scaled about the eye onto
// the plane through the sphere's nearest point (its projection is the same),
// and the viewport is drawn at the near plane, so every hit lies behind the
// rasterised quad and a fragment shader declaring depth_less keeps the
// GPU's early depth rejection (reversed Z: the written depth is never nearer).
// SPHERE_BOUND_MARGIN: the widening in half pixels (1 unless a pass defines it
// before including this file: the splat path, which casts pixel centres
// itself and needs no margin for rasterisation, only one for rounding).
#ifndef SPHERE_BOUND_MARGIN
#define SPHERE_BOUND_MARGIN 1.0
#endif
#define SPHERE_SQUARE 0
#define SPHERE_VIEWPORT 1
#define SPHERE_CULLED 2
vec4 sphere_bound_corner(Sphere s, Camera cam, mat4 clip_from_view, int corner, out int bound) {
    vec2 xy = vec2(float(corner & 1), float(corner >> 1)) * 2.0 - 1.0;
#ifdef CONSERVATIVE_DEPTH
    vec4 full_screen = vec4(xy, 1.0, 1.0);
#else
    vec4 full_screen = vec4(xy, 0.0, 1.0);
#endif
    vec4 culled = vec4(2.0, 2.0, 2.0, 1.0);
    float depth = -s.center.z;
    bound = SPHERE_CULLED;
    if (depth + s.radius < cam.near || depth - s.radius > cam.far) return culled;
    bound = SPHERE_SQUARE;
#ifdef ORTHOGRAPHIC
    // Parallel rays: the outline is the circle of radius r around the centre.
    float grow = s.radius + SPHERE_BOUND_MARGIN * half_pixel_at(cam, 0.0);
    vec4 clip = clip_from_view * vec4(s.center.xy + xy * grow, s.center.z, 1.0);
    clip.z = 0.5 * clip.w;      // any depth inside the clip volume: the fragment writes its own
    return clip;
#else
    float dist = length(s.center);
    bound = SPHERE_VIEWPORT;
    if (dist <= s.radius * 1.0001) return full_screen;
    vec3 axis = s.center / dist;
    float k = (s.radius / dist) * (s.radius / dist);
    vec3 c2 = (1.0 - k) * s.center;
    float r2 = s.radius * sqrt(1.0 - k) + SPHERE_BOUND_MARGIN * half_pixel_at(cam, length(c2));
    vec3 e1 = cross(axis, vec3(0.0, 0.0, 1.0));
    e1 = dot(e1, e1) > 1e-12 ? normalize(e1) : vec3(1.0, 0.0, 0.0);
    vec3 e2 = cross(axis, e1);
    vec3 p = c2 + r2 * (xy.x * e1 + xy.y * e2);
    // All four corners must lie beyond near, or the clipped square could miss
    // pixels whose ray reaches the sphere's far side: test the nearest corner.
    float nearest = -c2.z - r2 * (abs(e1.z) + abs(e2.z));
#ifdef CONSERVATIVE_DEPTH
    float onto_front = dist / (dist + s.radius);
    p *= onto_front;
    nearest *= onto_front;
#endif
    if (nearest < cam.near) return full_screen;
    bound = SPHERE_SQUARE;
    return clip_from_view * vec4(p, 1.0);
#endif
}

vec4 sphere_bound_vertex(Sphere s, Camera cam, mat4 clip_from_view, int corner) {
    int bound;
    return sphere_bound_corner(s, cam, clip_from_view, corner, bound);
}
