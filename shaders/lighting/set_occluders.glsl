// Sets as exact occluders (OCC_SETS: the number of objects; gpuobjects/gl/set_occluders.py):
// the members of the frame's sphere, cylinder and ellipsoid sets (a molecule's atoms and bonds)
// in one grid of cells, walked from the shaded point towards the light (Amanatides and Woo
// 1987), each listed member tested exactly by its kind's own routine (OCC_SETS_HAS_<KIND>: the
// kinds present; blocks_<kind>: whether a crossing lies in range, no Hits), the walk stopping at
// the first that the ray meets. Included by lighting/shadows.glsl under SHADOW_EXACT.
// Twin: gpuobjects/reference.py:light_visibility.
#ifdef OCC_SETS_HAS_SPHERES
#include <primitives/sphere.glsl>
#endif
#ifdef OCC_SETS_HAS_CYLINDERS
#include <primitives/cylinder.glsl>
#endif
#ifdef OCC_SETS_HAS_ELLIPSOIDS
#include <primitives/ellipsoids.glsl>
#endif

// (the same bindings as BINDINGS and DOUBLE_BINDING in gpuobjects/gl/set_occluders.py)
layout(std430, binding = 18) readonly buffer OccSetRows { vec4 occ_set_rows[]; };        // members' rows, from the grid's corner
#ifdef OCC_SETS_MIXED
layout(std430, binding = 19) readonly buffer OccSetCells { uvec4 occ_set_cells[]; };     // first entry, a count per kind
#define OCC_SET_COUNT(cell, kind) cell[1 + kind]
#else
layout(std430, binding = 19) readonly buffer OccSetCells { uvec2 occ_set_cells[]; };     // first entry, count
#define OCC_SET_COUNT(cell, kind) cell.y
#endif
layout(std430, binding = 20) readonly buffer OccSetEntries { uint occ_set_entries[]; };  // first row | kind << 30
#ifdef SHADOW_PRECISE
layout(std430, binding = 21) readonly buffer OccSetResiduals { vec4 occ_set_residuals[]; };  // float64 less them
#endif
uniform ivec3 u_occ_set_dims;                // cells along x, y, z
uniform vec3 u_occ_set_cell;                 // a cell's size
uniform int u_occ_set_ids[OCC_SETS];         // each object's id
uniform int u_occ_set_firsts[OCC_SETS + 1];  // the row its members begin at
#ifdef SHADOW_PRECISE
uniform dmat4 u_occ_set_from_view;           // this view's points to the grid's (a translation after the view's rotation)
#else
uniform mat4 u_occ_set_from_view;
#endif

// Row i of the members: in double under SHADOW_PRECISE (its float32 value and residual).
real4 occ_set_row(int i) {
#ifdef SHADOW_PRECISE
    return dvec4(occ_set_rows[i]) + dvec4(occ_set_residuals[i]);
#else
    return real4(occ_set_rows[i]);
#endif
}

// Whether the line of g passes within `radius` of `center`: a member's bounding sphere, the
// cheap test before its own (most members a cell lists are missed).
bool occ_set_near(RRay g, real3 center, real radius) {
    real3 f = g.origin - center;
    real3 v = f - dot(f, g.dir) * g.dir;
    return dot(v, v) <= radius * radius;
}

// Whether the member of kind `kind` whose rows begin at `at` meets g within range. Rows (the
// kinds' occluder_rows): a sphere's centre, radius; a cylinder's midpoint, radius and half
// axis, 1 if capped; an ellipsoid's columns of M, each with one coordinate of its centre.
bool occ_set_member_blocks(RRay g, uint kind, int at, real2 range) {
#ifdef OCC_SETS_HAS_SPHERES
    if (kind == 0u) {
        real4 s = occ_set_row(at);
        RHit h;
        return intersect_sphere(g, Sphere(s.xyz, s.w), range, h);
    }
#endif
#ifdef OCC_SETS_HAS_CYLINDERS
    if (kind == 1u) {
        real4 a = occ_set_row(at), b = occ_set_row(at + 1);
        real half_length = length(b.xyz);
        if (!occ_set_near(g, a.xyz, 1.0001 * (half_length + a.w))) return false;
        return blocks_cylinder(g, Cylinder(a.xyz, half_length, b.xyz / half_length, b.w != 0.0, a.w), range);
    }
#endif
#ifdef OCC_SETS_HAS_ELLIPSOIDS
    if (kind == 2u) {
        real4 m0 = occ_set_row(at), m1 = occ_set_row(at + 1), m2 = occ_set_row(at + 2);
        real reach = sqrt(max(dot(m0.xyz, m0.xyz), max(dot(m1.xyz, m1.xyz), dot(m2.xyz, m2.xyz))));
        if (!occ_set_near(g, real3(m0.w, m1.w, m2.w), 1.0001 * reach)) return false;
        Quadric e = ellipsoid_quadric(real3(m0.w, m1.w, m2.w), m0.xyz, m1.xyz, m2.xyz);
        real shift;                             // from the ray's point nearest the centre, as drawn
        RRay local = ray_near(g, e.anchor, shift);
        return blocks_ellipsoid(local, e, range - shift);
    }
#endif
    return false;
}

