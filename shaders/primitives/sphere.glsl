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
bool intersect_sphere_all(RRay r, Sphere s, out real t0, out real t1) {
    real3 f = r.origin - s.center;
    real b = dot(f, r.dir);
    real3 v = f - b * r.dir;
    real vlen = length(v);
    real disc = (s.radius - vlen) * (s.radius + vlen);
    if (disc < 0.0) {
        t0 = t1 = 0.0;
        return false;
    }
    real flen = length(f);
    real c = (flen - s.radius) * (flen + s.radius);
    real q = -(b + (b >= 0.0 ? sqrt(disc) : -sqrt(disc)));
    real ta = q == 0.0 ? 0.0 : c / q;
    t0 = min(ta, q);
    t1 = max(ta, q);
    return true;
}

// Both crossings along the whole line with outward normals (refraction's
// exit).
Hits hits_sphere(RRay r, Sphere s) {
    Hits hs = no_hits();
    real t0, t1;
    if (intersect_sphere_all(r, s, t0, t1)) {
        hits_add(hs, t0, normalize(r.origin + t0 * r.dir - s.center));
        hits_add(hs, t1, normalize(r.origin + t1 * r.dir - s.center));
    }
    return hs;
}

// spans_sphere over hits_sphere (generated from CSG_LEAF):
#include <generated/casts/sphere.glsl>

// The nearest hit with t in [t_range.x, t_range.y].
bool intersect_sphere(RRay r, Sphere s, real2 t_range, out RHit h) {
    real t0, t1;
    h.t = 0.0;
    h.normal = real3(0.0);
    if (!intersect_sphere_all(r, s, t0, t1)) return false;
    real t = t0 >= t_range.x ? t0 : t1;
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
real4 sphere_bound_corner(Sphere s, Camera cam, mat4 clip_from_view, int corner, out int bound) {
    real2 xy = real2(real(corner & 1), real(corner >> 1)) * 2.0 - 1.0;
#ifdef CONSERVATIVE_DEPTH
    real4 full_screen = real4(xy, 1.0, 1.0);
#else
    real4 full_screen = real4(xy, 0.0, 1.0);
#endif
    real4 culled = real4(2.0, 2.0, 2.0, 1.0);
    real depth = -s.center.z;
    bound = SPHERE_CULLED;
    if (depth + s.radius < cam.near || depth - s.radius > cam.far) return culled;
    bound = SPHERE_SQUARE;
#ifdef ORTHOGRAPHIC
    // Parallel rays: the outline is the circle of radius r around the centre.
    real grow = s.radius + SPHERE_BOUND_MARGIN * half_pixel_at(cam, 0.0);
    real4 clip = clip_from_view * real4(s.center.xy + xy * grow, s.center.z, 1.0);
    clip.z = 0.5 * clip.w;      // any depth inside the clip volume: the fragment writes its own
#ifdef PRECISE
    // A square far wider than the viewport (a view narrowed 1e5 times and more): rasterised from
    // float corners a million viewports away, llvmpipe left three quarters of a covered frame
    // empty. The axis-aligned square clamped, in double, to just beyond the viewport covers the
    // same pixels (one wholly outside it becomes an edge outside it).
    real2 beyond = real2(2.0 * clip.w);
    clip = real4(clamp(clip.xy, -beyond, beyond), clip.z, clip.w);
#endif
    return clip;
#else
    real dist = length(s.center);
    bound = SPHERE_VIEWPORT;
    if (dist <= s.radius * 1.0001) return full_screen;
    real3 axis = s.center / dist;
    real k = (s.radius / dist) * (s.radius / dist);
    real3 c2 = (1.0 - k) * s.center;
    real r2 = s.radius * sqrt(1.0 - k) + SPHERE_BOUND_MARGIN * half_pixel_at(cam, float(length(c2)));
    real3 e1 = cross(axis, real3(0.0, 0.0, 1.0));
    e1 = dot(e1, e1) > 1e-12 ? normalize(e1) : real3(1.0, 0.0, 0.0);
    real3 e2 = cross(axis, e1);
    real3 p = c2 + r2 * (xy.x * e1 + xy.y * e2);
    // All four corners must lie beyond near, or the clipped square could miss
    // pixels whose ray reaches the sphere's far side: test the nearest corner.
    real nearest = -c2.z - r2 * (abs(e1.z) + abs(e2.z));
#ifdef CONSERVATIVE_DEPTH
    real onto_front = dist / (dist + s.radius);
    p *= onto_front;
    nearest *= onto_front;
#endif
    if (nearest < cam.near) return full_screen;
#ifdef PRECISE
    // A square far wider than the viewport (a view narrowed 1e5 times and more): its corners'
    // clipping in float would move its edges by pixels; the viewport holds every covered pixel.
    real4 centre_clip = clip_from_view * real4(c2, 1.0);
    if (r2 > 2.0 * abs(centre_clip.w) / max(abs(clip_from_view[0][0]), abs(clip_from_view[1][1]))
            || any(greaterThan(abs(centre_clip.xy), real2(4.0 * abs(centre_clip.w))))) return full_screen;
#endif
    bound = SPHERE_SQUARE;
    return clip_from_view * real4(p, 1.0);
#endif
}

real4 sphere_bound_vertex(Sphere s, Camera cam, mat4 clip_from_view, int corner) {
    int bound;
    return sphere_bound_corner(s, cam, clip_from_view, corner, bound);
}
