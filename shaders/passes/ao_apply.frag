// The occlusion (passes/ao.frag) averaged over the 4 x 4 pixels about each (the interleaved
// rotations' period), among those of the same object, then the colour multiplied by
// 1 - intensity * occlusion (blend: destination times source), gpuobjects/gl/ambient.py.
uniform sampler2D u_occlusion;
uniform isampler2D u_object;
uniform float u_ao_intensity;

layout(location = 0) out vec4 f_color;

void main() {
    ivec2 px = ivec2(gl_FragCoord.xy);
    int id = texelFetch(u_object, px, 0).r;
    if (id == 0) {
        f_color = vec4(1.0);
        return;
    }
    ivec2 size = textureSize(u_occlusion, 0);
    float sum = 0.0;
    float count = 0.0;
    for (int j = -2; j < 2; ++j) {
        for (int i = -2; i < 2; ++i) {
            ivec2 q = clamp(px + ivec2(i, j), ivec2(0), size - 1);
            if (texelFetch(u_object, q, 0).r != id) continue;
            sum += texelFetch(u_occlusion, q, 0).r;
            count += 1.0;
        }
    }
    float ao = sum / max(count, 1.0);
    f_color = vec4(vec3(1.0 - u_ao_intensity * ao), 1.0);
}
