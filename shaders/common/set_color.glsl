// Per-instance colour of a set (SET_COLORS): four bytes per instance, the albedo
// as sRGB-encoded 8-bit R, G, B (and A = 255), decoded to linear here. Twin:
// gpuobjects/colors.py (pack, decode). The object's material gives the rest.
#include <lighting/uniforms.glsl>

vec3 set_color(uint rgba) {
    vec3 s = vec3(uvec3(rgba, rgba >> 8, rgba >> 16) & uvec3(0xFFu)) / 255.0;
    return mix(s / 12.92, pow((s + 0.055) / 1.055, vec3(2.4)), greaterThan(s, vec3(0.04045)));
}

// The object's material with the instance's albedo.
Material set_material(vec3 albedo) {
    Material m = object_material();
    m.color = albedo;
    return m;
}
