// CSG evaluation per ray, twin: gpuobjects/primitives/csg.py (Csg.walk).
// Needs CSG_LEAVES and CSG_NODES, a CSG_HAS_<TYPE> define for each leaf type
// present, and those primitives' chunks included before this one; the loop
// over leaf kinds is generated from the registry (generated/csg_leaves.glsl,
// gpuobjects/primitives/generated.py), the row layout's constants too
// (CSG_ROW, CSG_PARAMS_AT, PRIM_VEC4S: generated/constants.glsl).
//
// The uniform buffer CsgData holds one row of CSG_ROW vec4 per leaf (0: type id,
// flat-form sign; 1, 2: material; from CSG_PARAMS_AT: the leaf's PRIM_VEC4S parameters in
// view space), then the postfix program, four codes per vec4: a code below
// 32 pushes that leaf's inside bit, 32/33/34 combine the top two
// (union/intersection/difference); then, under CSG_MASKS (the number of
// operations), the mask program (mask_program in csg_tree.py): a word whose bit j
// marks operation j an intersection, then one vec4 of uint bits per
// operation: its positive operands' leaf and operation masks, its negative
// ones'. A uniform buffer (GL 3.1 core, 16 KB guaranteed: 32 leaves take
// 8 KB) measured as fast as a texture here.
#include <common/primitive.glsl>
#include <lighting/surface.glsl>
#include <csg/postfix.glsl>

#define CSG_CROSSINGS (MAX_HITS * CSG_LEAVES)
uniform float u_csg_merge;          // Csg.merge_window: crossings this close are one event

#define CSG_CODE_ROWS ((CSG_NODES + 4 * CSG_ROW - 1) / (4 * CSG_ROW))
#ifdef CSG_MASKS
#define CSG_MASKS_AT (CSG_ROW * (CSG_LEAVES + CSG_CODE_ROWS))
#define CSG_MASK_ROWS ((CSG_MASKS + CSG_ROW) / CSG_ROW)
#else
#define CSG_MASK_ROWS 0
#endif
#define CSG_VEC4S (CSG_ROW * (CSG_LEAVES + CSG_CODE_ROWS + CSG_MASK_ROWS))
layout(std140) uniform CsgData {
    vec4 csg_data[CSG_VEC4S];
};

struct Csg {
    int codes[CSG_NODES];
};

vec4 csg_texel(int x, int y) {
    return csg_data[y * CSG_ROW + x];
}

