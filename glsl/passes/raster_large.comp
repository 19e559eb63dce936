#version 460
// Large-triangle raster: one lane per (piece, 8x8 block) pair. A lane finds
// its piece by binary search, evaluates the three edge functions and the
// depth plane once at its block's first pixel, then steps them across the
// 64 pixels with additions only: no barrier, no shared memory, and no
// 64-bit multiply or int64 -> double conversion per pixel (all emulated on
// AVX2, where lavapipe runs). Every loop is bounded by the block size, far
// below lavapipe's silent 65,535-iteration limit.
//
// Where a block is written with atomics, the costly part may run once a
// covered pixel (raster_block_masked, POLYSHADE_BLOCK_MASKS).
//
// EXCLUSIVE_BLOCKS 1 (the default): a block that no pixel centre of the
// piece can lie in is skipped whole, and a block that only one large piece
// can cover is written with a plain store instead of a 64-bit atomicMin.
// The COUNT_PASS variant, dispatched over the same pairs before this pass,
// counts for each block of the band the large pieces that may cover it
// (block_counts, cleared with the visibility buffer; every chunk counts into
// the same array, since the chunks' raster dispatches run side by side).
// The test is the same code in both passes: an edge function is linear, so
// its extremes over the block's pixel centres are at the corners; a block
// where one edge is negative at every corner holds no covered centre (the
// test may keep a block that holds none, never drop one that holds one).
// Where the count is 1 no other lane of this pass writes the block's pixels,
// and the small triangles (the facet pass's draw and clip variants) wrote
// theirs before the barrier, so `if (vis[idx] > k) vis[idx] = k` keeps the
// same minimum as the atomic: the nearest depth, then the lower key.
#extension GL_GOOGLE_include_directive : require
#extension GL_EXT_samplerless_texture_functions : require
#extension GL_EXT_shader_explicit_arithmetic_types_int64 : require
#extension GL_EXT_shader_atomic_int64 : require
#extension GL_KHR_shader_subgroup_vote : require
#include "layouts.glsl"
#include "raster.glsl"

#ifndef EXCLUSIVE_BLOCKS
#define EXCLUSIVE_BLOCKS 1
#endif
#ifndef COUNT_PASS
#define COUNT_PASS 0
#endif
// MARK_SHADE_TILES 1 (the host's choice, with the shade tiles' list; not in the
// count pass): each block that may hold a covered centre flags its shade tile
// (an 8 x 8 block lies in one: a tile is 8 rows by a multiple of 8 columns)
#ifndef MARK_SHADE_TILES
#define MARK_SHADE_TILES 0
#endif

layout(local_size_x = 64) in;

