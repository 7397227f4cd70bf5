// The farthest window depth in each 8 x 8 tile of the splat path's depth
// buffer (passes/spheres_splat.comp culls hidden spheres against it). An
// empty pixel holds the cleared value, the farthest of all, so a tile with
// any hole culls nothing.
#include <common/camera.glsl>
#include <common/uniforms.glsl>

layout(local_size_x = 8, local_size_y = 8) in;

layout(std430, binding = 1) readonly buffer Depth { uint depth_bits[]; };
layout(std430, binding = 6) buffer Tiles { uint tile_far[]; };

uniform int u_tiles_x;

void main() {
    Camera cam = scene_camera();
    ivec2 tile = ivec2(gl_GlobalInvocationID.xy);
    ivec2 size = ivec2(cam.resolution);
    if (tile.x * 8 >= size.x || tile.y * 8 >= size.y) return;
#ifdef DEPTH_FORWARD
    uint far_bits = 0u;
#else
    uint far_bits = 0xffffffffu;
#endif
    for (int y = tile.y * 8; y < min(tile.y * 8 + 8, size.y); ++y) {
        for (int x = tile.x * 8; x < min(tile.x * 8 + 8, size.x); ++x) {
            uint b = depth_bits[y * size.x + x];
#ifdef DEPTH_FORWARD
            far_bits = max(far_bits, b);
#else
            far_bits = min(far_bits, b);
#endif
        }
    }
    tile_far[tile.y * u_tiles_x + tile.x] = far_bits;
}
