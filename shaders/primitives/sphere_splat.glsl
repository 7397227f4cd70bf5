// The splat path's depth of a sphere at one pixel centre (pixel px, its
// centre px + 0.5), shared by the compute passes (passes/spheres_splat.comp)
// and the resolve (passes/spheres_resolve.frag), which recomputes it to check
// the index the depth pass left: the same expressions in both stages, `precise`
// (below), so the same bits.
#include <common/camera.glsl>
#include <primitives/sphere.glsl>

// Where in its pixel the splat path casts: the centre, or under SAMPLE_PASS
// the sample the frame's draw covers (common/camera.glsl).
#ifdef SAMPLE_PASS
#define SPLAT_SAMPLE u_sample_position
#else
#define SPLAT_SAMPLE 0.5
#endif

// The top bit of a pixel's index word (index + 1, 0 for none): the pixel goes
// to the repair pass (passes/spheres_splat.comp, SPLAT_PASS 1).
#define INDEX_MARK 0x80000000u

// The box of pixels the splat path casts for a sphere: `lo`, `hi` in pixels
// (centres at x + 0.5). Perspective: the bounding box of the projected
// outline itself, per screen axis from the two tangent lines through the eye
// in that axis's plane (Mara and McGuire, "2D Polyhedral Bounds of a
// Clipped, Perspective-Projected 3D Sphere", JCGT 2013), widened by 1/64
// pixel for rounding; a sphere not wholly beyond near needs the whole
// viewport (SPHERE_VIEWPORT, the raster path draws it). Orthographic: the
// square around the circle. SPHERE_CULLED: wholly before near or beyond far.
int splat_box(Camera cam, Sphere s, mat4 clip_from_view, out vec2 lo, out vec2 hi) {
    lo = vec2(1e30);
    hi = vec2(-1e30);
    float depth = -s.center.z;
    if (depth + s.radius < cam.near || depth - s.radius > cam.far) return SPHERE_CULLED;
#ifdef ORTHOGRAPHIC
    for (int k = 0; k < 4; ++k) {
        int bound;
        vec4 clip = sphere_bound_corner(s, cam, clip_from_view, k, bound);
        vec2 px = (0.5 * clip.xy / clip.w + 0.5) * cam.resolution;
        lo = min(lo, px);
        hi = max(hi, px);
    }
#else
    if (depth - s.radius < cam.near) {
        lo = vec2(0.0);
        hi = cam.resolution;
        return SPHERE_VIEWPORT;
    }
    // Slopes a / -z of the tangent lines: (t c + r d) / (t d - r c) and
    // (t c - r d) / (t d + r c), with t the tangent length in that plane;
    // both denominators are positive for d > r.
    vec2 c = s.center.xy;
    vec2 t = sqrt(c * c + (depth - s.radius) * (depth + s.radius));
    vec2 upper = (t * c + s.radius * depth) / (t * depth - s.radius * c);
    vec2 lower = (t * c - s.radius * depth) / (t * depth + s.radius * c);
    vec2 scale = 0.5 * cam.resolution / cam.half_extent;
    vec2 margin = vec2(1.0 / 64.0);
    lo = lower * scale + 0.5 * cam.resolution - margin;
    hi = upper * scale + 0.5 * cam.resolution + margin;
#endif
    return SPHERE_SQUARE;
}

// The points path (passes/spheres_points.vert): a sphere drawn as one point,
// a square of `size` pixels centred at window position `centre`, holding its
// box of pixels with half a pixel to spare, where GL draws the whole of it:
// its centre inside the viewport (GL drops a point whose centre it clips),
// its size within the point size limit, wholly beyond near. `slack` (in
// pixels) narrows both tests: the quads drawn beside the points
// (passes/spheres.vert, SPHERES_NOT_POINTS) leave out only the spheres
// taken with a pixel to spare, so that a rounding apart between the two
// programs can draw a sphere twice (the same depth: the strict depth test
// keeps one) but never drop one.
// The disc around a square of side 1, with rounding to spare (ROUND_POINTS).
#define POINT_DISC 1.4143

