// Triangle: the watertight test of Woop, Benthin and Wald (JCGT 2013);
// twin watertight_triangle in gpuobjects/primitives/planar.py.
// Bound: the triangle, each edge moved out by half a pixel (the paper's
// "one pixel wider triangle").
#include <common/primitive.glsl>
#include <common/bounds.glsl>

struct Triangle {
    vec3 v0;            // view space, counter-clockwise seen from the normal's side
    vec3 v1;
    vec3 v2;
};

Triangle unpack_triangle(vec4 p[PRIM_VEC4S]) {
    return Triangle(p[0].xyz, p[1].xyz, p[2].xyz);
}

bool intersect_triangle(Ray r, Triangle tri, vec2 t_range, out Hit h) {
    h = Hit(0.0, normalize(cross(tri.v1 - tri.v0, tri.v2 - tri.v0)));
    vec3 d = r.dir;
    vec3 ad = abs(d);
    int kz = (ad.x >= ad.y && ad.x >= ad.z) ? 0 : (ad.y >= ad.z ? 1 : 2);
    int kx = (kz + 1) % 3;
    int ky = (kx + 1) % 3;
    if (d[kz] < 0.0) {
        int tmp = kx;
        kx = ky;
        ky = tmp;
    }
    float sx = d[kx] / d[kz];
    float sy = d[ky] / d[kz];
    float sz = 1.0 / d[kz];
    vec3 a = tri.v0 - r.origin;
    vec3 b = tri.v1 - r.origin;
    vec3 c = tri.v2 - r.origin;
    float ax = a[kx] - sx * a[kz], ay = a[ky] - sy * a[kz];
    float bx = b[kx] - sx * b[kz], by = b[ky] - sy * b[kz];
    float cx = c[kx] - sx * c[kz], cy = c[ky] - sy * c[kz];
    float u = cx * by - cy * bx;
    float v = ax * cy - ay * cx;
    float w = bx * ay - by * ax;
    if ((u < 0.0 || v < 0.0 || w < 0.0) && (u > 0.0 || v > 0.0 || w > 0.0)) return false;
    float det = u + v + w;
    if (det == 0.0) return false;
    float t = (u * sz * a[kz] + v * sz * b[kz] + w * sz * c[kz]) / det;
    if (t < t_range.x || t > t_range.y) return false;
    h.t = t;
    return true;
}

BoundVertex triangle_bound_vertex(Triangle tri, Camera cam, mat4 clip_from_view, int vertex) {
    vec3 v[3] = vec3[3](tri.v0, tri.v1, tri.v2);
    int i = vertex % 3;
    vec3 cur = v[i];
    vec3 p = polygon_push(v[(i + 2) % 3], cur, v[(i + 1) % 3], half_pixel_at(cam, length(cur)));
    return bound_at(p, cam, clip_from_view);
}
