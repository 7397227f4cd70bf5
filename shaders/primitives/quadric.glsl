// General quadric solid [x 1] Q [x 1]^T <= 0; twin Quadric in
// gpuobjects/primitives/quadric.py. Two kinds:
//  ellipsoid (no bounds): centre + M u, |u| <= 1; rays cast in the unit
//    sphere's frame with the sphere's stable forms; bound: the octagon around
//    the silhouette ellipse (the tangent circle of the paper's Algorithm 3
//    carried through M);
//  clipped to a box: f(anchor + y) = y.A y + 2 q.y + k solved after moving
//    the origin to the ray's closest approach to the anchor; bound: the
//    box's back faces.
#include <common/primitive.glsl>
#include <common/bounds.glsl>
#include <primitives/sphere.glsl>

#include <layout/quadric.glsl>

// The clipped quadric's quadratic part A (symmetric) from its diagonal and off-diagonal slots.
realmat3 quadric_a(Quadric s) {
    return realmat3(s.a_diag.x, s.a_off.x, s.a_off.y,
                s.a_off.x, s.a_diag.y, s.a_off.z,
                s.a_off.y, s.a_off.z, s.a_diag.z);
}

// M^-1 x for orthogonal columns m[i]: rows m[i] / |m[i]|^2.
real3 ellipsoid_local(Quadric s, real3 x) {
    return real3(dot(s.m[0], x) / dot(s.m[0], s.m[0]), dot(s.m[1], x) / dot(s.m[1], s.m[1]),
                dot(s.m[2], x) / dot(s.m[2], s.m[2]));
}

// M^-T u: the gradient direction at the point with unit-frame position u.
real3 ellipsoid_gradient(Quadric s, real3 u) {
    return u.x * s.m[0] / dot(s.m[0], s.m[0]) + u.y * s.m[1] / dot(s.m[1], s.m[1])
         + u.z * s.m[2] / dot(s.m[2], s.m[2]);
}

// An ellipsoid's crossings along r in its unit frame: the unit sphere's roots t0 <= t1 along
// unit_ray (r in that frame, its direction made unit), r's t = those / scale. False on a miss.
// hits_quadric adds their normals; blocks_ellipsoid (primitives/ellipsoids.glsl) asks no more.
bool ellipsoid_roots(RRay r, Quadric s, out RRay unit_ray, out real scale, out real t0, out real t1) {
    real3 ou = ellipsoid_local(s, r.origin - s.anchor);
    real3 du = ellipsoid_local(s, r.dir);
    scale = length(du);
    unit_ray = RRay(ou, du / scale);
    return intersect_sphere_all(unit_ray, Sphere(real3(0.0), 1.0), t0, t1);
}

Hits hits_quadric(RRay r, Quadric s) {
    Hits hs = no_hits();
    if (s.ellipsoid) {
        RRay unit_ray;
        real scale, t0, t1;
        if (ellipsoid_roots(r, s, unit_ray, scale, t0, t1)) {
            hits_add(hs, t0 / scale, normalize(ellipsoid_gradient(s, unit_ray.origin + t0 * unit_ray.dir)));
            hits_add(hs, t1 / scale, normalize(ellipsoid_gradient(s, unit_ray.origin + t1 * unit_ray.dir)));
        }
        return hs;
    }
    realmat3 a = quadric_a(s);
    real3 f = r.origin - s.anchor;
    real tc = -dot(f, r.dir);
    real3 fs = f + tc * r.dir;
    real3 ad = a * r.dir;
    real2 p0, p1;
    quadratic_region(dot(r.dir, ad), dot(r.dir, a * fs + s.q), dot(fs, a * fs) + 2.0 * dot(s.q, fs) + s.k,
                     p0, p1);
    real3 n[3];
    real3 w;
    for (int i = 0; i < 3; ++i) {
        w[i] = length(s.half_axis[i]);
        n[i] = s.half_axis[i] / w[i];
    }
    real2 clip;
    real3 c0, c1;
    if (!slabs3(fs, r.dir, n, -w, w, clip, c0, c1)) return hs;
    real2 pieces[2] = real2[2](p0, p1);
    for (int i = 0; i < 2; ++i) {
        real3 g0 = normalize(a * (fs + pieces[i].x * r.dir) + s.q);
        real3 g1 = normalize(a * (fs + pieces[i].y * r.dir) + s.q);
        add_clipped_piece(hs, pieces[i], g0, g1, clip, c0, c1, s.capped);
    }
    hits_shift(hs, tc);
    return hs;
}

// intersect_quadric and spans_quadric over hits_quadric (generated from CSG_LEAF):
#include <generated/casts/quadric.glsl>

#ifndef PRECISE
// Corner k (0..7) of the octagon around the ellipsoid's silhouette, view space;
// `outward` is the in-plane direction of the corner.
vec3 ellipsoid_octagon(Quadric s, vec3 center_u, float radius_u, vec3 e1, vec3 e2, int k, out vec3 outward) {
    float ang = (float(k) + 0.5) * PI / 4.0;
    vec3 dir_u = cos(ang) * e1 + sin(ang) * e2;
    vec3 u = center_u + (radius_u / cos(PI / 8.0)) * dir_u;
    outward = normalize(s.m[0] * dir_u.x + s.m[1] * dir_u.y + s.m[2] * dir_u.z);
    return s.anchor + s.m[0] * u.x + s.m[1] * u.y + s.m[2] * u.z;
}
#endif

#ifndef PRECISE
BoundVertex quadric_bound_vertex(Quadric s, Camera cam, mat4 clip_from_view, int vertex) {
    if (!s.ellipsoid) {
        if (vertex >= 36) return bound_culled();
        return back_face_vertex(s.anchor, s.half_axis, cam, clip_from_view, vertex);
    }
    int corner = fan_corner(vertex);
    if (vertex >= 18) return bound_culled();
#ifdef ORTHOGRAPHIC
    vec3 axis_u = normalize(ellipsoid_local(s, vec3(0.0, 0.0, -1.0)));
    vec3 center_u = vec3(0.0);
    float radius_u = 1.0;
#else
    vec3 e = ellipsoid_local(s, -s.anchor);         // the eye in the unit frame
    float e2len = dot(e, e);
    if (e2len <= 1.0001) return bound_full_screen_fan(corner);
    vec3 axis_u = e / sqrt(e2len);
    vec3 center_u = e / e2len;
    float radius_u = sqrt(1.0 - 1.0 / e2len);
#endif
    vec3 e1, e2;
    plane_basis(axis_u, e1, e2);
    float d_min = T_INF, d_max = -T_INF;
    vec3 outward;
    for (int k = 0; k < 8; ++k) {
        float d = -ellipsoid_octagon(s, center_u, radius_u, e1, e2, k, outward).z;
        d_min = min(d_min, d);
        d_max = max(d_max, d);
    }
    float depth = -s.anchor.z;
    float reach = length(s.m[0]) + length(s.m[1]) + length(s.m[2]);
    if (depth + reach < cam.near || depth - reach > cam.far) return bound_culled();
    if (d_min < cam.near) return bound_full_screen_fan(corner);
    vec3 p = ellipsoid_octagon(s, center_u, radius_u, e1, e2, corner, outward);
    p += outward * (1.5 * half_pixel_at(cam, length(p)));
    return bound_at(p, cam, clip_from_view);
}
#endif
