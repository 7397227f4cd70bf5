// CSG objects as exact shadows' occluders (docs/shadows.md): whether a shadow ray's segment
// meets the solid, from the rows of gpuobjects/primitives/csg.py:Csg.occluder_rows, packed one
// object after another in u_occluder_csg (generated/shadow_uniforms.glsl; object j's first row
// at u_occluder_csg_at[j]): a header (leaves, codes, merge window; the box's centre and axes),
// per leaf its type id and its parameters (OCC_CSG_LEAF_ROWS rows), then its postfix program,
// four codes a row. A segment that misses the box ends there. The leaves' kinds are dispatched
// on their type id, a value every lane shares, so each runs its own kind's code alone; the
// kinds present are the frame's (OCC_CSG_FOR_EACH_KIND, generated/occluders.glsl). The walk is
// csg/csg.glsl's csg_first reduced to its question: the solid holds the segment's start, or the
// tree's inside state changes at a group of crossings (those within the merge window of its
// first) in the segment. Twin: Csg.first_hit from the segment's start
// (gpuobjects/reference.py:light_visibility).
#include <common/primitive.glsl>
#include <csg/postfix.glsl>

#define OCC_CSG_CROSSINGS (MAX_HITS * OCC_CSG_MAX_LEAVES)

// The tree's inside state for the leaves' inside bits: its postfix program (csg/postfix.glsl).
bool occluder_csg_inside(int codes_at, int codes, uint state) {
    uint stack = 0u;
    for (int j = 0; j < codes; ++j)
        stack = csg_postfix_step(stack, int(u_occluder_csg[codes_at + j / 4][j % 4]), state);
    return (stack & 1u) != 0u;
}

#define OCC_CSG_LEAF(ID, HITS, UNPACK, ROWS) \
    if (type == ID) { \
        real4 q[PRIM_VEC4S]; \
        for (int i = 0; i < ROWS; ++i) q[i] = real4(u_occluder_csg[row + 1 + i]); \
        hs = HITS(r, UNPACK(q)); \
    }

bool occluder_csg_blocks(int j, RRay r, real2 range) {
    int at = u_occluder_csg_at[j];
    // the segment clipped to the tree's box first: most shadow rays pass it by
    real3 q0 = r.origin - real3(u_occluder_csg[at + 1].xyz);
    real2 seg = range;
    for (int i = 0; i < 3; ++i) {
        real4 axis = real4(u_occluder_csg[at + 2 + i]);
        real o = dot(q0, axis.xyz), d = dot(r.dir, axis.xyz);
        if (d == 0.0) {
            if (abs(o) > axis.w) return false;
        } else {
            real ta = (-axis.w - o) / d, tb = (axis.w - o) / d;
            seg = real2(max(seg.x, min(ta, tb)), min(seg.y, max(ta, tb)));
        }
    }
    if (seg.x > seg.y) return false;
    int leaves = int(u_occluder_csg[at].x);
    int codes = int(u_occluder_csg[at].y);
    real merge = real(u_occluder_csg[at].z);
    real ts[OCC_CSG_CROSSINGS];
    int ids[OCC_CSG_CROSSINGS];
    int n = 0;
    uint state = 0u;
    for (int l = 0; l < leaves; ++l) {
        int row = at + OCC_CSG_HEAD_ROWS + l * OCC_CSG_LEAF_ROWS;
        int type = int(u_occluder_csg[row].x);
        Hits hs = no_hits();
        OCC_CSG_FOR_EACH_KIND(OCC_CSG_LEAF)
        for (int k = 0; k < MAX_HITS; ++k) {
            if (k >= hs.count) break;
            real t = hs.t[k];
            if (t < range.x) {
                state ^= 1u << uint(l);
            } else if (t <= range.y) {
                int i = n;
                while (i > 0 && ts[i - 1] > t) {
                    ts[i] = ts[i - 1];
                    ids[i] = ids[i - 1];
                    --i;
                }
                ts[i] = t;
                ids[i] = l;
                ++n;
            }
        }
    }
    int codes_at = at + OCC_CSG_HEAD_ROWS + leaves * OCC_CSG_LEAF_ROWS;
    if (occluder_csg_inside(codes_at, codes, state)) return true;      // the start inside the solid
    uint after = state;
    real window = -T_INF;
    bool open = false;
    for (int k = 0; k <= OCC_CSG_CROSSINGS; ++k) {
        real t = k < n ? ts[min(k, OCC_CSG_CROSSINGS - 1)] : T_INF;
        if (open && t > window) {
            if (occluder_csg_inside(codes_at, codes, after)) return true;     // outside, then in
            open = false;
        }
        if (k >= n) break;
        if (!open) {
            open = true;
            window = t + merge;
        }
        after ^= 1u << uint(ids[k]);
    }
    return false;
}
