// Tetrahedron: four half-spaces, the latest entry and earliest exit; twin
// Tetrahedron in gpuobjects/primitives/polytope.py. Bound: the back faces.
#include <common/primitive.glsl>
#include <common/bounds.glsl>

struct Tetrahedron {
    vec3 vertex[4];     // view space, positively oriented
    vec4 plane[4];      // outward unit normal, offset: inside where dot(n, x) <= w
    vec3 incenter;      // centre of the inscribed sphere (for the bound's margin)
    float inradius;
};

Tetrahedron unpack_tetrahedron(vec4 p[PRIM_VEC4S]) {
    return Tetrahedron(vec3[4](p[0].xyz, p[1].xyz, p[2].xyz, p[3].xyz), vec4[4](p[4], p[5], p[6], p[7]),
                       vec3(p[0].w, p[1].w, p[2].w), p[3].w);
}

Hits hits_tetrahedron(Ray r, Tetrahedron q) {
    Hits hs = no_hits();
    vec2 span = vec2(-T_INF, T_INF);
    vec3 n0 = vec3(0.0), n1 = vec3(0.0);
    for (int i = 0; i < 4; ++i) {
        vec3 n = q.plane[i].xyz;
        float num = q.plane[i].w - dot(n, r.origin);
        float den = dot(n, r.dir);
        if (den == 0.0) {
            if (num < 0.0) return hs;
            continue;
        }
        float t = num / den;
        if (den < 0.0 && t > span.x) {
            span.x = t;
            n0 = n;
        }
        if (den > 0.0 && t < span.y) {
            span.y = t;
            n1 = n;
        }
    }
    if (span.x <= span.y) {
        hits_add(hs, span.x, n0);
        hits_add(hs, span.y, n1);
    }
    return hs;
}

bool intersect_tetrahedron(Ray r, Tetrahedron q, vec2 t_range, out Hit h) {
    return hits_first(hits_tetrahedron(r, q), t_range, h);
}

int spans_tetrahedron(Ray r, Tetrahedron q, out Span s[2]) {
    return hits_spans(hits_tetrahedron(r, q), s);
}

// Faces as in Tetrahedron.FACES: face i is opposite vertex i. Scaling about
// the incentre by 1 + m / inradius moves every face out by m (half a pixel).
BoundVertex tetrahedron_bound_vertex(Tetrahedron q, Camera cam, mat4 clip_from_view, int vertex) {
    const int faces[12] = int[12](1, 2, 3, 0, 3, 2, 0, 1, 3, 0, 2, 1);
    int face = vertex / 3;
    vec3 corner = q.vertex[faces[face * 3]];
    if (faces_viewer(q.plane[face].xyz, corner)) return bound_culled();
    vec3 p = q.vertex[faces[vertex]];
    float margin = half_pixel_at(cam, length(p));
    return bound_at(q.incenter + (p - q.incenter) * (1.0 + margin / q.inradius), cam, clip_from_view);
}
