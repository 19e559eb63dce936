// Provides: the tile-binned rasterizer's structs, push constants and tile
// arithmetic; host/gpu/layouts.py mirrors the structs byte for byte.
//   const int TILE                       pixels on a tile's side (= PIECE_TILE: a large piece's blocks are tiles)
//   const uint SEGMENT                   list entries one raster workgroup walks at most
//   const uint ENTRY_LARGE, ENTRY_FULL   flags of a tile-list entry (the rest is the triangle's index)
//   struct SmallTri, struct TileCounters, DECLARE_TILE_PUSH
//   ivec2 tile_corner(ivec2 tile, int band_y0)     the pixel (absolute) of a tile's first pixel
//   int tile_cover(ivec2 a, ivec2 b, ivec2 c, ivec2 p0, ivec2 last)   0 none, 1 some, 2 every pixel centre
#ifndef TILES_GLSL
#define TILES_GLSL

#include "raster.glsl"

const int TILE = 8;
// 32,768 entries: 4,096 batches of 8 and 32,768 tests a lane, below lavapipe's
// 65,535 loop iterations an invocation
const uint SEGMENT = 32768u;
const uint ENTRY_LARGE = 0x80000000u;  // the index is into the piece list (else the small-triangle list)
const uint ENTRY_FULL = 0x40000000u;   // the triangle covers every pixel centre of the tile
const uint ENTRY_INDEX = 0x3FFFFFFFu;

// A triangle whose box is under 16 px a side (the atomic rasterizer draws it
// in the facet pass; depth by direct evaluation, rasterization.md §7).
struct SmallTri {
    ivec4 ab;   // snapped a.x, a.y, b.x, b.y (1/256 px), counter-clockwise on screen
    ivec4 c;    // snapped c.x, c.y, visibility key, unused
    dvec4 z;    // depth of a, b, c (w unused)
};

struct TileCounters {
    uint small_count;      // small triangles appended by the facet and clip passes
    uint entries;          // (triangle, tile) entries counted
    uint segments;         // the most SEGMENTs any tile's list needs
    uint overflow;         // 1: the small list ran out of room, 2: the entry list
    uvec4 small_dispatch;  // workgroups (64 lanes) over the small list
    uvec4 raster_dispatch; // workgroups: eight busy tiles each (x, y rows of 65,535), segments (z)
    uint small_capacity;   // written by the host; not cleared per frame
    uint entry_capacity;
    uint busy_tiles;       // tiles with entries (written by the scan every frame)
    uint pad0;
};

#define DECLARE_TILE_PUSH layout(push_constant) uniform TilePush { \
    int band_y0;          /* first image row of the band */ \
    int band_rows;        /* rows in the band */ \
    uint piece_capacity;  /* room in the piece list */ \
    uint tiles_x;         /* tiles a row */ \
    uint tiles_y;         /* tile rows in the band */ \
    uint fill;            /* bin passes: 0 count, 1 write the entries */ \
} tp

ivec2 tile_corner(ivec2 tile, int band_y0) {
    return ivec2(tile.x * TILE, band_y0 + tile.y * TILE);
}

// Coverage of the pixel centres p0 .. last (inclusive, pixels) by the
// counter-clockwise snapped triangle a, b, c: each edge function is linear,
// so its extremes over the rectangle of centres are at its corners.
int tile_cover(ivec2 a, ivec2 b, ivec2 c, ivec2 p0, ivec2 last) {
    ivec2 q0 = pixel_centre(p0.x, p0.y), q1 = pixel_centre(last.x, last.y);
    ivec2 v0[3] = ivec2[3](b, c, a), v1[3] = ivec2[3](c, a, b);
    bool full = true;
    for (int k = 0; k < 3; ++k) {
        int64_t bias = edge_bias(v0[k], v1[k]);
        int64_t e00 = edge(v0[k], v1[k], q0) + bias, e10 = edge(v0[k], v1[k], ivec2(q1.x, q0.y)) + bias;
        int64_t e01 = edge(v0[k], v1[k], ivec2(q0.x, q1.y)) + bias, e11 = edge(v0[k], v1[k], q1) + bias;
        if (max(max(e00, e10), max(e01, e11)) < 0l) return 0;
        full = full && min(min(e00, e10), min(e01, e11)) >= 0l;
    }
    return full ? 2 : 1;
}

#endif
