// Shade what the compute splat path (passes/spheres_splat.comp) left per
// pixel: the nearest sphere's index and exact window depth. Drawn as one
// full-screen triangle (passes/background.vert) with the depth test on, so
// meshes and other GPU Objects occlude it and it them.
#include <common/camera.glsl>
#include <common/uniforms.glsl>
#include <primitives/sphere.glsl>
#include <lighting/shade_hit.glsl>
#ifdef USE_REFRACTION
#define PRIM_TYPE Sphere
#define PRIM_HITS hits_sphere
#include <lighting/refraction.glsl>
#endif

layout(std430, binding = 0) readonly buffer Spheres { vec4 spheres[]; };   // from u_sphere_base on
layout(std430, binding = 1) readonly buffer Depth { uint depth_bits[]; };
layout(std430, binding = 2) readonly buffer Index { uint sphere_index[]; };

uniform mat4 u_view_from_object;
uniform uint u_sphere_base;     // this draw resolves the pixels won by spheres
uniform uint u_sphere_owned;    // u_sphere_base .. u_sphere_base + u_sphere_owned - 1

void main() {
    Camera cam = scene_camera();
    ivec2 px = ivec2(gl_FragCoord.xy);
    uint p = uint(px.y * int(cam.resolution.x) + px.x);
    uint id = sphere_index[p];
    if (id == 0u || id - 1u < u_sphere_base || id - 1u - u_sphere_base >= u_sphere_owned) discard;
    vec4 packed_sphere = spheres[id - 1u - u_sphere_base];
    Sphere s = Sphere((u_view_from_object * vec4(packed_sphere.xyz, 1.0)).xyz, packed_sphere.w);
    Ray ray = camera_ray(cam, gl_FragCoord.xy);
    Hit hit;
    float z = uintBitsToFloat(depth_bits[p]);
    if (!intersect_sphere(ray, s, depth_range_t(cam, ray), hit)) {
        // the splat found this hit; a different rounding here must not lose it
        float d = view_depth_of(cam, z);
        hit.t = d / -ray.dir.z;
        hit.normal = normalize(ray.origin + hit.t * ray.dir - s.center);
    }
#ifdef USE_REFRACTION
    vec3 transmitted = transmitted_direction(ray, hit, object_material().ior, s);
#else
    vec3 transmitted = vec3(0.0);
#endif
    shade_and_write(cam, ray, hit, transmitted);
    gl_FragDepth = z;           // the splat's own depth, bit for bit
}
