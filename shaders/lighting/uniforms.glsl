// The only place where lighting and material uniforms are read.
#include <lighting/shade.glsl>

uniform vec3 u_ambient;
#if NUM_LIGHTS > 0
uniform vec4 u_light_color[NUM_LIGHTS];
uniform vec4 u_light_vector[NUM_LIGHTS];
#endif
uniform vec3 u_material_color;
uniform float u_material_specular;
uniform float u_material_shininess;
#ifdef USE_REFLECTION
uniform float u_material_reflect;
#endif
#ifdef USE_REFRACTION
uniform float u_material_refract;
uniform float u_material_ior;
#endif

Lighting scene_lighting() {
    Lighting lights;
    lights.ambient = u_ambient;
#if NUM_LIGHTS > 0
    lights.color = u_light_color;
    lights.vector = u_light_vector;
#endif
    return lights;
}

Material object_material() {
    Material m = Material(u_material_color, u_material_specular, u_material_shininess, 0.0, 0.0, 1.0);
#ifdef USE_REFLECTION
    m.reflect = u_material_reflect;
#endif
#ifdef USE_REFRACTION
    m.refract = u_material_refract;
    m.ior = u_material_ior;
#endif
    return m;
}

// The type of the point shadows are found at: vec3, or under SHADOW_PRECISE (only in a
// program that casts in double, PRECISE) dvec3, so that exact shadow rays leave from the
// point in double (lighting/shadows.glsl).
#ifdef SHADOW_PRECISE
#ifndef PRECISE
#error SHADOW_PRECISE needs PRECISE (gpuobjects/gl/view.py adds it with the double variant)
#endif
#define shadow_point dvec3
#else
#define shadow_point vec3
#endif

#ifdef USE_SHADOWS
#include <lighting/shadows.glsl>
#endif

// The lights as they reach point p (view space) of normal `facing` (turned to the eye):
// under USE_SHADOWS each shadowed light scaled by its visibility there.
Lighting lighting_at(shadow_point p, vec3 facing) {
    Lighting lights = scene_lighting();
#ifdef USE_SHADOWS
    apply_shadows(lights, p, facing);
#endif
    return lights;
}
