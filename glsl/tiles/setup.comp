#version 460
// The indirect dispatch of the bin passes over the small-triangle list: one
// 64-lane workgroup per 64 listed triangles, in rows of at most 65,535.
#extension GL_GOOGLE_include_directive : require
#extension GL_EXT_shader_explicit_arithmetic_types_int64 : require
#include "layouts.glsl"
#include "tiles.glsl"

layout(local_size_x = 1) in;
layout(std430, binding = 26) buffer TileCountersBlock { TileCounters tile_counters; };

void main() {
    uint groups = (min(tile_counters.small_count, tile_counters.small_capacity) + 63u) / 64u;
    tile_counters.small_dispatch = dispatch_grid(groups);
}
