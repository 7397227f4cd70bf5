// One triangle covering the viewer's window (gpuobjects/viewer.py shows each
// frame's sRGB picture through it, texel for texel).
void main() {
    vec2 xy = vec2(float((gl_VertexID & 1) << 2), float((gl_VertexID & 2) << 1)) - 1.0;
    gl_Position = vec4(xy, 0.0, 1.0);
    gl_ClipDistance[0] = 1.0;       // the renderer leaves the near clip plane enabled
}
