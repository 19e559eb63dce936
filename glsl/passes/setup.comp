#version 460
// Turns the append counters into indirect dispatches: the clip pass and the
// facet pass's draw variant (and the payload pass, over both lists) get one 64-lane workgroup per 64 listed triangles, raster_large one lane per
// (piece, block) pair in 64-lane workgroups; both in rows of at most 65,535
// (maxComputeWorkGroupCount per dimension). The exclusive-blocks count pass
// (raster_large.comp COUNT_PASS) gets raster_large's grid where the pieces
// average at least COUNT_MIN_BLOCKS blocks, else none: small pieces seldom
// have a block to themselves, and without counts (all 0) raster_large
// writes every block with atomics, as it would have.
#extension GL_GOOGLE_include_directive : require
#extension GL_EXT_shader_explicit_arithmetic_types_int64 : require
#include "layouts.glsl"

#ifndef COUNT_MIN_BLOCKS
#define COUNT_MIN_BLOCKS 64
#endif

layout(local_size_x = 1) in;
layout(std430, binding = 15) buffer CountersBlock { Counters counters; };

void main() {
    uint pairs = uint(counters.pieces_pairs & 0xFFFFFFFFFFul), pieces = uint(counters.pieces_pairs >> 40);
    counters.dispatch = dispatch_grid((pairs + 63u) / 64u);
    bool worth = pieces > 0u && uint64_t(pairs) >= uint64_t(COUNT_MIN_BLOCKS) * uint64_t(pieces);
    counters.count_dispatch = worth ? counters.dispatch : uvec4(0u, 1u, 1u, 0u);
    counters.clip_dispatch = dispatch_grid((counters.clip_count + 63u) / 64u);
    counters.draw_dispatch = dispatch_grid((counters.draw_count + 63u) / 64u);
    // the payload pass: the draw list, then the clip list (it skips entries past the list's room)
    counters.payload_dispatch = dispatch_grid((counters.draw_count + counters.clip_count + 63u) / 64u);
}
