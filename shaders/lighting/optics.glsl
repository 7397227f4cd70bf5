// Fresnel weights (Schlick). Twin: gpuobjects/shading.py.

// f0 + (1 - f0) (1 - cos)^5, cos clamped to [0, 1].
float schlick(float cos_i, float f0) {
    float m = 1.0 - clamp(cos_i, 0.0, 1.0);
    float m2 = m * m;
    return f0 + (1.0 - f0) * m2 * m2 * m;
}

// Reflected share at a dielectric interface met from the side of index
// eta_i: the cosine on the thinner side, 1 under total internal reflection.
float dielectric_fresnel(float cos_i, float eta_i, float eta_t) {
    cos_i = clamp(cos_i, 0.0, 1.0);
    float r = (eta_t - eta_i) / (eta_t + eta_i);
    float ratio = eta_i / eta_t;
    float sin2_t = ratio * ratio * (1.0 - cos_i * cos_i);
    if (sin2_t >= 1.0) return 1.0;
    float cos_t = sqrt(max(1.0 - sin2_t, 0.0));
    return schlick(eta_i > eta_t ? cos_t : cos_i, r * r);
}
