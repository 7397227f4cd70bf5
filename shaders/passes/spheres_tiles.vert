// One quad per 8 x 8 tile that the splat path's resolve listed as holding a
// marked pixel (passes/spheres_resolve.frag, RESOLVE_REPAIRED draws only
// these): instance k covers tile listed_tiles[k], the resolve's tile_list.
// TILES_OCCUPIED: the tiles holding a splat instead, for the resolve drawn tile
// by tile (passes/spheres_occupied.comp lists them).
#include <common/uniforms.glsl>

#ifdef TILES_OCCUPIED
layout(std430, binding = 11) readonly buffer ListedTiles {
    uint occupied_command[5];
    uint listed_tiles[];
};
#else
layout(std430, binding = 9) readonly buffer ListedTiles { uint listed_tiles[]; };
#endif

uniform int u_tiles_x;

void main() {
    uint tile = listed_tiles[gl_InstanceID];
    vec2 corner = vec2(float(gl_VertexID & 1), float(gl_VertexID >> 1));
    vec2 px = (vec2(float(tile % uint(u_tiles_x)), float(tile / uint(u_tiles_x))) + corner) * 8.0;
    gl_Position = vec4(min(px, u_resolution) / u_resolution * 2.0 - 1.0, 0.0, 1.0);
    gl_ClipDistance[0] = 1.0;       // the near clip plane is enabled for every pass
}
