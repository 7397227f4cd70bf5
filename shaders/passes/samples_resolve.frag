// The colour of a frame of SAMPLES_RESOLVED samples per pixel: the box filter
// over its samples, in linear space (before any sRGB encoding), into the
// frame's colour attachment (gpuobjects/gl/samples.py). Alpha, 1 per drawn
// sample and 0 per background one, becomes the pixel's coverage.
uniform sampler2DMS u_samples;

layout(location = 0) out vec4 f_color;

void main() {
    ivec2 px = ivec2(gl_FragCoord.xy);
    vec4 sum = vec4(0.0);
    for (int k = 0; k < SAMPLES_RESOLVED; ++k) sum += texelFetch(u_samples, px, k);
    f_color = sum / float(SAMPLES_RESOLVED);
}
