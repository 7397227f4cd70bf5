// A mesh's triangles clipped, in double, to a guard band just beyond the view (MESH_CLIP:
// gpuobjects/gl/passes.py MeshPass, where a frame makes its triangles far wider than the
// view). Rasterised whole, a triangle 1e8 pixels across loses pixels in llvmpipe (its clipping
// and fixed-point setup in float): zoomed 1e7 times, a floor's two triangles covered half the
// view. Clipped here against |x|, |y| <= MESH_GUARD w (Sutherland-Hodgman in homogeneous clip
// space, which also drops what lies behind the eye), every vertex the rasteriser sees lies
// within a few views; the pixels inside the view are the triangle's, its edges where they
// were, and each new vertex's attributes are the triangle's at that point (clip space is
// linear in object space, so one weight serves both). Near and far clip as before.
#include <common/camera.glsl>

layout(triangles) in;
layout(triangle_strip, max_vertices = 15) out;     // a triangle cut by 4 planes: 7 corners, 5 triangles

in vec3 vs_position[];
in vec3 vs_normal[];
in dvec4 vs_clip[];

out vec3 v_position;
out vec3 v_normal;

const double MESH_GUARD = 4.0;
#define MESH_CORNERS 9

// Signed distance of clip point c inside plane k (0..3: x <= g w, -x <= g w, y <= g w, -y <= g w).
double inside_plane(int k, dvec4 c) {
    double a = k < 2 ? c.x : c.y;
    return MESH_GUARD * c.w - ((k & 1) == 0 ? a : -a);
}

void emit(dvec3 w, dvec4 c) {
    gl_Position = vec4(c);
    v_position = float(w.x) * vs_position[0] + float(w.y) * vs_position[1] + float(w.z) * vs_position[2];
    v_normal = float(w.x) * vs_normal[0] + float(w.y) * vs_normal[1] + float(w.z) * vs_normal[2];
    gl_ClipDistance[0] = float(w.x) * gl_in[0].gl_ClipDistance[0] + float(w.y) * gl_in[1].gl_ClipDistance[0]
                       + float(w.z) * gl_in[2].gl_ClipDistance[0];
    gl_PrimitiveID = gl_PrimitiveIDIn;          // Mesh.face_planes is read by it (SHADOW_PRECISE)
    EmitVertex();
}

void main() {
    dvec3 w[MESH_CORNERS];      // each corner of the polygon: its weights of the triangle's vertices,
    dvec4 c[MESH_CORNERS];      // and its clip position
    w[0] = dvec3(1.0, 0.0, 0.0);
    w[1] = dvec3(0.0, 1.0, 0.0);
    w[2] = dvec3(0.0, 0.0, 1.0);
    for (int i = 0; i < 3; ++i) c[i] = vs_clip[i];
    int n = 3;
    for (int k = 0; k < 4; ++k) {
        dvec3 w2[MESH_CORNERS];
        dvec4 c2[MESH_CORNERS];
        int m = 0;
        for (int i = 0; i < n; ++i) {
            int j = i + 1 == n ? 0 : i + 1;
            double di = inside_plane(k, c[i]);
            double dj = inside_plane(k, c[j]);
            if (di >= 0.0) {
                w2[m] = w[i];
                c2[m] = c[i];
                ++m;
            }
            if ((di >= 0.0) != (dj >= 0.0)) {
                double t = di / (di - dj);
                w2[m] = w[i] + t * (w[j] - w[i]);
                c2[m] = c[i] + t * (c[j] - c[i]);
                ++m;
            }
        }
        n = m;
        if (n < 3) return;
        for (int i = 0; i < n; ++i) {
            w[i] = w2[i];
            c[i] = c2[i];
        }
    }
    for (int i = 1; i + 1 < n; ++i) {           // the polygon as a fan, one triangle at a time
        emit(w[0], c[0]);
        emit(w[i], c[i]);
        emit(w[i + 1], c[i + 1]);
        EndPrimitive();
    }
}
