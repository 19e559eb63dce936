// Provides: tiles_append_small(), the facet and clip passes' hand-off of a
// small triangle to the tile-binned rasterizer (glsl/tiles/). Declares the
// two bindings it writes: the small-triangle list and the tile counters.
#ifndef TILES_APPEND_GLSL
#define TILES_APPEND_GLSL

#include "tiles.glsl"

layout(std430, binding = 22) writeonly buffer SmallTris { SmallTri small_tris[]; };
layout(std430, binding = 26) buffer TileCountersBlock { TileCounters tile_counters; };

void tiles_append_small(ivec2 a, ivec2 b, ivec2 c, dvec3 z, uint key) {
    uint slot = atomicAdd(tile_counters.small_count, 1u);
    if (slot >= tile_counters.small_capacity) { atomicOr(tile_counters.overflow, 1u); return; }
    SmallTri s;
    s.ab = ivec4(a, b);
    s.c = ivec4(c, int(key), 0);
    s.z = dvec4(z, 0.0lf);
    small_tris[slot] = s;
}

#endif
