// Fresnel weights. Twin: gpuobjects/shading.py.

// Schlick's approximation, f0 + (1 - f0) (1 - cos)^5, cos clamped to [0, 1]:
// the weight of a mirror of normal-incidence reflectance f0.
float schlick(float cos_i, float f0) {
    float m = 1.0 - clamp(cos_i, 0.0, 1.0);
    float m2 = m * m;
    return f0 + (1.0 - f0) * m2 * m2 * m;
}

#ifdef USE_REFRACTION
// Reflected share of unpolarised light at a dielectric interface met from
// the side of index eta_i (Fresnel's equations, not Schlick's fit: exactly
// 0 when both indices are equal, 1 under total internal reflection).
float dielectric_fresnel(float cos_i, float eta_i, float eta_t) {
    cos_i = clamp(cos_i, 0.0, 1.0);
    float ratio = eta_i / eta_t;
    float sin2_t = ratio * ratio * (1.0 - cos_i * cos_i);
    if (sin2_t >= 1.0) return 1.0;
    float cos_t = sqrt(1.0 - sin2_t);
    float ds = eta_i * cos_i + eta_t * cos_t;
    float dp = eta_t * cos_i + eta_i * cos_t;
    float rs = ds > 0.0 ? (eta_i * cos_i - eta_t * cos_t) / ds : 1.0;
    float rp = dp > 0.0 ? (eta_t * cos_i - eta_i * cos_t) / dp : 1.0;
    return 0.5 * (rs * rs + rp * rp);
}
#endif
