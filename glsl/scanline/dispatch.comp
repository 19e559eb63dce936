#version 460
// Turns the job list's pair count into the indirect dispatch of spans.comp:
// SPAN_GROUP lanes per workgroup, one lane per (fan triangle, block) pair, in
// rows of at most 65,535 workgroups.
#extension GL_GOOGLE_include_directive : require
#extension GL_EXT_shader_explicit_arithmetic_types_int64 : require
#include "scanline.glsl"

layout(local_size_x = 1) in;
layout(std430, binding = 21) buffer ScanCountersBlock { ScanCounters scan; };

const uint ROW = 65535u;

void main() {
    uint pairs = uint(scan.jobs_pairs & 0xFFFFFFFFFFul);
    uint groups = (pairs + uint(SPAN_GROUP) - 1u) / uint(SPAN_GROUP);
    scan.dispatch = uvec4(min(groups, ROW), (groups + ROW - 1u) / ROW, 1u, 0u);
}
