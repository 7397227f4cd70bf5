// Ray cast a CSG object per fragment of its bounding area: every leaf's
// crossings, the tree's state along the ray, the first change is the surface.
//   BOUND_ONLY: count fragments (the bound's tightness).
#include <common/camera.glsl>
#include <common/uniforms.glsl>
#include <csg/csg.glsl>
#include <lighting/shade_hit.glsl>

#ifdef PRECISE
uniform dvec3 u_anchor_d;   // the tree's box centre, view space, in double (gpuobjects/precision.py)
#define CSG_ANCHOR u_anchor_d
#else
uniform vec3 u_anchor;      // the tree's box centre, view space
#define CSG_ANCHOR u_anchor
#endif
uniform bool u_cast_near;   // cast from each ray's point nearest the anchor (a far object; ray_near)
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
    RRay ray = camera_ray_real(cam, fragment_position());
    Csg csg = load_csg();
    RHit hit;
    int leaf;
    real shift = 0.0;
    RRay local = ray;
    if (u_cast_near) local = ray_near(ray, CSG_ANCHOR, shift);
    if (!csg_first(local, csg, depth_range_t(cam, ray) - shift, false, hit, leaf)) discard;
    hit.t += shift;
    Material m = csg_leaf_material(leaf);
#ifdef USE_REFRACTION
    vec3 transmitted = transmitted_direction(float_ray(ray), float_hit(hit), m.ior, csg);
#else
    vec3 transmitted = vec3(0.0);
#endif
    shade_material_and_write(cam, ray, hit, m, transmitted);
#endif
}