layout(std140, binding = 0) uniform FrameBlock { FrameData frame; };
#if !COUNT_PASS
layout(std430, binding = 13) buffer Visibility { uint64_t vis[]; };
#endif
// PIECE_TEXEL_READS 1 (the host's choice, where the lists fit a texel buffer): the
// piece list, and raster_large's block counts, are read through uniform texel
// buffers, one vector gather a read where a storage-buffer read is a loop of
// scalar loads over the lanes (every lane of this pass reads its piece's 80
// bytes and, in the binary search, one word of several others). A Piece is
// six RGBA32UI texels (std430 stride 96: z as two, a, b, info, padding); a
// float64 is read as its two 32-bit words: the same bits.
#ifndef PIECE_TEXEL_READS
#define PIECE_TEXEL_READS 0
#endif
#if PIECE_TEXEL_READS
layout(binding = 14) uniform utextureBuffer piece_texels;
uint piece_first_pair(uint i) { return texelFetch(piece_texels, int(6u * i + 4u)).z; }
Piece piece_at(uint i) {
    int t = int(6u * i);
    uvec4 z01 = texelFetch(piece_texels, t), z23 = texelFetch(piece_texels, t + 1);
    Piece p;
    p.z = dvec4(packDouble2x32(z01.xy), packDouble2x32(z01.zw), packDouble2x32(z23.xy), packDouble2x32(z23.zw));
    p.a = ivec4(texelFetch(piece_texels, t + 2));
    p.b = ivec4(texelFetch(piece_texels, t + 3));
    p.info = texelFetch(piece_texels, t + 4);
    return p;
}
#else
layout(std430, binding = 14) readonly buffer Pieces { Piece pieces[]; };
uint piece_first_pair(uint i) { return pieces[i].info.z; }
Piece piece_at(uint i) { return pieces[i]; }
#endif
layout(std430, binding = 15) readonly buffer CountersBlock { Counters counters; };
#if EXCLUSIVE_BLOCKS
// large pieces that may cover each 8x8 block of the band, row by row of blocks
#if PIECE_TEXEL_READS && !COUNT_PASS
layout(binding = 35) uniform utextureBuffer block_count_texels;
uint block_count(uint slot) { return texelFetch(block_count_texels, int(slot)).x; }
#else
layout(std430, binding = 35) buffer BlockCounts { uint block_counts[]; };
uint block_count(uint slot) { return block_counts[slot]; }
#endif
#endif
// VIS_TEXEL_READ 1 (the host's choice, with EXCLUSIVE_BLOCKS): the exclusive
// blocks' read of what a pixel holds goes through a uniform texel view of the
// visibility buffer (its 64-bit keys as (low, high) words), one vector gather
// where a storage-buffer read is a loop of scalar loads over the lanes. The
// pixels it reads were written before the barrier (the small triangles) and
// no other lane of this pass writes them (the block is exclusive), so the
// view sees what the storage buffer holds: the same bits.
#ifndef VIS_TEXEL_READ
#define VIS_TEXEL_READ 0
#endif
// ROW_READS 1 (the host's choice on Mesa 22's lavapipe): before a block's
// atomics, its rows' cache lines are read through the same texel view
// (glsl/include/row_reads.glsl).
#ifndef ROW_READS
#define ROW_READS 0
#endif
#if (VIS_TEXEL_READ && EXCLUSIVE_BLOCKS || ROW_READS) && !COUNT_PASS
layout(binding = 44) uniform utextureBuffer vis_texels;
#endif
#if VIS_TEXEL_READ && EXCLUSIVE_BLOCKS && !COUNT_PASS
uint64_t held_key(uint idx) { return packUint2x32(texelFetch(vis_texels, int(idx)).xy); }
#elif !COUNT_PASS
uint64_t held_key(uint idx) { return vis[idx]; }
#endif

#if MARK_SHADE_TILES && !COUNT_PASS
#include "../shade/shade_tiles.glsl"
#endif

DECLARE_PUSH_CONSTANTS;

// The largest and the smallest value of the edge function e + i sx + j sy over
// the block's pixel centres (0 <= i < cols, 0 <= j < rows): at corners.
int64_t edge_max(int64_t e, int64_t sx, int64_t sy, int cols, int rows) {
    return e + max(int64_t(cols - 1) * sx, 0l) + max(int64_t(rows - 1) * sy, 0l);
}

int64_t edge_min(int64_t e, int64_t sx, int64_t sy, int cols, int rows) {
    return e + min(int64_t(cols - 1) * sx, 0l) + min(int64_t(rows - 1) * sy, 0l);
}

// Whether the block's pixel centres may hold a covered one: none is covered
// when one edge is negative at all four corners
bool block_touched(int64_t e0, int64_t e1, int64_t e2, int64_t sx0, int64_t sx1, int64_t sx2, int64_t sy0,
                   int64_t sy1, int64_t sy2, int cols, int rows) {
    return edge_max(e0, sx0, sy0, cols, rows) >= 0l && edge_max(e1, sx1, sy1, cols, rows) >= 0l
           && edge_max(e2, sx2, sy2, cols, rows) >= 0l;
}

#if ROW_READS && !COUNT_PASS
#include "row_reads.glsl"
#endif

