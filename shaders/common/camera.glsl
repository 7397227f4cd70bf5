// Camera, rays and the depth mapping shared by every pass.
// Must match gpuobjects/camera.py (Camera.window_depth, Camera.view_rays).
//
// View space: eye at the origin, looking down -z. View depth d = -z_view.
// Window depth: perspective reversed Z, z = near / d (infinite far
// projection; far is enforced by clip distances and by the ray casters);
// orthographic forward, z = (d - near) / (far - near) (gpuobjects/camera.py
// says why). DEPTH_OPENGL: another renderer's framebuffer with OpenGL's
// default perspective mapping, z = depth_scale (1 - near / d) with
// depth_scale = far / (far - near) (gpuobjects.pyrender).
//
// DEPTH_FORWARD (in the prefix with either) means window depth grows with
// distance: nearest = smallest, cleared to 1, depth test LESS
// (Camera.depth_forward).

struct Camera {
    vec2 half_extent;   // tan(half angles) (perspective) or half sizes (orthographic)
    vec2 resolution;    // pixels
    float near;
    float far;
    float depth_scale;  // DEPTH_OPENGL: far / (far - near)
};

#include <common/real.glsl>

struct Ray {
    vec3 origin;        // view space
    vec3 dir;           // unit
};

// RRay: the hit code's ray (double under PRECISE, else Ray itself).
#ifdef PRECISE
struct RRay {
    dvec3 origin;
    dvec3 dir;
};

Ray float_ray(RRay r) {
    return Ray(vec3(r.origin), vec3(r.dir));
}

RRay real_ray(Ray r) {
    return RRay(dvec3(r.origin), dvec3(r.dir));
}
#else
#define RRay Ray
#define float_ray(r) (r)
#define real_ray(r) (r)
#endif

// The primary ray through a fragment centre (gl_FragCoord.xy).
Ray camera_ray(Camera cam, vec2 frag_coord) {
    vec2 ndc = 2.0 * frag_coord / cam.resolution - 1.0;
#ifdef ORTHOGRAPHIC
    return Ray(vec3(ndc * cam.half_extent, 0.0), vec3(0.0, 0.0, -1.0));
#else
    return Ray(vec3(0.0), normalize(vec3(ndc * cam.half_extent, -1.0)));
#endif
}

// The same ray in the hit code's precision: under PRECISE formed in double
// from the pixel and the camera's half extents (u_half_extent_d), so a view
// narrowed 1e7 times still aims each ray where the twin does.
#ifdef PRECISE
uniform dvec2 u_half_extent_d;

RRay camera_ray_real(Camera cam, vec2 frag_coord) {
    dvec2 ndc = 2.0 * dvec2(frag_coord) / dvec2(cam.resolution) - 1.0;
#ifdef ORTHOGRAPHIC
    return RRay(dvec3(ndc * u_half_extent_d, 0.0), dvec3(0.0, 0.0, -1.0));
#else
    return RRay(dvec3(0.0), normalize(dvec3(ndc * u_half_extent_d, -1.0)));
#endif
}
#else
#define camera_ray_real camera_ray
#endif

// The same line, starting at its point nearest `point` (view space): the
// returned ray's t = the original t - shift. Casting from there keeps every
// difference a primitive forms at the object's own scale: the rounding of
// view-space data far from the eye (ulp 0.06 at 1e6) then moves that start
// along the viewing axis, which is along the ray for anything in a narrow
// view, instead of off it. Hit t = local t + shift.
RRay ray_near(RRay r, real3 point, out real shift) {
    shift = dot(point - r.origin, r.dir);
    return RRay(r.origin + shift * r.dir, r.dir);
}

// The ray parameters at which the view depth equals near and far.
real2 depth_range_t(Camera cam, RRay r) {
    real cos_axis = -r.dir.z;
    return real2(cam.near, cam.far) / cos_axis;
}

float window_depth(Camera cam, float view_depth) {
#if defined(ORTHOGRAPHIC)
    return (view_depth - cam.near) / (cam.far - cam.near);
#else
#ifdef DEPTH_OPENGL
    return cam.depth_scale * (1.0 - cam.near / view_depth);
#else
    return cam.near / view_depth;
#endif
#endif
}

// Inverse of window_depth.
float view_depth_of(Camera cam, float z) {
#if defined(ORTHOGRAPHIC)
    return cam.near + z * (cam.far - cam.near);
#else
#ifdef DEPTH_OPENGL
    return cam.near / (1.0 - z / cam.depth_scale);
#else
    return cam.near / z;
#endif
#endif
}

// World length of half a pixel at distance `dist` from the eye (perspective)
// or anywhere (orthographic); never smaller than half a pixel on screen.
float half_pixel_at(Camera cam, float dist) {
#ifdef ORTHOGRAPHIC
    return cam.half_extent.y / cam.resolution.y;
#else
    return dist * cam.half_extent.y / cam.resolution.y;
#endif
}