// Whether entry e, of kind `kind`, meets g: from own_start if it is a member of the receiver's
// own object (rows [own_lo, own_hi)), from other_start if not.
bool occ_set_entry_blocks(RRay g, uint kind, uint e, int own_lo, int own_hi, real own_start, real other_start,
                          real t_max) {
    int at = int(occ_set_entries[e] & 0x3FFFFFFFu);
    return occ_set_member_blocks(g, kind, at, real2(at >= own_lo && at < own_hi ? own_start : other_start, t_max));
}

// Whether the ray r (view space) meets a set's member within [start, t_max]: own_start against
// the members of the receiver's own object (u_object_id), other_start against the others.
bool occ_sets_block(RRay r, real own_start, real other_start, real t_max) {
    int own_lo = 0, own_hi = 0;
    for (int j = 0; j < OCC_SETS; ++j) {
        if (u_occ_set_ids[j] == u_object_id) {
            own_lo = u_occ_set_firsts[j];
            own_hi = u_occ_set_firsts[j + 1];
        }
    }
#ifdef SHADOW_PRECISE
    RRay g = RRay((u_occ_set_from_view * dvec4(r.origin, 1.0)).xyz, dmat3(u_occ_set_from_view) * r.dir);
#else
    RRay g = RRay(real3((u_occ_set_from_view * vec4(vec3(r.origin), 1.0)).xyz),
                  real3(mat3(u_occ_set_from_view) * vec3(r.dir)));
#endif
    // the walk, in float (a cell is far coarser than float's rounding of the point)
    vec3 o = vec3(g.origin);
    vec3 d = vec3(g.dir);
    d = vec3(abs(d.x) < 1e-20 ? 1e-20 : d.x, abs(d.y) < 1e-20 ? 1e-20 : d.y, abs(d.z) < 1e-20 ? 1e-20 : d.z);
    vec3 inv = 1.0 / d;
    vec3 size = vec3(u_occ_set_dims) * u_occ_set_cell;
    vec3 ta = -o * inv, tb = (size - o) * inv;
    vec3 tn = min(ta, tb), tf = max(ta, tb);
    float t0 = max(max(tn.x, tn.y), max(tn.z, 0.0));
    float t1 = min(min(tf.x, tf.y), min(tf.z, float(t_max)));
    if (t0 > t1) return false;
    ivec3 c = clamp(ivec3(floor((o + t0 * d) / u_occ_set_cell)), ivec3(0), u_occ_set_dims - 1);
    ivec3 step = ivec3(sign(d));
    vec3 next = (vec3(c + max(step, ivec3(0))) * u_occ_set_cell - o) * inv;   // where the ray leaves the cell per axis
    vec3 delta = abs(u_occ_set_cell * inv);
    int steps = u_occ_set_dims.x + u_occ_set_dims.y + u_occ_set_dims.z;
    for (int n = 0; n < steps; ++n) {
        // a cell's members kind by kind, so that a batch of rays tests one kind at a time (on
        // llvmpipe a branch whose lanes differ runs both sides: mixed kinds ran every routine)
#ifdef OCC_SETS_MIXED
        uvec4 cell = occ_set_cells[(c.z * u_occ_set_dims.y + c.y) * u_occ_set_dims.x + c.x];
#else
        uvec2 cell = occ_set_cells[(c.z * u_occ_set_dims.y + c.y) * u_occ_set_dims.x + c.x];
#endif
        uint e = cell.x;
#ifdef OCC_SETS_HAS_SPHERES
        for (uint end = e + OCC_SET_COUNT(cell, 0); e < end; ++e)
            if (occ_set_entry_blocks(g, 0u, e, own_lo, own_hi, own_start, other_start, t_max)) return true;
#endif
#ifdef OCC_SETS_HAS_CYLINDERS
        for (uint end = e + OCC_SET_COUNT(cell, 1); e < end; ++e)
            if (occ_set_entry_blocks(g, 1u, e, own_lo, own_hi, own_start, other_start, t_max)) return true;
#endif
#ifdef OCC_SETS_HAS_ELLIPSOIDS
        for (uint end = e + OCC_SET_COUNT(cell, 2); e < end; ++e)
            if (occ_set_entry_blocks(g, 2u, e, own_lo, own_hi, own_start, other_start, t_max)) return true;
#endif
        float t = min(next.x, min(next.y, next.z));
        if (t > t1) break;
        if (next.x == t) {
            c.x += step.x;
            next.x += delta.x;
        } else if (next.y == t) {
            c.y += step.y;
            next.y += delta.y;
        } else {
            c.z += step.z;
            next.z += delta.z;
        }
        if (any(lessThan(c, ivec3(0))) || any(greaterThanEqual(c, u_occ_set_dims))) break;
    }
    return false;
}