bool sphere_as_point(Camera cam, Sphere s, mat4 clip_from_view, float max_size, float slack,
                     out vec2 centre, out float size) {
    vec2 lo, hi;
    int bound = splat_box(cam, s, clip_from_view, lo, hi);
    centre = 0.5 * (lo + hi);
    size = max(hi.x - lo.x, hi.y - lo.y) + 1.0;
#ifdef ROUND_POINTS
    // A multisampled frame rasterises a point as a disc of diameter `size`
    // (GL 4.5, 14.4.3): the disc around the square.
    size *= POINT_DISC;
#endif
    // (orthographic boxes do not test near: there the splat path's rays start at it)
    return bound == SPHERE_SQUARE && -s.center.z - s.radius >= cam.near * (1.0 + 1e-4 * slack) &&
           size + slack <= max_size &&
           all(greaterThanEqual(centre, vec2(slack))) && all(lessThan(centre, cam.resolution - slack));
}

// Every value the depth of a splat comes from is `precise` (GLSL 4.00): the
// compute passes and the resolve must get the same bits from the same
// expressions, and without it a GPU's compiler may fuse a multiply and an add
// into one rounding in one stage and not in the other. (The points path
// includes this file under GLSL 3.30 too, where the splat path does not run.)
#if __VERSION__ >= 400
#define SPLAT_PRECISE precise
#else
#define SPLAT_PRECISE
#endif

// The sphere of a set in view space, from its packed vec4 (centre - anchor,
// radius).
Sphere splat_view_sphere(mat4 view_from_object, vec4 packed_sphere) {
    SPLAT_PRECISE vec3 center = (view_from_object * vec4(packed_sphere.xyz, 1.0)).xyz;
    return Sphere(center, packed_sphere.w);
}

// The bits of the window depth of view depth d, as the depth passes store
// them and the resolve compares them.
uint splat_depth_bits(Camera cam, float d) {
    SPLAT_PRECISE float z = window_depth(cam, d);
    return floatBitsToUint(z);
}

// Per sphere, what every pixel's cast shares.
struct SplatSphere {
    Sphere s;           // view space
    float c_power;      // |c|^2 - r^2, in the stable form
    float r2;
};

SplatSphere splat_sphere(Sphere s) {
    SPLAT_PRECISE float c_len = length(s.center);
    SPLAT_PRECISE float c_power = (c_len - s.radius) * (c_len + s.radius);
    SPLAT_PRECISE float r2 = s.radius * s.radius;
    return SplatSphere(s, c_power, r2);
}

// The view depth d of the visible hit, in [near, far]; false where there is none.
bool splat_view_depth(Camera cam, SplatSphere ss, ivec2 px, SPLAT_PRECISE out float d) {
    d = 0.0;
#ifdef ORTHOGRAPHIC
    Ray ray = camera_ray(cam, vec2(px) + SPLAT_SAMPLE);
    Hit hit;
    if (!intersect_sphere(ray, ss.s, depth_range_t(cam, ray), hit)) return false;
    d = -(ray.origin.z + hit.t * ray.dir.z);
    return true;
#else
    // The ray D = (ndc * half_extent, -1), not normalised: its t is the view
    // depth itself. Roots of |t D - c|^2 = r^2 in the stable forms: the
    // discriminant from the cross product (the closest approach), the near
    // root c_power / q, the far one q / |D|^2.
    SPLAT_PRECISE vec2 scale = 2.0 * cam.half_extent / cam.resolution;
    SPLAT_PRECISE vec3 dir = vec3((vec2(px) + SPLAT_SAMPLE) * scale - cam.half_extent, -1.0);
    SPLAT_PRECISE float a = dot(dir, dir);
    SPLAT_PRECISE float b = dot(dir, ss.s.center);
    SPLAT_PRECISE vec3 cr = cross(dir, ss.s.center);
    SPLAT_PRECISE float disc = a * ss.r2 - dot(cr, cr);
    if (disc < 0.0) return false;
    SPLAT_PRECISE float q = b + sqrt(disc);
    d = ss.c_power / q;
    if (d < cam.near) d = q / a;
    return d >= cam.near && d <= cam.far;
#endif
}