Csg load_csg() {
    Csg c;
    for (int j = 0; j < CSG_NODES; ++j) {
        vec4 v = csg_texel((j / 4) % CSG_ROW, CSG_LEAVES + j / (4 * CSG_ROW));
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

// A leaf's parameters, the first ``rows`` of them (its kind's layout's, generated/csg_leaves.glsl:
// the others are never read); under PRECISE from CsgDataD, the same rows in double.
#ifdef PRECISE
layout(std140) uniform CsgDataD {
    dvec4 csg_data_d[CSG_ROW * CSG_LEAVES];     // the leaves' rows only
};

dvec4[PRIM_VEC4S] csg_params(int leaf, int rows) {
    dvec4 p[PRIM_VEC4S];
    for (int i = 0; i < rows; ++i) p[i] = csg_data_d[leaf * CSG_ROW + CSG_PARAMS_AT + i];
    return p;
}
#else
vec4[PRIM_VEC4S] csg_params(int leaf, int rows) {
    vec4 p[PRIM_VEC4S];
    for (int i = 0; i < rows; ++i) p[i] = csg_texel(CSG_PARAMS_AT + i, leaf);
    return p;
}
#endif

#include <generated/csg_leaves.glsl>

// The crossings of one leaf (once per visible pixel, for its normal).
#define CSG_LEAF_HITS(BEGIN, END, HITS, UNPACK, ROWS) \
    if (leaf >= BEGIN && leaf < END) return HITS(r, UNPACK(csg_params(leaf, ROWS)));

Hits csg_leaf_hits(int leaf, RRay r) {
    CSG_FOR_EACH_TYPE(CSG_LEAF_HITS)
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

// The tree's inside state for the leaves' inside bits: a few bit tests per
// operation (CSG_MASKS; two for a union of 20 leaves minus one), or, for a
// tree of more than 32 operations, the postfix program on a stack of bits
// (a step per leaf and per binary fold: 41 for that same tree).
bool csg_tree(Csg c, uint state) {
#ifdef CSG_MASKS
    uint every = floatBitsToUint(csg_data[CSG_MASKS_AT].x);
    uint results = 0u;
    for (int j = 0; j < CSG_MASKS; ++j) {
        uvec4 m = floatBitsToUint(csg_data[CSG_MASKS_AT + 1 + j]);
        bool pos = ((every >> uint(j)) & 1u) != 0u ? (state & m.x) == m.x && (results & m.y) == m.y
                                                    : ((state & m.x) | (results & m.y)) != 0u;
        bool inside = pos && ((state & m.z) | (results & m.w)) == 0u;
        results |= uint(inside) << uint(j);
    }
    return ((results >> uint(CSG_MASKS - 1)) & 1u) != 0u;
#else
    uint stack = 0u;
    for (int j = 0; j < CSG_NODES; ++j) stack = csg_postfix_step(stack, c.codes[j], state);
    return (stack & 1u) != 0u;
#endif
}

// The first crossing of the solid's boundary along r with t in t_range
// (exit_only: only where the ray leaves the solid); its outward normal and
// the leaf whose surface it is.
bool csg_first(RRay r, Csg c, real2 t_range, bool exit_only, out RHit h, out int leaf) {
    h = RHit(0.0, real3(0.0));
    leaf = -1;
    real ts[CSG_CROSSINGS];
    int ids[CSG_CROSSINGS];
    int n = 0;
    uint state = 0u;
#define CSG_GATHER(BEGIN, END, HITS, UNPACK, ROWS) \
    for (int l = BEGIN; l < END; ++l) { \
        Hits hs = HITS(r, UNPACK(csg_params(l, ROWS))); \
        for (int k = 0; k < MAX_HITS; ++k) { \
            if (k >= hs.count) break; \
            real t = hs.t[k]; \
            if (t < t_range.x) { \
                state ^= 1u << uint(l); \
            } else if (t <= t_range.y) { \
                int i = n; \
                while (i > 0 && ts[i - 1] > t) { \
                    ts[i] = ts[i - 1]; \
                    ids[i] = ids[i - 1]; \
                    --i; \
                } \
                ts[i] = t; \
                ids[i] = l * MAX_HITS + k; \
                ++n; \
            } \
        } \
    }
    CSG_FOR_EACH_TYPE(CSG_GATHER)
#ifdef CSG_FLAT
    uint negative = csg_negative_mask();
#define CSG_INSIDE(s) (((s) & ~negative) != 0u && ((s) & negative) == 0u)
#else
#define CSG_INSIDE(s) csg_tree(c, s)
#endif
    bool inside = CSG_INSIDE(state);
    // The walk visits the sorted crossings with one index for all SIMD
    // lanes; a group of near-equal crossings is closed (and judged) at the
    // first crossing beyond its window.
    uint after = state;
    real window = -T_INF;
    int first = -1;                     // the open group is [first, end)
    int end = -1;
    for (int j = 0; j <= CSG_CROSSINGS; ++j) {
        real t = j < n ? ts[min(j, CSG_CROSSINGS - 1)] : T_INF;
        if (first >= 0 && t > window) {
            bool inside_after = CSG_INSIDE(after);
            if (inside_after != inside && (!exit_only || inside)) {
                end = j;
                break;
            }
            state = after;
            inside = inside_after;
            first = -1;
        }
        if (j >= n) break;
        if (first < 0) {
            first = j;
            window = t + u_csg_merge;
        }
        after ^= 1u << uint(ids[j] / MAX_HITS);
    }
    if (end < 0) return false;
    // The surface is, of the group's crossings whose leaf alone changes the
    // state, the one of the lowest leaf (not the nearest: coplanar faces
    // round to a different order in float32 and float64); else the group's
    // lowest leaf.
    int pick = -1;
    int fallback = -1;
    // The group's range differs per lane but is short (one crossing, or a few
    // coplanar ones); a loop over all CSG_CROSSINGS judged them all masked.
    for (int j = first; j < end; ++j) {
        if (fallback < 0 || ids[j] < ids[fallback]) fallback = j;
        if (CSG_INSIDE(state ^ (1u << uint(ids[j] / MAX_HITS))) != inside && (pick < 0 || ids[j] < ids[pick])) {
            pick = j;
        }
    }
    if (pick < 0) pick = fallback;
    leaf = ids[pick] / MAX_HITS;
    Hits hs = csg_leaf_hits(leaf, r);
    real3 n_leaf = hs.n[ids[pick] % MAX_HITS];
    bool leaf_entering = dot(n_leaf, r.dir) < 0.0;
    h = RHit(ts[pick], leaf_entering == !inside ? n_leaf : -n_leaf);
    return true;
}

// Where a ray inside the solid leaves it (refraction's exit, PRIM_EXIT).
bool csg_exit(RRay r, Csg c, out RHit h) {
    int leaf;
    return csg_first(r, c, real2(0.0, T_INF), true, h, leaf);
}
