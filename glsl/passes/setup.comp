#version 460
// Turns the piece list's pair count into the indirect dispatch of
// raster_large.comp: one workgroup per (piece, tile) pair, in rows of at
// most 65,535 (maxComputeWorkGroupCount per dimension).
#extension GL_GOOGLE_include_directive : require
#extension GL_EXT_shader_explicit_arithmetic_types_int64 : require
#include "layouts.glsl"

layout(local_size_x = 1) in;
layout(std430, binding = 15) buffer CountersBlock { Counters counters; };

const uint ROW = 65535u;

void main() {
    uint pairs = uint(counters.pieces_pairs & 0xFFFFFFFFFFul);
    counters.dispatch = uvec4(min(pairs, ROW), (pairs + ROW - 1u) / ROW, 1u, 0u);
}
