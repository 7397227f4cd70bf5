// The floor probe's compute pass (gpuobjects/gl/floor.py): one atomic per
// pixel into a cleared buffer of one word per pixel, as the splat path's
// depth pass keeps the nearest depth (passes/spheres_splat.comp). Each word
// ends as its pixel's index + 1.
layout(local_size_x = 64) in;

layout(std430, binding = 1) buffer Words { uint words[]; };

uniform uint u_pixels;

void main() {
    uint p = gl_GlobalInvocationID.x;
    if (p >= u_pixels) return;
    atomicMax(words[p], p + 1u);
}
