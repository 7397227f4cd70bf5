struct Material {
    vec3 color;         // linear albedo
    float specular;
    float shininess;
    float reflect;      // mirror reflectance at normal incidence (USE_REFLECTION)
    float refract;      // share seen through the object (USE_REFRACTION)
    float ior;          // index of refraction inside (USE_REFRACTION)
};

struct Surface {
    vec3 position;      // view space
    vec3 normal;        // unit, turned to face the viewer
    vec3 view_dir;      // unit, towards the eye
};
