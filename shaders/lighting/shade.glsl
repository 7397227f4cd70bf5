// The whole shading model (gpuobjects/lighting.py; twin gpuobjects/shading.py:shade):
// Blinn-Phong, then the mirror (USE_REFLECTION) and the refraction
// (USE_REFRACTION) into the environment, then the specular highlight.
#include <lighting/blinn_phong.glsl>
#if defined(USE_REFLECTION) || defined(USE_REFRACTION)
#include <lighting/environment.glsl>
#include <lighting/optics.glsl>
#endif

// `entering`: the outward normal faces the eye (the ray goes inside here);
// `transmitted`: where refracted light leaves the object (USE_REFRACTION).
vec3 shade(Surface s, Material m, Lighting lights, bool entering, vec3 transmitted) {
    Lit lit = blinn_phong(s, m, lights);
    vec3 color = lit.diffuse;
#if defined(USE_REFLECTION) || defined(USE_REFRACTION)
    float c = dot(s.normal, s.view_dir);
    vec3 mirror = environment(reflect(-s.view_dir, s.normal));
#endif
#ifdef USE_REFLECTION
    color = mix(color, mirror, schlick(c, m.reflect));
#endif
#ifdef USE_REFRACTION
    float f = entering ? dielectric_fresnel(c, 1.0, m.ior) : dielectric_fresnel(c, m.ior, 1.0);
    vec3 through = f < 1.0 ? environment(transmitted) : vec3(0.0);
    color = mix(color, mix(through, mirror, f), m.refract);
#endif
    return color + lit.specular;
}
