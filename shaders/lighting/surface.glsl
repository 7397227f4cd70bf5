struct Material {
    vec3 color;         // linear albedo
    float specular;
    float shininess;
};

struct Surface {
    vec3 position;      // view space
    vec3 normal;        // unit, turned to face the viewer
    vec3 view_dir;      // unit, towards the eye
};
