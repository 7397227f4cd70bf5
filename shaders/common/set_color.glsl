// Per-instance colour of a set (SET_COLORS): four bytes per instance, the albedo
// as sRGB-encoded 8-bit R, G, B (and A = 255), decoded to linear here. Twin:
// gpuobjects/colors.py (pack, decode). The object's material gives the rest
// (lighting/set_material.glsl, fragment stages only: this chunk includes nothing, so a vertex
// or compute stage that decodes colours compiles no lighting, no shadows).

vec3 set_color(uint rgba) {
    vec3 s = vec3(uvec3(rgba, rgba >> 8, rgba >> 16) & uvec3(0xFFu)) / 255.0;
    return mix(s / 12.92, pow((s + 0.055) / 1.055, vec3(2.4)), greaterThan(s, vec3(0.04045)));
}
