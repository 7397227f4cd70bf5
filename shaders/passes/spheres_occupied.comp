// The 8 x 8 tiles of the splat path's set rectangle that hold a splat (a
// pixel whose index is not 0), listed for the resolve drawn tile by tile
// (SplatOptions.tile_resolve_overdraw; passes/spheres_tiles.vert with
// TILES_OCCUPIED): a DrawArraysIndirectCommand, its instance count the
// tiles listed, then the tiles. A tile left out holds no pixel the resolve
// would shade, so the frame is the full-screen resolve's, bit for bit.
#include <common/camera.glsl>
#include <common/uniforms.glsl>

layout(local_size_x = 8, local_size_y = 8) in;     // one invocation per tile

layout(std430, binding = 2) readonly buffer Index { uint sphere_index[]; };
layout(std430, binding = 11) buffer Occupied {
    uint occupied_command[5];   // count 4, instances, first, base instance, padding (moderngl's stride)
    uint occupied_tiles[];
};

uniform int u_tiles_x;
uniform ivec2 u_tile_origin;    // the rectangle's first tile
uniform ivec2 u_tile_count;     // and its tiles across, down

void main() {
    Camera cam = scene_camera();
    ivec2 local = ivec2(gl_GlobalInvocationID.xy);
    if (local.x >= u_tile_count.x || local.y >= u_tile_count.y) return;
    ivec2 tile = u_tile_origin + local;
    ivec2 size = ivec2(cam.resolution);
    uint held = 0u;
    for (int y = tile.y * 8; y < min(tile.y * 8 + 8, size.y); ++y) {
        for (int x = tile.x * 8; x < min(tile.x * 8 + 8, size.x); ++x) {
            held |= sphere_index[y * size.x + x];
        }
    }
    if (held != 0u) occupied_tiles[atomicAdd(occupied_command[1], 1u)] = uint(tile.y * u_tiles_x + tile.x);
}
