// Blinn-Phong, identical to gpuobjects/shading.py (see gpuobjects/lighting.py).
#include <lighting/surface.glsl>

struct Lighting {
    vec3 ambient;                   // sum of ambient lights
#if NUM_LIGHTS > 0
    vec4 color[NUM_LIGHTS];         // rgb = colour * intensity
    vec4 vector[NUM_LIGHTS];        // w = 0: unit direction towards the light; w = 1: position (view space)
#endif
};

// The diffuse (with ambient) and the specular terms, apart: the specular
// highlight is added after the environment terms are mixed in.
struct Lit {
    vec3 diffuse;
    vec3 specular;
};

Lit blinn_phong(Surface s, Material m, Lighting lights) {
    vec3 diffuse = m.color * lights.ambient;
    vec3 specular = vec3(0.0);
#if NUM_LIGHTS > 0
    for (int i = 0; i < NUM_LIGHTS; ++i) {
        vec4 lv = lights.vector[i];
        vec3 l = lv.w == 0.0 ? lv.xyz : normalize(lv.xyz - s.position);
        float n_dot_l = dot(s.normal, l);
        vec3 h = normalize(l + s.view_dir);
        // pow(0, 0) is undefined in GLSL; the twin takes it as 1.
        float lobe = m.shininess > 0.0 ? pow(max(dot(s.normal, h), 0.0), m.shininess) : 1.0;
        float spec = n_dot_l > 0.0 ? m.specular * lobe : 0.0;
        diffuse += m.color * max(n_dot_l, 0.0) * lights.color[i].rgb;
        specular += spec * lights.color[i].rgb;
    }
#endif
    return Lit(diffuse, specular);
}
