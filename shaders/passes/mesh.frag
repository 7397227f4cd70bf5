#include <common/camera.glsl>
#include <common/uniforms.glsl>
#include <common/output.glsl>
#include <lighting/uniforms.glsl>

in vec3 v_position;
in vec3 v_normal;

#ifdef SHADOW_PRECISE
// A frame zoomed past float32's rounding of its points (gpuobjects/gl/shadows.py): exact
// shadow rays leave from where the pixel's ray, in double, meets the face's float64 plane
// (Mesh.face_planes, in the object's space less its anchor), not from v_position, whose
// rounding would move the shadow's edge by pixels.
layout(std430, binding = MESH_PLANES_BINDING) readonly buffer MeshPlanes { dvec4 mesh_planes[]; };
uniform dmat4 u_plane_view_from_object_d;       // the inverse transpose of view_from_object

dvec3 shadow_point_of_face(Camera cam) {
    dvec4 plane = u_plane_view_from_object_d * mesh_planes[gl_PrimitiveID];
    RRay r = camera_ray_real(cam, fragment_position());
    double across = dot(plane.xyz, r.dir);
    if (across == 0.0) return dvec3(v_position);    // a degenerate face, or one seen edge on
    return r.origin + (-(dot(plane.xyz, r.origin) + plane.w) / across) * r.dir;
}
#endif

void main() {
    Camera cam = scene_camera();
#ifdef MESH_WRITES_DEPTH
    // The clip volume's z runs over [-w, w] here, which does not reach near
    // for an orthographic camera: the near plane cuts here.
    if (-v_position.z < cam.near) discard;
#endif
    Ray ray = camera_ray(cam, gl_FragCoord.xy);
    vec3 n = normalize(v_normal);
    vec3 facing = gl_FrontFacing ? n : -n;
    Material m = object_material();
#ifdef USE_REFRACTION
    // One interface: the fragment stage does not see the mesh's far side.
    vec3 transmitted = refract(ray.dir, facing, gl_FrontFacing ? 1.0 / m.ior : m.ior);
#else
    vec3 transmitted = vec3(0.0);
#endif
#ifdef DEPTH_ONLY
    vec3 color = vec3(0.0);         // a light's shadow map: the depth alone matters
#else
#ifdef SHADOW_PRECISE
    shadow_point lit_at = shadow_point_of_face(cam);
#else
    shadow_point lit_at = v_position;
#endif
    vec3 color = shade(Surface(v_position, facing, -ray.dir), m, lighting_at(lit_at, facing), gl_FrontFacing,
                       transmitted);
#endif
    write_outputs(color, n);
#ifdef MESH_WRITES_DEPTH
    // Fallback without glClipControl (and inside another renderer's frame):
    // the same mapping as GPU Objects.
    float z = window_depth(cam, -v_position.z);
#if defined(SAMPLES) || defined(SAMPLE_PASS)
    // A multisampled frame (gpuobjects/gl/samples.py): each sample's own
    // depth. Window depth is affine across a triangle in every mapping, so its
    // value at the sample is the centre's moved along its screen derivatives.
    // (Reading gl_SamplePosition runs this per sample; interpolateAtOffset
    // and `sample in` were measured on llvmpipe to leave the centre's value.)
#ifdef SAMPLES
    vec2 d = gl_SamplePosition - 0.5;
#else
    vec2 d = u_sample_position - 0.5;
#endif
    z += dFdx(z) * d.x + dFdy(z) * d.y;
#endif
    gl_FragDepth = z;
#endif
}
