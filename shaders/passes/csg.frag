// Ray cast a CSG object per fragment of its bounding area: every leaf's
// crossings, the tree's state along the ray, the first change is the surface.
//   BOUND_ONLY: count fragments (the bound's tightness).
#include <common/camera.glsl>
#include <common/uniforms.glsl>
#include <csg/csg.glsl>
#include <lighting/shade_hit.glsl>

uniform vec3 u_anchor;      // the tree's box centre, view space
uniform bool u_cast_near;   // cast from each ray's point nearest u_anchor (a far object; ray_near)
#ifdef USE_REFRACTION
#define PRIM_TYPE Csg
#define PRIM_EXIT csg_exit
#include <lighting/refraction.glsl>
#endif

void main() {
#ifdef BOUND_ONLY
    f_color = vec4(1.0);
    f_object = u_object_id;
#else
    Camera cam = scene_camera();
    Ray ray = camera_ray(cam, gl_FragCoord.xy);
    Csg csg = load_csg();
    Hit hit;
    int leaf;
    float shift = 0.0;
    Ray local = ray;
    if (u_cast_near) local = ray_near(ray, u_anchor, shift);
    if (!csg_first(local, csg, depth_range_t(cam, ray) - shift, false, hit, leaf)) discard;
    hit.t += shift;
    Material m = csg_leaf_material(leaf);
#ifdef USE_REFRACTION
    vec3 transmitted = transmitted_direction(ray, hit, m.ior, csg);
#else
    vec3 transmitted = vec3(0.0);
#endif
    shade_material_and_write(cam, ray, hit, m, transmitted);
#endif
}
