// The splat path's depth of a sphere at one pixel centre (pixel px, its
// centre px + 0.5), shared by the compute passes (passes/spheres_splat.comp)
// and the resolve (passes/spheres_resolve.frag), which recomputes it to check
// the index the depth pass left: the same expressions in both stages, so the
// same bits.
#include <common/camera.glsl>
#include <primitives/sphere.glsl>

// Per sphere, what every pixel's cast shares.
struct SplatSphere {
    Sphere s;           // view space
    float c_power;      // |c|^2 - r^2, in the stable form
    float r2;
};

SplatSphere splat_sphere(Sphere s) {
    float c_len = length(s.center);
    return SplatSphere(s, (c_len - s.radius) * (c_len + s.radius), s.radius * s.radius);
}

// The view depth d of the visible hit, in [near, far]; false where there is none.
bool splat_view_depth(Camera cam, SplatSphere ss, ivec2 px, out float d) {
    d = 0.0;
#ifdef ORTHOGRAPHIC
    Ray ray = camera_ray(cam, vec2(px) + 0.5);
    Hit hit;
    if (!intersect_sphere(ray, ss.s, depth_range_t(cam, ray), hit)) return false;
    d = -(ray.origin.z + hit.t * ray.dir.z);
    return true;
#else
    // The ray D = (ndc * half_extent, -1), not normalised: its t is the view
    // depth itself. Roots of |t D - c|^2 = r^2 in the stable forms: the
    // discriminant from the cross product (the closest approach), the near
    // root c_power / q, the far one q / |D|^2.
    vec2 scale = 2.0 * cam.half_extent / cam.resolution;
    vec3 dir = vec3((vec2(px) + 0.5) * scale - cam.half_extent, -1.0);
    float a = dot(dir, dir);
    float b = dot(dir, ss.s.center);
    vec3 cr = cross(dir, ss.s.center);
    float disc = a * ss.r2 - dot(cr, cr);
    if (disc < 0.0) return false;
    float q = b + sqrt(disc);
    d = ss.c_power / q;
    if (d < cam.near) d = q / a;
    return d >= cam.near && d <= cam.far;
#endif
}
