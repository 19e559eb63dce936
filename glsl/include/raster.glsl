// Provides: 1/256-pixel fixed-point coverage and depth (rasterization.md §6-7).
//   ivec2 snap(dvec2 screen_px)
//   int64_t edge(ivec2 a, ivec2 b, ivec2 p)
//   int64_t edge_bias(ivec2 a, ivec2 b)         0 on a top-left edge, -1 otherwise
//   ivec2 pixel_centre(int x, int y)
//   float interpolate_depth(dvec3 w, double area, dvec3 z)   w: the exact integer edge values
//   float depth_for_key(double d)               the float32 depth, clamped to [0, 1]
//   uint64_t visibility_key(float depth, uint key)
//   const uint64_t VIS_EMPTY
#ifndef RASTER_GLSL
#define RASTER_GLSL

#include "guards.glsl"

const double SUBPIXEL = 256.0lf;
const uint64_t VIS_EMPTY = 0xFFFFFFFFFFFFFFFFul;

ivec2 snap(dvec2 s) {
    return ivec2(floor(s * SUBPIXEL + 0.5lf));
}

// Differences in int64: two int32 coordinates 2^30 apart overflow int32.
int64_t edge(ivec2 a, ivec2 b, ivec2 p) {
    return (int64_t(b.x) - int64_t(a.x)) * (int64_t(p.y) - int64_t(a.y))
         - (int64_t(b.y) - int64_t(a.y)) * (int64_t(p.x) - int64_t(a.x));
}

// Top-left rule, y down, positive area: a top edge runs right, a left edge up.
int64_t edge_bias(ivec2 a, ivec2 b) {
    int dy = b.y - a.y;
    int dx = b.x - a.x;
    return (dy < 0 || (dy == 0 && dx > 0)) ? 0l : -1l;
}

ivec2 pixel_centre(int x, int y) {
    return ivec2(x * 256 + 128, y * 256 + 128);
}

// The float32 depth the visibility key holds, from the interpolated double.
float depth_for_key(double d) {
#if GUARD_DEPTH_CLAMP
    return float(clamp(d, 0.0lf, 1.0lf));
#else
    return float(d);
#endif
}

// (w0 z0 + w1 z1 + w2 z2) / A from the edge values and twice the area, each an exact integer
// converted to float64 (from int64 or, where it fits, int32: the same value either way)
float interpolate_depth(dvec3 w, double area, dvec3 z) {
    return depth_for_key((w.x * z.x + w.y * z.y + w.z * z.z) / area);
}

// Depth in the high word (non-negative floats order like their bits), the
// triangle key in the low word: atomicMin keeps the nearest, then the lowest key.
uint64_t visibility_key(float depth, uint key) {
    return (uint64_t(floatBitsToUint(depth)) << 32) | uint64_t(key);
}

#endif
