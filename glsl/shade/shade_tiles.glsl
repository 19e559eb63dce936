// The list of shade tiles (glsl/shade/occupancy.comp): tiles that show a
// triangle from the front, background tiles from the back, with their
// indirect dispatches. A tile is one shade workgroup's pixels.
//   uvec2 shade_tile_counts(int width, int band_rows)   tiles across and down the band
//   SHADE_TILE_W                                       a tile's columns
//   void mark_shade_tiles(ivec4 box, int width, int band_rows)
//        flags the tiles that meet a box of pixels (x0, y0, x1, y1: columns, band rows,
//        inclusive): they may show a triangle. The rasterizers call it (MARK_SHADE_TILES) for each
//        small triangle's box of pixel centres that covers one, and each large piece's 8 x 8 block
//        that may hold a covered centre, so the flags are set wherever a pixel ends up drawn (and
//        perhaps in a few tiles more, which the shade pass then fills with the background).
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

// a plain store of 1: lanes that flag the same tile store the same word. Loops test their end last
// (lavapipe runs a loop whose test comes first once more, every lane masked)
void mark_shade_tiles(ivec4 box, int width, int band_rows) {
    uvec2 n = shade_tile_counts(width, band_rows);
    int tx0 = box.x / SHADE_TILE_W, tx1 = box.z / SHADE_TILE_W;
    int ty = box.y / SHADE_GROUP_Y, ty1 = box.w / SHADE_GROUP_Y;
    do {
        int tx = tx0;
        do {
            shade_tiles.list[n.x * n.y + uint(ty) * n.x + uint(tx)] = 1u;
        } while (++tx <= tx1);
    } while (++ty <= ty1);
}

#endif
