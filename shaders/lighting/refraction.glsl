// Where light refracted at a hit leaves the object, for the primitive the
// pass draws (PRIM_TYPE). Twin: gpuobjects/shading.py (interior_exit) and
// gpuobjects/reference.py (_transmitted).
//   PRIM_HITS defined (a closed solid): the paper's two interfaces. Refract
//     in, meet the solid again from inside at its first crossing that leaves
//     it, refract out; under total internal reflection reflect and go on, at
//     most MAX_INTERNAL crossings.
//   otherwise (a surface without inside): a thin sheet, straight through.
// The eye inside the solid: the hit is an exit, one interface.
#define MAX_INTERNAL 4

vec3 transmitted_direction(Ray ray, Hit hit, float ior, PRIM_TYPE prim) {
    bool entering = dot(hit.normal, ray.dir) <= 0.0;
    if (!entering) return refract(ray.dir, -hit.normal, ior);
#ifdef PRIM_HITS
    vec3 d = refract(ray.dir, hit.normal, 1.0 / ior);
    if (d == vec3(0.0)) return d;
    vec3 o = ray.origin + hit.t * ray.dir;
    for (int i = 0; i < MAX_INTERNAL; ++i) {
        Hits hs = PRIM_HITS(Ray(o, d), prim);
        int k = -1;
        for (int j = 0; j < MAX_HITS; ++j) {
            if (k < 0 && j < hs.count && hs.t[j] > 0.0 && dot(hs.n[j], d) > 0.0) k = j;
        }
        if (k < 0) break;           // no exit found (rounding at a grazing edge): keep the direction
        o += hs.t[k] * d;
        vec3 out_dir = refract(d, -hs.n[k], ior);
        if (out_dir != vec3(0.0)) {
            d = out_dir;
            break;
        }
        d = reflect(d, -hs.n[k]);   // total internal reflection
    }
    return normalize(d);
#else
    return ray.dir;
#endif
}
