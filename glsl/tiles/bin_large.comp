#version 460
// Binning, large triangles: one lane per (piece, 8 x 8 block) pair of the
// piece list, which the facet pass fills as for the atomic rasterizer; a
// block is one tile. The lane finds its piece by binary search (as
// raster_large.comp) and gives the tile one entry unless the exact corner
// test (tile_cover) finds no pixel centre covered; a tile covered whole is
// flagged, and its raster lanes skip the edge tests.
// tp.fill 0 counts the entries per tile, 1 writes them at the tile's cursor.
#extension GL_GOOGLE_include_directive : require
#extension GL_EXT_shader_explicit_arithmetic_types_int64 : require
#include "layouts.glsl"
#include "tiles.glsl"

layout(local_size_x = 64) in;

layout(std140, binding = 0) uniform FrameBlock { FrameData frame; };
layout(std430, binding = 14) readonly buffer Pieces { Piece pieces[]; };
layout(std430, binding = 15) readonly buffer CountersBlock { Counters counters; };
// per tile t: tiles[2t] = (entries, large ones, large ones covering it whole, 0), tiles[2t + 1] = cursors
// (whole large ones from the front, the other large ones after them, small ones from the back, first entry)
layout(std430, binding = 23) buffer Tiles { uvec4 tiles[]; };
layout(std430, binding = 25) writeonly buffer Entries { uint entries[]; };
layout(std430, binding = 26) buffer TileCountersBlock { TileCounters tile_counters; };

DECLARE_TILE_PUSH;

void main() {
    uint pair = gl_GlobalInvocationID.x + gl_WorkGroupID.y * 65535u * 64u;
    uint64_t packed = counters.pieces_pairs;
    if (pair >= uint(packed & 0xFFFFFFFFFFul)) return;
    uint count = min(uint(packed >> 40), tp.piece_capacity);
    uint lo = 0u, hi = count;
    for (int i = 0; i < 40; ++i) {
        if (hi - lo <= 1u) break;
        uint mid = (lo + hi) >> 1;
        if (pieces[mid].info.z <= pair) lo = mid; else hi = mid;
    }
    Piece piece = pieces[lo];
    uint block = pair - piece.info.z;
    uint row = block / piece.info.y;
    uint col = block - row * piece.info.y;
    ivec2 tile = ivec2(piece.b.z + int(col), piece.b.w + int(row));
    ivec2 p0 = tile_corner(tile, tp.band_y0);
    ivec2 band_last = ivec2(frame.size.x - 1, tp.band_y0 + tp.band_rows - 1);
    int cover = tile_cover(piece.a.xy, piece.a.zw, piece.b.xy, p0, min(p0 + (TILE - 1), band_last));
    if (cover == 0) return;
    uint t = uint(tile.y) * tp.tiles_x + uint(tile.x);
    if (tp.fill == 0u) {
        atomicAdd(tiles[2u * t].x, 1u);
        atomicAdd(tiles[2u * t].y, 1u);
        if (cover == 2) atomicAdd(tiles[2u * t].z, 1u);
    } else {
        uint slot = cover == 2 ? atomicAdd(tiles[2u * t + 1u].x, 1u) : atomicAdd(tiles[2u * t + 1u].y, 1u);
        if (slot < tile_counters.entry_capacity) entries[slot] = lo | ENTRY_LARGE | (cover == 2 ? ENTRY_FULL : 0u);
    }
}
