// CSG evaluation per ray, twin: gpuobjects/primitives/csg.py (Csg.walk).
// Needs CSG_LEAVES and CSG_NODES, a CSG_HAS_<TYPE> define for each leaf type
// present, and those primitives' chunks included before this one.
//
// u_csg holds one row per leaf (texel 0: type id, flat-form sign; 1, 2:
// material; 3..14: the leaf's PRIM_VEC4S parameters in view space), then the
// postfix program, four codes per texel: a code below 32 pushes that
// leaf's inside bit, 32/33/34 combine the top two (union/intersection/difference).
#include <common/primitive.glsl>
#include <lighting/surface.glsl>

#define CSG_PARAMS_AT 3
#define CSG_CROSSINGS (MAX_HITS * CSG_LEAVES)
const float CSG_MERGE = 1.0e-5;     // = MERGE_REL: crossings this close (relative) are one event

uniform sampler2D u_csg;

struct Csg {
    int codes[CSG_NODES];
};

vec4 csg_texel(int x, int y) {
    return texelFetch(u_csg, ivec2(x, y), 0);
}

Csg load_csg() {
    Csg c;
    for (int j = 0; j < CSG_NODES; ++j) {
        vec4 v = csg_texel((j / 4) % 16, CSG_LEAVES + j / 64);
        int lane = j % 4;
        c.codes[j] = int(lane == 0 ? v.x : lane == 1 ? v.y : lane == 2 ? v.z : v.w);
    }
    return c;
}

Material csg_leaf_material(int leaf) {
    vec4 a = csg_texel(1, leaf);
    vec4 b = csg_texel(2, leaf);
    return Material(a.rgb, a.w, b.x, b.y, b.z, b.w);
}

Hits csg_leaf_hits(int leaf, Ray r) {
    int type = int(csg_texel(0, leaf).x);
    vec4 p[PRIM_VEC4S];
    for (int i = 0; i < PRIM_VEC4S; ++i) p[i] = csg_texel(CSG_PARAMS_AT + i, leaf);
#ifdef CSG_HAS_SPHERE
    if (type == 1) return hits_sphere(r, unpack_sphere(p));
#endif
#ifdef CSG_HAS_QUADRIC
    if (type == 2) return hits_quadric(r, unpack_quadric(p));
#endif
#ifdef CSG_HAS_CYLINDER
    if (type == 3) return hits_cylinder(r, unpack_cylinder(p));
#endif
#ifdef CSG_HAS_CONE
    if (type == 4) return hits_cone(r, unpack_cone(p));
#endif
#ifdef CSG_HAS_BOX
    if (type == 5) return hits_box(r, unpack_box(p));
#endif
#ifdef CSG_HAS_PARALLELEPIPED
    if (type == 6) return hits_parallelepiped(r, unpack_parallelepiped(p));
#endif
#ifdef CSG_HAS_TETRAHEDRON
    if (type == 7) return hits_tetrahedron(r, unpack_tetrahedron(p));
#endif
    return no_hits();
}

#ifdef CSG_FLAT
// The paper's Algorithm 4: inside where the positive counter is above zero
// and the negative one is zero. The counters are kept as the leaves' bits.
uint csg_negative_mask() {
    uint m = 0u;
    for (int l = 0; l < CSG_LEAVES; ++l) {
        if (csg_texel(0, l).y < 0.0) m |= 1u << uint(l);
    }
    return m;
}
#endif

// The tree's inside state for the leaves' inside bits (postfix, a stack of bits).
bool csg_tree(Csg c, uint state) {
    uint stack = 0u;
    for (int j = 0; j < CSG_NODES; ++j) {
        int code = c.codes[j];
        if (code < 32) {
            stack = (stack << 1) | ((state >> uint(code)) & 1u);
        } else {
            uint a = stack & 1u;
            uint b = (stack >> 1) & 1u;
            stack >>= 2;
            uint v = code == 32 ? (a | b) : code == 33 ? (a & b) : (b & (a ^ 1u));
            stack = (stack << 1) | v;
        }
    }
    return (stack & 1u) != 0u;
}

// The first crossing of the solid's boundary along r with t in t_range
// (exit_only: only where the ray leaves the solid); its outward normal and
// the leaf whose surface it is.
bool csg_first(Ray r, Csg c, vec2 t_range, bool exit_only, out Hit h, out int leaf) {
    h = Hit(0.0, vec3(0.0));
    leaf = -1;
    float ts[CSG_CROSSINGS];
    int ids[CSG_CROSSINGS];
    int n = 0;
    uint state = 0u;
    for (int l = 0; l < CSG_LEAVES; ++l) {
        Hits hs = csg_leaf_hits(l, r);
        for (int k = 0; k < MAX_HITS; ++k) {
            if (k >= hs.count) break;
            float t = hs.t[k];
            if (t < t_range.x) {
                state ^= 1u << uint(l);
            } else if (t <= t_range.y) {
                int i = n;
                while (i > 0 && ts[i - 1] > t) {
                    ts[i] = ts[i - 1];
                    ids[i] = ids[i - 1];
                    --i;
                }
                ts[i] = t;
                ids[i] = l * MAX_HITS + k;
                ++n;
            }
        }
    }
#ifdef CSG_FLAT
    uint negative = csg_negative_mask();
#define CSG_INSIDE(s) (((s) & ~negative) != 0u && ((s) & negative) == 0u)
#else
#define CSG_INSIDE(s) csg_tree(c, s)
#endif
    bool inside = CSG_INSIDE(state);
    int j = 0;
    while (j < n) {
        float window = ts[j] + CSG_MERGE * abs(ts[j]);
        uint after = state;
        int g = j;
        while (g < n && ts[g] <= window) {
            after ^= 1u << uint(ids[g] / MAX_HITS);
            ++g;
        }
        bool inside_after = CSG_INSIDE(after);
        if (inside_after != inside && (!exit_only || inside)) {
            int pick = j;
            for (int q = j; q < g; ++q) {
                if (CSG_INSIDE(state ^ (1u << uint(ids[q] / MAX_HITS))) != inside) {
                    pick = q;
                    break;
                }
            }
            leaf = ids[pick] / MAX_HITS;
            Hits hs = csg_leaf_hits(leaf, r);
            vec3 n_leaf = hs.n[ids[pick] % MAX_HITS];
            bool leaf_entering = dot(n_leaf, r.dir) < 0.0;
            h = Hit(ts[pick], leaf_entering == !inside ? n_leaf : -n_leaf);
            return true;
        }
        state = after;
        inside = inside_after;
        j = g;
    }
    return false;
}

// Where a ray inside the solid leaves it (refraction's exit, PRIM_EXIT).
bool csg_exit(Ray r, Csg c, out Hit h) {
    int leaf;
    return csg_first(r, c, vec2(0.0, T_INF), true, h, leaf);
}
