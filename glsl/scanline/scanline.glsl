// Provides: the scanline path's work list and the fan-triangle geometry
// both of its passes rebuild (docs/scanline.md).
//   struct SpanJob, struct ScanCounters, struct ScanPush, JOB_PAIR_BITS, SNAP_MARGIN
//   int fan_triangle(dvec4 c0, dvec4 c1, dvec4 c2, uint fan,
//                    out dvec4 clip[3], out dvec3 beta[3])   3, or 0 if gone
//   ivec2 covered_lines(double y_min, double y_max)           first, last row
//   double widest_chord(dvec2 s0, dvec2 s1, dvec2 s2)        pixels
// Includes geometry.glsl. Float64 throughout: this is geometry, which the
// shading precision must not change.
#ifndef SCANLINE_GLSL
#define SCANLINE_GLSL

#include "geometry.glsl"

// One fan triangle (rasterization.md §3) that crosses the band, waiting for
// one lane per (block of `block` rows, segment of `seg_len` columns) pair;
// pair i of the job is block i / segs, segment i % segs.
struct SpanJob {
    uint key;         // visibility key: triangle << 2 | fan
    uint first_pair;  // index of its first pair
    int line0;        // first image row it may cover
    uint shape;       // rows | block rows << 16
    int x0;           // first column of segment 0
    uint seg_len;     // columns per segment
    uint segs;        // segments per row
    uint blocks;      // row blocks
};

struct ScanCounters {
    uint64_t jobs_pairs;  // (jobs << 40) | pairs, bumped by one atomicAdd per job
    uint overflow;        // 1: the job list ran out of room
    uint pad;
    uvec4 dispatch;       // x, y, z workgroups of spans.comp
};

const int JOB_PAIR_BITS = 40;

// Push constants of the scanline passes.
struct ScanPush {
    int band_y0;
    int band_rows;
    uint job_capacity;
    uint lane_budget;  // loop iterations one span lane may spend (rows x columns x pixel_cost)
    uint pixel_cost;   // loop iterations lavapipe counts per pixel (the pixel loop and the lights')
    uint small_work;   // jobs whose lanes stay below this share workgroups with other jobs
    uint group;        // lanes per spans.comp workgroup
    uint pad;
};

// Coverage is decided on vertices snapped to 1/256 px, the spans are walked
// on the unsnapped ones: a covered pixel centre can lie up to 1/512 px
// outside the unsnapped triangle, and an edge that runs dx/dy pixels
// sideways per row moves up to (1 + |dx/dy|) / 512 px sideways. Rows are
// widened by this margin, span ends by it times (1 + |dx/dy|) of their
// edge (4x the worst case), and only pixels the visibility buffer gives to
// the triangle are written, so the widening never draws anything extra.
const double SNAP_MARGIN = 1.0lf / 128.0lf;

// The fan triangle `fan` of the near/far-clipped polygon, with the clipping
// weights of its vertices over the original v0, v1, v2.
int fan_triangle(dvec4 c0, dvec4 c1, dvec4 c2, uint fan, out dvec4 clip[3], out dvec3 beta[3]) {
    dvec4 P[5];
    dvec3 B[5];
    int n = clip_near_far(c0, c1, c2, P, B);
    int k = int(fan);
    clip[0] = P[0]; beta[0] = B[0];
    clip[1] = P[1]; beta[1] = B[1];
    clip[2] = P[2]; beta[2] = B[2];
    if (k + 2 >= n) return 0;
    // k is 0, 1 or 2: pick (P0, Pk+1, Pk+2) without indexing by a variable
    if (k == 1) { clip[1] = P[2]; beta[1] = B[2]; clip[2] = P[3]; beta[2] = B[3]; }
    if (k == 2) { clip[1] = P[3]; beta[1] = B[3]; clip[2] = P[4]; beta[2] = B[4]; }
    return 3;
}

// Rows j whose centre j + 0.5 lies in [y_min, y_max], widened by SNAP_MARGIN.
ivec2 covered_lines(double y_min, double y_max) {
    return ivec2(int(ceil(y_min - SNAP_MARGIN - 0.5lf)), int(floor(y_max + SNAP_MARGIN - 0.5lf)));
}

// The longest horizontal chord of a triangle: the one through its middle
// vertex (in y), from that vertex to the long edge.
double widest_chord(dvec2 s0, dvec2 s1, dvec2 s2) {
    dvec2 t = s0, m = s1, b = s2, u;
    if (m.y < t.y) { u = t; t = m; m = u; }
    if (b.y < m.y) { u = m; m = b; b = u; }
    if (m.y < t.y) { u = t; t = m; m = u; }
    double dy = b.y - t.y;
    if (!(dy > 0.0lf)) return abs(max(t.x, max(m.x, b.x)) - min(t.x, min(m.x, b.x)));
    double x_long = t.x + (m.y - t.y) / dy * (b.x - t.x);
    return abs(x_long - m.x);
}

#endif
