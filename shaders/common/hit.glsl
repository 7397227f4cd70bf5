// A hit: where along a ray, and the outward unit normal there. Hit is
// float (shading's); RHit is the hit code's (double under PRECISE, else Hit).
#include <common/real.glsl>

struct Hit {
    float t;            // ray parameter (the ray's dir is unit: distance)
    vec3 normal;        // outward unit normal, view space
};

#ifdef PRECISE
struct RHit {
    double t;
    dvec3 normal;
};

// The hit as shading takes it.
Hit float_hit(RHit h) {
    return Hit(float(h.t), vec3(h.normal));
}
#else
#define RHit Hit
#define float_hit(h) (h)
#endif
