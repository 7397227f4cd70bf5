// The points path of a sphere set: one point per sphere, the square of
// pixels around its box (primitives/sphere_splat.glsl: sphere_as_point), ray
// cast per fragment by passes/spheres.frag as the quads are. One vertex where
// a quad takes four, and llvmpipe rasterises a point as one square. Spheres
// GL would not draw whole as a point (centre beside the viewport, too wide,
// not wholly beyond near) are culled here and drawn by the quads
// (passes/spheres.vert, SPHERES_NOT_POINTS).
//
// The point lies at the sphere's nearest depth along the ray through its
// centre (perspective; orthographic: its nearest plane), so every hit lies
// behind it, as the quads' CONSERVATIVE_DEPTH plane does.
#include <common/camera.glsl>
#include <common/uniforms.glsl>
#include <primitives/sphere.glsl>
#include <primitives/sphere_splat.glsl>

layout(location = 0) in vec4 a_sphere;          // centre - anchor, radius
uniform mat4 u_view_from_object;                // camera-relative, includes the anchor
uniform float u_max_point_size;                 // GL_POINT_SIZE_RANGE's upper end

flat out vec4 v_sphere;                         // view-space centre, radius
#ifdef SET_COLORS
#include <common/set_color.glsl>
layout(location = 2) in uint a_color;           // per-sphere colour (as spheres.vert)
flat out vec3 v_color;
#endif

void main() {
    Camera cam = scene_camera();
    Sphere s = Sphere((u_view_from_object * vec4(a_sphere.xyz, 1.0)).xyz, a_sphere.w);
    v_sphere = vec4(s.center, s.radius);
#ifdef SET_COLORS
    v_color = set_color(a_color);
#endif
    gl_ClipDistance[0] = 1.0;                   // the near plane's clip distance: nothing to clip
    vec2 centre;
    float size;
    if (!sphere_as_point(cam, s, u_clip_from_view, u_max_point_size, 0.0, centre, size)) {
        gl_Position = vec4(2.0, 2.0, 2.0, 1.0); // the quads draw it: culled
        gl_PointSize = 1.0;
        return;
    }
    vec2 ndc = centre / cam.resolution * 2.0 - 1.0;
    float front = -s.center.z - s.radius;       // >= near: sphere_as_point
#ifdef ORTHOGRAPHIC
    vec3 p = vec3(ndc * cam.half_extent, -front);
#else
    vec3 p = vec3(ndc * cam.half_extent, -1.0) * front;
#endif
    gl_Position = u_clip_from_view * vec4(p, 1.0);
    gl_PointSize = size;
}
