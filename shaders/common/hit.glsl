struct Hit {
    float t;            // ray parameter (the ray's dir is unit: distance)
    vec3 normal;        // outward unit normal, view space
};
