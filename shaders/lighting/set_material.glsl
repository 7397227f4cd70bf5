// A set member's material: the object's with the member's albedo (common/set_color.glsl).
// Fragment stages only (the lighting's uniforms and shadows come with it).
#include <lighting/uniforms.glsl>
#include <common/set_color.glsl>

// The object's material with the instance's albedo.
Material set_material(vec3 albedo) {
    Material m = object_material();
    m.color = albedo;
    return m;
}
