#version 460
// Prefix sums of the tiles' entry counts: a tile's entries start at the sum
// of the counts before it; the fill pass writes the large triangles that
// cover it whole first, then the other large ones, and the small ones from
// the back. One workgroup of
// 256 lanes, each summing a run of at most 512 tiles (131,072 tiles: a
// band of 8 M pixels), then a scan across the lanes. Also the raster pass's
// indirect dispatch over the list of tiles with entries (busy_tiles, eight a workgroup), as many
// segments as the longest list needs.
#extension GL_GOOGLE_include_directive : require
#extension GL_EXT_shader_explicit_arithmetic_types_int64 : require
#include "layouts.glsl"
#include "tiles.glsl"

layout(local_size_x = 256) in;

// per tile t: tiles[2t] = (entries, large ones, large ones covering it whole, 0), tiles[2t + 1] = cursors
// (whole large ones from the front, the other large ones after them, small ones from the back, first entry)
layout(std430, binding = 23) buffer Tiles { uvec4 tiles[]; };
layout(std430, binding = 26) buffer TileCountersBlock { TileCounters tile_counters; };
layout(std430, binding = 29) writeonly buffer BusyTiles { uint busy_tiles[]; };  // the tiles with entries

DECLARE_TILE_PUSH;

shared uint sums[256];
shared uint most[256];
shared uint busy[256];

const uint ROW = 65535u;

void main() {
    uint lane = gl_LocalInvocationIndex;
    uint n = tp.tiles_x * tp.tiles_y;
    uint per = (n + 255u) / 256u;
    uint t0 = min(n, lane * per), t1 = min(n, t0 + per);
    uint s = 0u, segments = 0u, used = 0u;
    for (uint t = t0; t < t1; ++t) {
        uint c = tiles[2u * t].x;
        s += c;
        segments = max(segments, (c + SEGMENT - 1u) / SEGMENT);
        used += c > 0u ? 1u : 0u;
    }
    sums[lane] = s;
    most[lane] = segments;
    busy[lane] = used;
    barrier();
    for (uint off = 1u; off < 256u; off <<= 1) {
        uint v = lane >= off ? sums[lane - off] : 0u;
        uint m = lane >= off ? most[lane - off] : 0u;
        uint u = lane >= off ? busy[lane - off] : 0u;
        barrier();
        sums[lane] += v;
        most[lane] = max(most[lane], m);
        busy[lane] += u;
        barrier();
    }
    uint base = sums[lane] - s, slot = busy[lane] - used;
    for (uint t = t0; t < t1; ++t) {
        uvec4 n = tiles[2u * t];
        tiles[2u * t + 1u] = uvec4(base, base + n.z, base + n.x, base);
        base += n.x;
        if (n.x > 0u) busy_tiles[slot++] = t;
    }
    if (lane == 255u) {
        uint total = sums[255];
        tile_counters.entries = total;
        tile_counters.segments = most[255];
        bool overflow = total > tile_counters.entry_capacity;
        if (overflow) tile_counters.overflow |= 2u;
        uint z = overflow ? 0u : most[255];
        tile_counters.busy_tiles = busy[255];
        uint groups = (busy[255] + 7u) / 8u;  // eight busy tiles a workgroup
        tile_counters.raster_dispatch = uvec4(min(groups, ROW), (groups + ROW - 1u) / ROW, z, 0u);
    }
}
