#version 460
// Large-triangle raster: one lane per (piece, 8x8 block) pair. A lane finds
// its piece by binary search, evaluates the three edge functions and the
// depth plane once at its block's first pixel, then steps them across the
// 64 pixels with additions only: no barrier, no shared memory, and no
// 64-bit multiply or int64 -> double conversion per pixel (all emulated on
// AVX2, where lavapipe runs). Every loop is bounded by the block size, far
// below lavapipe's silent 65,535-iteration limit.
#extension GL_GOOGLE_include_directive : require
#extension GL_EXT_shader_explicit_arithmetic_types_int64 : require
#extension GL_EXT_shader_atomic_int64 : require
#include "layouts.glsl"
#include "raster.glsl"

layout(local_size_x = 64) in;

layout(std140, binding = 0) uniform FrameBlock { FrameData frame; };
layout(std430, binding = 13) buffer Visibility { uint64_t vis[]; };
layout(std430, binding = 14) readonly buffer Pieces { Piece pieces[]; };
layout(std430, binding = 15) readonly buffer CountersBlock { Counters counters; };

DECLARE_PUSH_CONSTANTS;

void main() {
    uint pair = gl_GlobalInvocationID.x + gl_WorkGroupID.y * 65535u * 64u;
    uint64_t packed = counters.pieces_pairs;
    if (pair >= uint(packed & 0xFFFFFFFFFFul)) return;
    uint count = min(uint(packed >> 40), pc.piece_capacity);
    // the piece whose first pair is the last one <= pair (firsts increase)
    uint lo = 0u, hi = count;
    for (int i = 0; i < 40; ++i) {
        if (hi - lo <= 1u) break;
        uint mid = (lo + hi) >> 1;
        if (pieces[mid].info.z <= pair) lo = mid; else hi = mid;
    }
    Piece piece = pieces[lo];
    uint block = pair - piece.info.z;
    uint row = block / piece.info.y;
    uint col = block - row * piece.info.y;
    int x0 = (piece.b.z + int(col)) * PIECE_TILE;
    int yb0 = (piece.b.w + int(row)) * PIECE_TILE;
    int width = frame.size.x;
    ivec2 a = piece.a.xy, b = piece.a.zw, c = piece.b.xy;
    int64_t area = edge(a, b, c);
    // exact integer edge functions at the block's first pixel centre, and
    // their exact steps one pixel right (sx) and one pixel down (sy)
    ivec2 p0 = pixel_centre(x0, yb0 + pc.band_y0);
    int64_t e0 = edge(b, c, p0) + edge_bias(b, c), e1 = edge(c, a, p0) + edge_bias(c, a),
            e2 = edge(a, b, p0) + edge_bias(a, b);
    int64_t sx0 = -256l * (int64_t(c.y) - int64_t(b.y)), sy0 = 256l * (int64_t(c.x) - int64_t(b.x));
    int64_t sx1 = -256l * (int64_t(a.y) - int64_t(c.y)), sy1 = 256l * (int64_t(a.x) - int64_t(c.x));
    int64_t sx2 = -256l * (int64_t(b.y) - int64_t(a.y)), sy2 = 256l * (int64_t(b.x) - int64_t(a.x));
    // depth (w0 z0 + w1 z1 + w2 z2) / A is a plane: its value at the first
    // pixel and its slopes, evaluated per pixel as z + i dzdx + j dzdy
    // (no accumulation); the bias above is not part of w
    double inv = 1.0lf / double(area);
    dvec3 z = piece.z.xyz;
    double z00 = (double(e0 - edge_bias(b, c)) * z.x + double(e1 - edge_bias(c, a)) * z.y
                  + double(e2 - edge_bias(a, b)) * z.z) * inv;
    double dzdx = (double(sx0) * z.x + double(sx1) * z.y + double(sx2) * z.z) * inv;
    double dzdy = (double(sy0) * z.x + double(sy1) * z.y + double(sy2) * z.z) * inv;
    uint key = piece.info.x;
    int rows = min(PIECE_TILE, pc.band_rows - yb0);
    int cols = min(PIECE_TILE, width - x0);
    for (int j = 0; j < PIECE_TILE; ++j) {
        if (j >= rows) break;
        int64_t w0 = e0, w1 = e1, w2 = e2;
        uint base = uint(yb0 + j) * uint(width) + uint(x0);
        for (int i = 0; i < PIECE_TILE; ++i) {
            if (i >= cols) break;
            if (w0 >= 0l && w1 >= 0l && w2 >= 0l) {
                double d = z00 + double(i) * dzdx + double(j) * dzdy;
                uint64_t k = visibility_key(depth_for_key(d), key);
                uint idx = base + uint(i);
                if (vis[idx] > k) atomicMin(vis[idx], k);
            }
            w0 += sx0; w1 += sx1; w2 += sx2;
        }
        e0 += sy0; e1 += sy1; e2 += sy2;
    }
}