#if !COUNT_PASS
// The block's pixels: the three biased edge functions at its first pixel
// centre, stepped by sx (one pixel right) and sy (one row down); the depth
// plane z00 + i dzdx + j dzdy. PLAIN: a plain store where the key is nearer
// than what the pixel holds, else an atomicMin (no read first). Called with a constant, so
// each call is compiled for one kind of write.
void raster_block(int64_t e0, int64_t e1, int64_t e2, int64_t sx0, int64_t sx1, int64_t sx2, int64_t sy0,
                  int64_t sy1, int64_t sy2, double z00, double dzdx, double dzdy, uint key, int x0, int yb0,
                  int rows, int cols, uint width, bool PLAIN) {
#if ROW_READS
    if (!PLAIN) {
        uint touched = read_rows(vis_texels, x0, yb0, rows, width);
        if (pc.band_rows < 0) key = touched;  // never (read_rows)
    }
#endif
    for (int j = 0; j < PIECE_TILE; ++j) {
        if (j >= rows) break;
        int64_t w0 = e0, w1 = e1, w2 = e2;
        uint base = uint(yb0 + j) * width + uint(x0);
        for (int i = 0; i < PIECE_TILE; ++i) {
            if (i >= cols) break;
            if (w0 >= 0l && w1 >= 0l && w2 >= 0l) {
                double d = z00 + double(i) * dzdx + double(j) * dzdy;
                uint64_t k = visibility_key(depth_for_key(d), key);
                uint idx = base + uint(i);
                if (PLAIN) {
                    if (held_key(idx) > k) vis[idx] = k;
                } else {
                    // no read first: the read is a loop of scalar loads on lavapipe, and a
                    // pixel that holds a nearer key is rare (one layer of large triangles);
                    // without it a frame took 1.02-1.30x less CPU time on the large-triangle
                    // scenes of bench/atomic_read.json (2k triangles of ~500 px, the
                    // 5k-triangle sphere at 1024² and 4096², the rock), the same bits
                    atomicMin(vis[idx], k);
                }
            }
            w0 += sx0; w1 += sx1; w2 += sx2;
        }
        e0 += sy0; e1 += sy1; e2 += sy2;
    }
}

#ifndef POLYSHADE_BLOCK_MASKS
#define POLYSHADE_BLOCK_MASKS 0
#endif
#if POLYSHADE_BLOCK_MASKS
// POLYSHADE_BLOCK_MASKS 1 (the host's choice on Mesa 22's lavapipe; 0 compiles raster_block's
// per-pixel loop, faster on Mesa 25's).
// The atomic write of a block, the costly part once per covered pixel: a
// cheap loop steps the edge functions over the block's pixel centres and
// sets bit 8 j + i (in two words) for each covered one, then the depth, the
// key and the atomicMin run once per set bit. lavapipe runs a SIMD group's
// loops for as many trips as its longest lane, so raster_block's loop ran
// the depth and the atomic's loop over the lanes (every lane masked where
// no centre of its block lies at that pixel) 64 times a block; this runs
// them as often as the group's fullest block has covered pixels. Each pixel
// gets the very depth raster_block gives it (the same expression of i and
// j), and the same atomicMin: the same bits.
void raster_block_masked(int64_t e0, int64_t e1, int64_t e2, int64_t sx0, int64_t sx1, int64_t sx2,
                         int64_t sy0, int64_t sy1, int64_t sy2, double z00, double dzdx, double dzdy, uint key,
                         int x0, int yb0, int rows, int cols, uint width) {
    // a block whose four corner centres pass all three edges (an edge function is linear) is covered
    // whole: its mask is every pixel's bit and it leaves the stepping loop at once (on lavapipe the
    // loop then makes one masked trip where no lane of the group steps)
    bool whole = edge_min(e0, sx0, sy0, cols, rows) >= 0l && edge_min(e1, sx1, sy1, cols, rows) >= 0l
                 && edge_min(e2, sx2, sy2, cols, rows) >= 0l;
    uint row_bits = (1u << uint(cols)) - 1u;
    uvec2 mask = whole ? uvec2(rows >= 4 ? row_bits * 0x01010101u : row_bits * (0x01010101u >> (32 - 8 * rows)),
                               rows > 4 ? row_bits * (0x01010101u >> (64 - 8 * rows)) : 0u)
                       : uvec2(0u);
    int j = whole ? rows : 0;
    while (j < rows) {
        int64_t w0 = e0, w1 = e1, w2 = e2;
        int i = 0;
        do {
            uint bit = 1u << uint(((j & 3) << 3) + i);
            bool covered = w0 >= 0l && w1 >= 0l && w2 >= 0l;
            if (covered) {
                if (j < 4) mask.x |= bit; else mask.y |= bit;
            }
            w0 += sx0; w1 += sx1; w2 += sx2;
        } while (++i < cols);
        e0 += sy0; e1 += sy1; e2 += sy2;
        ++j;
    }
#if ROW_READS
    uint touched = read_rows(vis_texels, x0, yb0, rows, width);
    if (pc.band_rows < 0) mask.x = touched;  // never (read_rows)
#endif
    if (mask.x != 0u || mask.y != 0u) {
        do {
            bool low = mask.x != 0u;
            int b = low ? findLSB(mask.x) : 32 + findLSB(mask.y);
            if (low) mask.x &= mask.x - 1u; else mask.y &= mask.y - 1u;
            int i = b & 7, j = b >> 3;
            double d = z00 + double(i) * dzdx + double(j) * dzdy;
            uint64_t k = visibility_key(depth_for_key(d), key);
            atomicMin(vis[uint(yb0 + j) * width + uint(x0 + i)], k);
        } while (mask.x != 0u || mask.y != 0u);
    }
}
#endif
#endif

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
        if (piece_first_pair(mid) <= pair) lo = mid; else hi = mid;
    }
    Piece piece = piece_at(lo);
    uint block = pair - piece.info.z;
    uint row = block / piece.info.y;
    uint col = block - row * piece.info.y;
    int x0 = (piece.b.z + int(col)) * PIECE_TILE;
    int yb0 = (piece.b.w + int(row)) * PIECE_TILE;
    int width = frame.size.x;
    ivec2 a = piece.a.xy, b = piece.a.zw, c = piece.b.xy;
    // exact integer edge functions at the block's first pixel centre, and
    // their exact steps one pixel right (sx) and one pixel down (sy)
    ivec2 p0 = pixel_centre(x0, yb0 + pc.band_y0);
    int64_t e0 = edge(b, c, p0) + edge_bias(b, c), e1 = edge(c, a, p0) + edge_bias(c, a),
            e2 = edge(a, b, p0) + edge_bias(a, b);
    int64_t sx0 = -256l * (int64_t(c.y) - int64_t(b.y)), sy0 = 256l * (int64_t(c.x) - int64_t(b.x));
    int64_t sx1 = -256l * (int64_t(a.y) - int64_t(c.y)), sy1 = 256l * (int64_t(a.x) - int64_t(c.x));
    int64_t sx2 = -256l * (int64_t(b.y) - int64_t(a.y)), sy2 = 256l * (int64_t(b.x) - int64_t(a.x));
    int rows = min(PIECE_TILE, pc.band_rows - yb0);
    int cols = min(PIECE_TILE, width - x0);
