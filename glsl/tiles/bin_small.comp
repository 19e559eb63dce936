#version 460
// Binning, small triangles: one lane per triangle of the small list; each
// tile whose pixel centres the triangle may cover (exact corner test,
// tile_cover) gets one entry. A small triangle's box is under 16 px a side,
// so it touches at most 3 x 3 tiles: the loops run at most 9 times.
// tp.fill 0 counts the entries per tile, 1 writes them at the tile's cursor.
#extension GL_GOOGLE_include_directive : require
#extension GL_EXT_shader_explicit_arithmetic_types_int64 : require
#include "layouts.glsl"
#include "tiles.glsl"

layout(local_size_x = 64) in;

layout(std140, binding = 0) uniform FrameBlock { FrameData frame; };
layout(std430, binding = 22) readonly buffer SmallTris { SmallTri small_tris[]; };
// per tile t: tiles[2t] = (entries, large ones, large ones covering it whole, 0), tiles[2t + 1] = cursors
// (whole large ones from the front, the other large ones after them, small ones from the back, first entry)
layout(std430, binding = 23) buffer Tiles { uvec4 tiles[]; };
layout(std430, binding = 25) writeonly buffer Entries { uint entries[]; };
layout(std430, binding = 26) buffer TileCountersBlock { TileCounters tile_counters; };

DECLARE_TILE_PUSH;

void main() {
    uint id = gl_GlobalInvocationID.x + gl_GlobalInvocationID.y * gl_NumWorkGroups.x * 64u;
    if (id >= min(tile_counters.small_count, tile_counters.small_capacity)) return;
    SmallTri s = small_tris[id];
    ivec2 a = s.ab.xy, b = s.ab.zw, c = s.c.xy;
    ivec2 lo = min(a, min(b, c)), hi = max(a, max(b, c));
    // the pixels whose centres the box holds, within the image and the band (as the facet pass)
    ivec4 box = ivec4((lo - 128 + 255) >> 8, (hi - 128) >> 8);
    box = ivec4(max(box.x, 0), max(box.y, tp.band_y0), min(box.z, frame.size.x - 1),
                min(box.w, tp.band_y0 + tp.band_rows - 1));
    ivec2 band_last = ivec2(frame.size.x - 1, tp.band_y0 + tp.band_rows - 1);
    int tx0 = box.x / TILE, tx1 = box.z / TILE;
    int ty0 = (box.y - tp.band_y0) / TILE, ty1 = (box.w - tp.band_y0) / TILE;
    for (int ty = ty0; ty <= ty1; ++ty) {
        if (ty > ty0 + 2) break;
        for (int tx = tx0; tx <= tx1; ++tx) {
            if (tx > tx0 + 2) break;
            ivec2 p0 = tile_corner(ivec2(tx, ty), tp.band_y0);
            int cover = tile_cover(a, b, c, p0, min(p0 + (TILE - 1), band_last));
            if (cover == 0) continue;
            uint t = uint(ty) * tp.tiles_x + uint(tx);
            if (tp.fill == 0u) {
                atomicAdd(tiles[2u * t].x, 1u);
            } else {
                uint slot = atomicAdd(tiles[2u * t + 1u].z, 0xFFFFFFFFu) - 1u;
                if (slot < tile_counters.entry_capacity) entries[slot] = id | (cover == 2 ? ENTRY_FULL : 0u);
            }
        }
    }
}
