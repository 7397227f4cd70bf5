// Where light refracted at a hit leaves the object, for the primitive the
// pass draws (PRIM_TYPE). Twin: gpuobjects/shading.py (interior_exit) and
// gpuobjects/reference.py (_transmitted).
//   PRIM_HITS or PRIM_EXIT defined (a closed solid): the paper's two interfaces. Refract
//     in, meet the solid again from inside at its first crossing that leaves
//     it, refract out; under total internal reflection reflect and go on, at
//     most MAX_INTERNAL crossings.
//   otherwise (a surface without inside): a thin sheet, straight through.
// The eye inside the solid: the hit is an exit, one interface.
#define MAX_INTERNAL 4

vec3 transmitted_direction(Ray ray, Hit hit, float ior, PRIM_TYPE prim) {
    bool entering = dot(hit.normal, ray.dir) <= 0.0;
    if (!entering) return refract(ray.dir, -hit.normal, ior);
#if defined(PRIM_HITS) || defined(PRIM_EXIT)
    vec3 d = refract(ray.dir, hit.normal, 1.0 / ior);
    if (d == vec3(0.0)) return d;
    vec3 o = ray.origin + hit.t * ray.dir;
    for (int i = 0; i < MAX_INTERNAL; ++i) {
        RHit e;                     // (the hit code's precision: common/real.glsl)
#ifdef PRIM_EXIT
        bool found = PRIM_EXIT(real_ray(Ray(o, d)), prim, e);
#else
        bool found = hits_exit(PRIM_HITS(real_ray(Ray(o, d)), prim), d, e);
#endif
        if (!found) break;          // no exit found (rounding at a grazing edge): keep the direction
        o += float_hit(e).t * d;
        vec3 out_dir = refract(d, -float_hit(e).normal, ior);
        if (out_dir != vec3(0.0)) {
            d = out_dir;
            break;
        }
        d = reflect(d, -float_hit(e).normal);  // total internal reflection
    }
    return normalize(d);
#else
    return ray.dir;
#endif
}
