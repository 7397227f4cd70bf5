// Building blocks of bounding areas (vertex stage). A bound vertex carries
// its clip position, with z inside the clip volume (the fragment writes its
// own depth), and its signed distance beyond the near plane, written to
// gl_ClipDistance[0]: the near plane clips a bounding area, the far plane
// does not (the ray casters bound t by far).
#include <common/camera.glsl>

// Bounds are float (the vertex stage): under PRECISE a pass draws the viewport instead.
#ifndef PRECISE

const float PI = 3.14159265358979;

struct BoundVertex {
    vec4 position;          // clip space
    float near_distance;    // view depth - near; < 0 is clipped away
};

BoundVertex bound_culled() {
    return BoundVertex(vec4(2.0, 2.0, 0.5, 1.0), -1.0);
}

// A point given in NDC (screen-space bounds).
BoundVertex bound_screen(vec2 ndc) {
    return BoundVertex(vec4(ndc, 0.5, 1.0), 1.0);
}

// A view-space point of a bounding polygon or face.
BoundVertex bound_at(vec3 p, Camera cam, mat4 clip_from_view) {
    vec4 c = clip_from_view * vec4(p, 1.0);
    c.z = 0.5 * c.w;
    return BoundVertex(c, -p.z - cam.near);
}

// Triangle-list vertex -> polygon corner, for a fan around corner 0.
int fan_corner(int vertex) {
    int k = vertex % 3;
    return k == 0 ? 0 : vertex / 3 + k;
}

// Triangle-list vertex (0..5) -> quad corner (0..3, counter-clockwise).
int quad_corner(int vertex) {
    int k = vertex % 6;
    return k < 3 ? k : (k == 3 ? 0 : k - 2);
}

vec2 quad_xy(int corner) {
    return vec2(corner == 1 || corner == 2 ? 1.0 : -1.0, corner >= 2 ? 1.0 : -1.0);
}

// An octagon (fan corner 0..7) that covers the whole viewport.
BoundVertex bound_full_screen_fan(int corner) {
    float a = float(corner) * PI / 4.0;
    return bound_screen(2.0 * vec2(cos(a), sin(a)));
}

// Whether a face with outward normal `n` through `point` is seen from its front.
bool faces_viewer(vec3 n, vec3 point) {
#ifdef ORTHOGRAPHIC
    return n.z > 0.0;
#else
    return dot(n, point) < 0.0;
#endif
}

// Corner `cur` of a convex polygon moved outward so each edge moves by `amount`.
vec3 polygon_push(vec3 prev, vec3 cur, vec3 next, float amount) {
    vec3 a = normalize(next - cur);
    vec3 b = normalize(prev - cur);
    float half_sine = 0.5 * length(a - b);      // sin of half the corner angle
    return cur - normalize(a + b) * amount / max(half_sine, 0.01);
}

// Two unit vectors completing unit n to a right-handed frame (= base.basis).
void plane_basis(vec3 n, out vec3 e1, out vec3 e2) {
    vec3 helper = abs(n.x) < 0.9 ? vec3(1.0, 0.0, 0.0) : vec3(0.0, 1.0, 0.0);
    e1 = normalize(cross(n, helper));
    e2 = cross(n, e1);
}

// Pixel coordinates (x right, y up, origin at the lower left) of a view-space point.
vec2 to_pixels(vec3 p, Camera cam) {
#ifdef ORTHOGRAPHIC
    vec2 ndc = p.xy / cam.half_extent;
#else
    vec2 ndc = p.xy / (-p.z * cam.half_extent);
#endif
    return (0.5 * ndc + 0.5) * cam.resolution;
}

vec2 pixels_to_ndc(vec2 px, Camera cam) {
    return 2.0 * px / cam.resolution - 1.0;
}

// One of the 36 vertices of a parallelepiped's faces (centre + sum of +-h[i]),
// or culled when its face is seen from the front: the back faces remain,
// which cover the solid's outline and, from inside, the whole screen. Each
// face is moved out by half a pixel (at its vertex), so the rasteriser's
// sub-pixel snapping cannot lose a covered pixel centre.
BoundVertex back_face_vertex(vec3 center, vec3 h[3], Camera cam, mat4 clip_from_view, int vertex) {
    int face = vertex / 6;
    int axis = face / 2;
    float side = face % 2 == 0 ? -1.0 : 1.0;
    vec2 q = quad_xy(quad_corner(vertex));
    int j = (axis + 1) % 3;
    int k = (axis + 2) % 3;
    vec3 n = cross(h[j], h[k]);
    n *= side * sign(dot(n, h[axis]));
    if (faces_viewer(n, center + side * h[axis])) return bound_culled();
    vec3 p = center + side * h[axis] + q.x * h[j] + q.y * h[k];
    float margin = half_pixel_at(cam, length(p));
    vec3 grown[3];
    for (int i = 0; i < 3; ++i) {       // slab i's half width w grows to w + margin
        vec3 ni = normalize(cross(h[(i + 1) % 3], h[(i + 2) % 3]));
        grown[i] = h[i] * (1.0 + margin / abs(dot(ni, h[i])));
    }
    return bound_at(center + side * grown[axis] + q.x * grown[j] + q.y * grown[k], cam, clip_from_view);
}
#endif
