#version 460
// Large-triangle raster: one 16x16 workgroup per (piece, tile) pair, one
// lane per pixel, so no lane loops over a triangle's area (lavapipe stops
// every loop of an invocation after 65,535 iterations, silently).
#extension GL_GOOGLE_include_directive : require
#extension GL_EXT_shader_explicit_arithmetic_types_int64 : require
#extension GL_EXT_shader_atomic_int64 : require
#include "layouts.glsl"
#include "raster.glsl"

layout(local_size_x = 16, local_size_y = 16) in;

layout(std140, binding = 0) uniform FrameBlock { FrameData frame; };
layout(std430, binding = 13) buffer Visibility { uint64_t vis[]; };
layout(std430, binding = 14) readonly buffer Pieces { Piece pieces[]; };
layout(std430, binding = 15) readonly buffer CountersBlock { Counters counters; };

DECLARE_PUSH_CONSTANTS;

shared Piece s_piece;
shared uint s_tile;

void main() {
    uint pair = gl_WorkGroupID.x + gl_WorkGroupID.y * 65535u;
    uint64_t packed = counters.pieces_pairs;
    if (pair >= uint(packed & 0xFFFFFFFFFFul)) return;  // uniform per workgroup
    // one lane finds the piece (scattered reads are scalar per lane on
    // lavapipe: 256 lanes searching the same list cost 256 searches)
    if (gl_LocalInvocationIndex == 0u) {
        uint count = min(uint(packed >> 40), pc.piece_capacity);
        // the piece whose first pair is the last one <= pair (firsts increase)
        uint lo = 0u, hi = count;
        for (int i = 0; i < 40; ++i) {
            if (hi - lo <= 1u) break;
            uint mid = (lo + hi) >> 1;
            if (pieces[mid].info.z <= pair) lo = mid; else hi = mid;
        }
        s_piece = pieces[lo];
        s_tile = pair - s_piece.info.z;
    }
    barrier();
    Piece piece = s_piece;
    uint tile = s_tile;
    uint row = tile / piece.info.y;
    uint col = tile - row * piece.info.y;
    int x = (piece.b.z + int(col)) * PIECE_TILE + int(gl_LocalInvocationID.x);
    int yb = (piece.b.w + int(row)) * PIECE_TILE + int(gl_LocalInvocationID.y);
    if (x >= frame.size.x || yb >= pc.band_rows) return;
    int y = yb + pc.band_y0;
    ivec2 a = piece.a.xy, b = piece.a.zw, c = piece.b.xy;
    ivec2 p = pixel_centre(x, y);
    int64_t w0 = edge(b, c, p), w1 = edge(c, a, p), w2 = edge(a, b, p);
    if (w0 + edge_bias(b, c) < 0 || w1 + edge_bias(c, a) < 0 || w2 + edge_bias(a, b) < 0) return;
    uint64_t k = visibility_key(interpolate_depth(w0, w1, w2, edge(a, b, c), piece.z.xyz), piece.info.x);
    uint idx = uint(yb) * uint(frame.size.x) + uint(x);
    if (vis[idx] > k) atomicMin(vis[idx], k);
}
