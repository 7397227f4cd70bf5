// One quad per 8 x 8 tile that the splat path's resolve listed as holding a
// marked pixel (passes/spheres_resolve.frag, RESOLVE_REPAIRED draws only
// these): instance k covers tile listed_tiles[k], the resolve's tile_list.
// TILES_HELD: instance k is tile k of the set's rectangle instead, drawn where
// a sphere that won a pixel flagged it (passes/spheres_splat.comp,
// SPLAT_MARK_TILES), else a point outside the view: the resolve drawn tile by
// tile, for sparse sets (SplatOptions.tile_resolve_overdraw).
#include <common/uniforms.glsl>

#ifdef TILES_HELD
layout(std430, binding = 17) readonly buffer TileHeld { uint tile_held[]; };
uniform ivec2 u_tile_origin;    // the rectangle's first tile
uniform int u_tile_count_x;     // its tiles across
#else
layout(std430, binding = 9) readonly buffer ListedTiles { uint listed_tiles[]; };
#endif

uniform int u_tiles_x;

void main() {
#ifdef TILES_HELD
    ivec2 t = u_tile_origin + ivec2(gl_InstanceID % u_tile_count_x, gl_InstanceID / u_tile_count_x);
    uint tile = uint(t.y * u_tiles_x + t.x);
    if (tile_held[tile] == 0u) {
        gl_Position = vec4(-2.0, -2.0, 0.0, 1.0);      // all four corners: no area, outside the view
        gl_ClipDistance[0] = 1.0;
        return;
    }
#else
    uint tile = listed_tiles[gl_InstanceID];
#endif
    vec2 corner = vec2(float(gl_VertexID & 1), float(gl_VertexID >> 1));
    vec2 px = (vec2(float(tile % uint(u_tiles_x)), float(tile / uint(u_tiles_x))) + corner) * 8.0;
    gl_Position = vec4(min(px, u_resolution) / u_resolution * 2.0 - 1.0, 0.0, 1.0);
    gl_ClipDistance[0] = 1.0;       // the near clip plane is enabled for every pass
}
