// One triangle covering the viewport (the environment behind everything).
void main() {
    vec2 xy = vec2(float((gl_VertexID & 1) << 2), float((gl_VertexID & 2) << 1)) - 1.0;
    gl_Position = vec4(xy, 0.0, 1.0);
    gl_ClipDistance[0] = 1.0;       // the near clip plane is enabled for every pass
}