#if EXCLUSIVE_BLOCKS || MARK_SHADE_TILES
    bool touches = block_touched(e0, e1, e2, sx0, sx1, sx2, sy0, sy1, sy2, cols, rows);
#endif
#if MARK_SHADE_TILES && !COUNT_PASS
    if (touches) mark_shade_tiles(ivec4(x0, yb0, x0, yb0), width, pc.band_rows);
#endif
#if EXCLUSIVE_BLOCKS
    uint blocks_x = uint(width + PIECE_TILE - 1) / uint(PIECE_TILE);
    uint slot = uint(yb0 / PIECE_TILE) * blocks_x + uint(x0 / PIECE_TILE);
#if COUNT_PASS
    if (touches) atomicAdd(block_counts[slot], 1u);
    return;
#else
    if (!touches) return;
    // one kind of write a SIMD group: lavapipe runs both sides of a branch under a lane mask, so a
    // group of mixed lanes would pay for both loops (subgroupAll: the plain one only where every
    // lane's block is exclusive)
    bool exclusive = subgroupAll(block_count(slot) == 1u);
#endif
#endif
#if !COUNT_PASS
    int64_t area = edge(a, b, c);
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
#if EXCLUSIVE_BLOCKS
    // one loop a kind of write: the other runs one masked trip, not one a pixel
    if (exclusive)
        raster_block(e0, e1, e2, sx0, sx1, sx2, sy0, sy1, sy2, z00, dzdx, dzdy, key, x0, yb0, rows, cols,
                     uint(width), true);
    else
#endif
#if POLYSHADE_BLOCK_MASKS
        raster_block_masked(e0, e1, e2, sx0, sx1, sx2, sy0, sy1, sy2, z00, dzdx, dzdy, key, x0, yb0, rows, cols,
                            uint(width));
#else
        raster_block(e0, e1, e2, sx0, sx1, sx2, sy0, sy1, sy2, z00, dzdx, dzdy, key, x0, yb0, rows, cols,
                     uint(width), false);
#endif
#endif
}
