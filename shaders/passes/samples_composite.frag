// A frame of SAMPLES_RESOLVED samples per pixel composited over a plate (an
// RGBA + Z image of another renderer, gpuobjects/composite.py): per sample,
// the GPU Object's colour where it is nearer than the plate's depth, else the
// plate's; then the box filter over the samples. A pixel no sample of ours
// wins keeps the plate's colour bit for bit; a tie keeps the plate.
uniform sampler2DMS u_samples;          // the frame's colour per sample
uniform sampler2DMS u_sample_depth;     // its window depth per sample
uniform sampler2D u_plate;              // linear RGBA
uniform sampler2D u_plate_depth;        // window depth in this frame's mapping; u_depth_clear: empty
uniform float u_depth_clear;

layout(location = 0) out vec4 f_color;

#ifdef DEPTH_FORWARD
#define NEARER(a, b) ((a) < (b))
#else
#define NEARER(a, b) ((a) > (b))
#endif

void main() {
    ivec2 px = ivec2(gl_FragCoord.xy);
    vec4 plate = texelFetch(u_plate, px, 0);
    float plate_z = texelFetch(u_plate_depth, px, 0).r;
    vec4 sum = vec4(0.0);
    int ours = 0;
    for (int k = 0; k < SAMPLES_RESOLVED; ++k) {
        float z = texelFetch(u_sample_depth, px, k).r;
        if (z != u_depth_clear && NEARER(z, plate_z)) {
            sum += texelFetch(u_samples, px, k);
            ours += 1;
        } else {
            sum += plate;
        }
    }
    f_color = ours == 0 ? plate : sum / float(SAMPLES_RESOLVED);
}
