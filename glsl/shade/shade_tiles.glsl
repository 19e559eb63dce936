// The list of shade tiles (glsl/shade/occupancy.comp): tiles that show a
// triangle from the front, background tiles from the back, with their
// indirect dispatches. A tile is one shade workgroup's pixels.
//   uvec2 shade_tile_counts(int width, int band_rows)   tiles across and down the band
//   SHADE_TILE_W                                       a tile's columns
#ifndef SHADE_TILES_GLSL
#define SHADE_TILES_GLSL

#define SHADE_TILE_W (SHADE_GROUP_X * SHADE_RUN)

layout(std430, binding = 45) buffer ShadeTiles {
    uvec4 shade_dispatch;       // x, y, z workgroups for the shade pass: one a tile that shows a triangle
    uvec4 background_dispatch;  // the same for the background pass: one a tile of background only
    uint shown;                 // tiles listed from the front
    uint empty;                 // tiles listed from the back
    uint pad0, pad1;
    uint list[];                // the n tiles' list, then one flag a tile (set where one shows a triangle)
} shade_tiles;

uvec2 shade_tile_counts(int width, int band_rows) {
    return uvec2((width + SHADE_TILE_W - 1) / SHADE_TILE_W, (band_rows + SHADE_GROUP_Y - 1) / SHADE_GROUP_Y);
}

#endif
