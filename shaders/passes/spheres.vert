#include <common/camera.glsl>
#include <common/uniforms.glsl>
#include <primitives/sphere.glsl>
#ifdef SPHERES_NOT_POINTS
// Beside the points path (passes/spheres_points.vert): the quads only for the
// spheres it does not take, with a pixel to spare (sphere_as_point).
#include <primitives/sphere_splat.glsl>
uniform float u_max_point_size;
#endif

#ifdef SPHERES_PULLED
// The splat path's wide spheres (passes/spheres_splat.comp): an indirect
// draw whose instances index its list, the spheres pulled from the buffer.
layout(std430, binding = 0) readonly buffer Spheres { vec4 spheres[]; };
layout(std430, binding = 3) readonly buffer Big { uint big_header[4]; uint big[]; };
uniform uint u_sphere_base;     // the window of the set bound (see spheres_resolve.frag)
uniform uint u_sphere_owned;
#define A_SPHERE spheres[big[gl_InstanceID] - u_sphere_base]
#else
#ifdef PRECISE
// The variant that casts in double (gpuobjects/precision.py): the spheres kept float64, the
// bound formed in double too (a float32 bound of a view narrowed 1e5 times is off by pixels).
layout(location = 0) in dvec4 a_sphere;         // per instance: centre - anchor, radius (float64)
#else
layout(location = 0) in vec4 a_sphere;          // per instance: centre - anchor, radius
#endif
#define A_SPHERE a_sphere
#endif
#ifdef PRECISE
uniform dmat4 u_view_from_object_d;             // camera-relative, includes the anchor, float64
#define VIEW_FROM_OBJECT u_view_from_object_d
#else
uniform mat4 u_view_from_object;                // camera-relative, includes the anchor
#define VIEW_FROM_OBJECT u_view_from_object
#endif

flat out real4 v_sphere;                        // view-space centre, radius
#ifdef SET_COLORS
// Per-sphere colour (common/set_color.glsl): pulled beside the sphere, or an instance attribute.
#include <common/set_color.glsl>
#ifdef SPHERES_PULLED
layout(std430, binding = 16) readonly buffer SetColors { uint set_colors[]; };
#define A_COLOR set_colors[big[gl_InstanceID] - u_sphere_base]
#else
layout(location = 2) in uint a_color;           // (location 2: a PRECISE dvec4 takes 0 and 1)
#define A_COLOR a_color
#endif
flat out vec3 v_color;
#endif

void main() {
    Camera cam = scene_camera();
#ifdef SPHERES_PULLED
    if (big[gl_InstanceID] - u_sphere_base >= u_sphere_owned || big[gl_InstanceID] < u_sphere_base) {
        gl_Position = vec4(2.0, 2.0, 2.0, 1.0);     // another window's sphere: culled
        gl_ClipDistance[0] = 1.0;
        v_sphere = real4(0.0);
        return;
    }
#endif
    real4 packed_sphere = A_SPHERE;
#ifdef SET_COLORS
    v_color = set_color(A_COLOR);
#endif
    Sphere s = Sphere((VIEW_FROM_OBJECT * real4(packed_sphere.xyz, 1.0)).xyz, packed_sphere.w);
    v_sphere = real4(s.center, s.radius);
#ifdef SPHERES_NOT_POINTS
    vec2 centre;
    float size;
    if (sphere_as_point(cam, s, u_clip_from_view, u_max_point_size, 1.0, centre, size)) {
        gl_Position = vec4(2.0, 2.0, 2.0, 1.0);     // a point draws it
        gl_ClipDistance[0] = 1.0;
        return;
    }
#endif
    gl_Position = vec4(sphere_bound_vertex(s, cam, u_clip_from_view, gl_VertexID));
    // The bound keeps its corners beyond near itself (or covers the viewport):
    // nothing to clip, but the near clip plane is enabled for every pass, and
    // an unwritten clip distance is undefined.
    gl_ClipDistance[0] = 1.0;
}
