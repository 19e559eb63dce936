#version 460
// Scanline path, triangle setup: one lane per triangle. Every fan triangle
// the facet pass drew that crosses the band becomes a SpanJob, cut into
// blocks of scanlines small enough that one lane walks a block (rows times
// the widest span) within LANE_BUDGET loop iterations; lavapipe stops an
// invocation's loops silently after 65,535 iterations in total.
#extension GL_GOOGLE_include_directive : require
#extension GL_EXT_shader_explicit_arithmetic_types_int64 : require
#extension GL_EXT_shader_atomic_int64 : require
#include "layouts.glsl"
#include "geometry.glsl"
#include "scanline.glsl"

layout(local_size_x = 64) in;

layout(std140, binding = 0) uniform FrameBlock { FrameData frame; };
layout(std430, binding = 1) readonly buffer Faces { uvec4 faces[]; };
layout(std430, binding = 3) readonly buffer Clip { dvec4 clip[]; };
layout(std430, binding = 10) readonly buffer TriFlags { uint tri_flags[]; };
layout(std430, binding = 15) buffer CountersBlock { Counters counters; };
layout(std430, binding = 20) writeonly buffer Jobs { SpanJob jobs[]; };
layout(std430, binding = 21) buffer ScanCountersBlock { ScanCounters scan; };

layout(push_constant) uniform Push { ScanPush pc; };

// |dx/dy| of an edge; 0 for a horizontal one (no row walks along it)
double steepness(dvec2 a, dvec2 b) {
    return a.y == b.y ? 0.0lf : (b.x - a.x) / (b.y - a.y);
}

void main() {
    uint t = gl_GlobalInvocationID.x + gl_GlobalInvocationID.y * gl_NumWorkGroups.x * gl_WorkGroupSize.x;
    if (t >= uint(frame.size.z)) return;
    if ((tri_flags[t] & 1u) == 0u) return;
    uvec4 f = faces[t];
    dvec4 c0 = clip[f.x], c1 = clip[f.y], c2 = clip[f.z];
    dvec2 size = dvec2(frame.size.xy);
    for (uint k = 0u; k < 3u; ++k) {
        dvec4 P[3];
        dvec3 B[3];
        if (fan_triangle(c0, c1, c2, k, P, B) == 0) break;
        dvec3 s0 = to_screen(P[0], size), s1 = to_screen(P[1], size), s2 = to_screen(P[2], size);
        double x_min = min(s0.x, min(s1.x, s2.x)), x_max = max(s0.x, max(s1.x, s2.x));
        if (x_max < -1.0lf || x_min > size.x + 1.0lf) continue;
        ivec2 rows = covered_lines(min(s0.y, min(s1.y, s2.y)), max(s0.y, max(s1.y, s2.y)));
        int first = max(rows.x, pc.band_y0), last = min(rows.y, pc.band_y0 + pc.band_rows - 1);
        if (first > last) continue;
        // a row walks at most the widest chord plus the widening at both ends
        // (within the box and the image); longer rows than one lane may walk are cut
        // into segments, each started by direct evaluation
        int x0 = clamp(int(floor(x_min)), 0, frame.size.x - 1);
        double slope = max(abs(steepness(s0.xy, s1.xy)), max(abs(steepness(s1.xy, s2.xy)), abs(steepness(s2.xy, s0.xy))));
        double widen = 2.0lf * SNAP_MARGIN * (1.0lf + slope);
        uint span = uint(min(min(widest_chord(s0.xy, s1.xy, s2.xy) + widen, x_max - x_min + 2.0lf), size.x + 2.0lf)) + 2u;
        uint seg_len = max(1u, pc.lane_budget / pc.pixel_cost - 1u);
        uint segs = 1u;
        if (span > seg_len) {
            uint cols = uint(max(1, int(min(x_max + 2.0lf, size.x)) - x0));
            segs = (cols + seg_len - 1u) / seg_len;
            span = seg_len;
        } else {
            seg_len = uint(size.x);
        }
        uint lines = uint(last - first + 1);
        uint block = min(max(1u, pc.lane_budget / (span * pc.pixel_cost + 1u)), lines);
        uint blocks = (lines + block - 1u) / block;
        uint pairs = blocks * segs;
        // a lavapipe subgroup runs its lanes' loops together and counts the
        // iterations of the longest: lanes of a heavy job get workgroups of
        // their own (aligned and padded), so their rows are all alike
        bool heavy = uint(block) * (span * pc.pixel_cost + 1u) > pc.small_work;
        uint reserve = heavy ? pairs + 2u * pc.group : pairs;
        uint64_t old = atomicAdd(scan.jobs_pairs, (uint64_t(1) << JOB_PAIR_BITS) + uint64_t(reserve));
        uint index = uint(old >> JOB_PAIR_BITS);
        if (index >= pc.job_capacity) {
            atomicOr(scan.overflow, 1u);
            atomicOr(counters.overflow, 4u);  // the renderer records and renders again
            return;
        }
        uint first_pair = uint(old & 0xFFFFFFFFFFul);
        if (heavy) first_pair = (first_pair + pc.group - 1u) / pc.group * pc.group;
        jobs[index] = SpanJob((t << 2) | k, first_pair, first, lines | (block << 16), x0, seg_len, segs, blocks);
    }
}
