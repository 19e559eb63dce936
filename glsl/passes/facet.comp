#version 460
// Facet pass: one lane per triangle. Facing and culling, the near/far
// planes and the guard band (such triangles go to the clip list, for the
// CLIP_PASS variant), snapping to 1/256 px, bounding boxes; the triangles
// that draw go to the draw list. Its DRAW_PASS variant, over that list,
// writes the interpolation weights the shade pass needs and rasterizes small
// triangles right there; large ones are appended to the piece list for
// raster_large.comp. With LIGHT_AT_FACET, the lighting model runs there,
// once per facet.
#extension GL_GOOGLE_include_directive : require
#extension GL_EXT_samplerless_texture_functions : require
#extension GL_EXT_shader_explicit_arithmetic_types_int64 : require
#extension GL_EXT_shader_atomic_int64 : require
#extension GL_KHR_shader_subgroup_vote : require
#include "real.glsl"
#include "layouts.glsl"
#include "geometry.glsl"
#include "raster.glsl"
#include "lighting.glsl"
#include "vectors.glsl"
#include "words.glsl"

layout(local_size_x = 64) in;

layout(std140, binding = 0) uniform FrameBlock { FrameData frame; };
#if LIGHT_AT_FACET
#include "lights.glsl"
#endif
// FACET_TEXEL_READS 1 (the host's choice, ComputeScene._facet_texel_reads_fit):
// what a lane gathers (its face, its three clip positions, with flat lighting
// their shading positions) goes through uniform texel buffers. On lavapipe a
// texelFetch whose index differs between lanes is one vector gather, a
// storage-buffer read a loop over the lanes with a scalar load per component
// (docs/benchmarks.md, "The facet pass, reworked"). The bits are the same: a
// float64 is read as its two 32-bit words.
#ifndef FACET_TEXEL_READS
#define FACET_TEXEL_READS 0
#endif
#if FACET_TEXEL_READS
// vertex indices and (object | two_sided << 31)
layout(binding = 1) uniform utextureBuffer faces_texels;
// each clip position as two RGBA32UI texels: (x, y) and (z, w) as (low, high) words
layout(binding = 3) uniform utextureBuffer clip_texels;
uvec4 face_at(uint t) { return texelFetch(faces_texels, int(t)); }
dvec4 clip_at(uint v) {
    uvec4 xy = texelFetch(clip_texels, int(2u * v)), zw = texelFetch(clip_texels, int(2u * v + 1u));
    return dvec4(packDouble2x32(xy.xy), packDouble2x32(xy.zw), packDouble2x32(zw.xy), packDouble2x32(zw.zw));
}
#else
// vertex indices and (object | two_sided << 31)
layout(std430, binding = 1) readonly buffer Faces { uvec4 faces[]; };
layout(std430, binding = 3) readonly buffer Clip { dvec4 clip[]; };
uvec4 face_at(uint t) { return faces[t]; }
dvec4 clip_at(uint v) { return clip[v]; }
#endif
// SNAPPED_VERTICES 1 (the compute backend): the vertex pass's record of each
// vertex, its snapped screen position and outcode (vertex_codes.glsl), for the culling
#ifndef SNAPPED_VERTICES
#define SNAPPED_VERTICES 0
#endif
#if !CLIP_PASS && !DRAW_PASS
#include "vertex_codes.glsl"  // the outcodes of the culling, from either clip positions or records
#endif
#if SNAPPED_VERTICES && !CLIP_PASS && !DRAW_PASS
#if FACET_TEXEL_READS
layout(binding = 36) uniform utextureBuffer snapped_texels;
uvec2 snapped_at(uint v) { return texelFetch(snapped_texels, int(v)).xy; }
#else
layout(std430, binding = 36) readonly buffer SnappedVertices { uvec2 snapped_vertices[]; };
uvec2 snapped_at(uint v) { return snapped_vertices[v]; }
#endif
#endif
#if NEED_WEIGHTS
// three rows of interpolation weights per triangle; row0.w, row1.w = pixel origin
layout(std430, binding = 9) writeonly buffer TriShade { SREAL4_WORDS tri_shade[]; };
#endif
// bit 0 drawn, bit 1 back face (two-sided), bits 2.. fan-table base + 1
layout(std430, binding = 10) writeonly buffer TriFlags { uint tri_flags[]; };
#if SCREEN_INTERPOLATION
layout(std430, binding = 11) writeonly buffer FanShade { SREAL4_WORDS fan_shade[]; };
#endif
layout(std430, binding = 13) buffer Visibility { uint64_t vis[]; };
// ROW_READS 1 (the host's choice): before a small triangle's atomics, the first
// key of each row of its box is read through a uniform texel view of the
// visibility buffer (raster_small, and raster_large.comp's blocks)
#ifndef ROW_READS
#define ROW_READS 0
#endif
#if ROW_READS && (DRAW_PASS || CLIP_PASS)
layout(binding = 44) uniform utextureBuffer vis_texels;
#include "row_reads.glsl"
#endif
layout(std430, binding = 14) writeonly buffer Pieces { Piece pieces[]; };
layout(std430, binding = 15) buffer CountersBlock { Counters counters; };
#if LIGHT_AT_FACET
#if LIT
#if FACET_TEXEL_POSITIONS
layout(binding = 4) uniform textureBuffer shade_position_texels;
#define SHADE_POSITION(i) texelFetch(shade_position_texels, int(i))
#else
layout(std430, binding = 4) readonly buffer ShadePositions { sreal4 shade_positions[]; };
#define SHADE_POSITION(i) shade_positions[i]
#endif
#endif
layout(std430, binding = 12) writeonly buffer FacetColors { SREAL4_WORDS facet_colors[]; };
#endif

layout(std430, binding = 17) buffer ClipList { uint clip_list[]; };
// the triangles that draw, for the DRAW_PASS variant (room for every face: it cannot overflow)
layout(std430, binding = 28) buffer DrawList { uint draw_list[]; };
#if TILED
// rasterizer "tiled": small triangles go to the tile-binned rasterizer's list
#include "../tiles/append.glsl"
#endif
// MARK_SHADE_TILES 1 (the host's choice, with the shade tiles' list): the shade
// tiles that a small triangle's box meets are flagged, where it covers a pixel centre
#ifndef MARK_SHADE_TILES
#define MARK_SHADE_TILES 0
#endif
#if MARK_SHADE_TILES
#include "../shade/shade_tiles.glsl"
#endif

DECLARE_PUSH_CONSTANTS;

#if !CLIP_PASS
void append_to_clip_list(uint t) {
    uint slot = atomicAdd(counters.clip_count, 1u);
    if (slot < pc.clip_capacity) clip_list[slot] = t;
    else atomicOr(counters.overflow, 4u);
}
#endif

// Bounding boxes up to this many pixels on a side are rasterized by the
// facet lane itself (at most SMALL*SMALL iterations, far below lavapipe's
// 65,535-iteration limit); larger ones are split into tiles.
#ifndef SMALL_BOX
#define SMALL_BOX 16
#endif
// NARROW_RASTER 0 rasterizes every small triangle in int64 (raster_small's NARROW, to compare and time it)
#ifndef NARROW_RASTER
#define NARROW_RASTER 1
#endif
const int SMALL = SMALL_BOX;

#if NEED_WEIGHTS
// row2.w: the triangle's fan pieces in the fan table (0 unless clipped into
// more than one), which the payload pass's plane equations (PLANES) read
void write_rows(uint slot, dmat3 m, dvec2 origin, bool fan_table, double fans) {
    // rows of m (column-major storage): row k = (m[0][k], m[1][k], m[2][k]);
    // a common scale keeps fp16/fp32 entries in range and b = e / sum(e)
    // does not see it
    double s = 0.0lf;
    for (int k = 0; k < 3; ++k) s = max(s, max(abs(m[0][k]), max(abs(m[1][k]), abs(m[2][k]))));
    s = s > 0.0lf ? 1.0lf / s : 1.0lf;
    for (int k = 0; k < 3; ++k) {
        double extra = k == 0 ? origin.x : (k == 1 ? origin.y : fans);
        sreal4 row = sreal4(dvec4(m[0][k] * s, m[1][k] * s, m[2][k] * s, extra));
#if SCREEN_INTERPOLATION
        if (fan_table) { fan_shade[3 * slot + k] = SREAL4_TO_WORDS(row); continue; }
#endif
        tri_shade[3 * slot + k] = SREAL4_TO_WORDS(row);
    }
}

#endif

// Screen-space weights of a fan triangle, mapped back to the original
// vertices through the clipping weights: b = Bt * inverse(S) * (dx, dy, 1).
dmat3 screen_weights(dvec3 s0, dvec3 s1, dvec3 s2, dvec3 b0, dvec3 b1, dvec3 b2, dvec2 origin) {
    dmat3 S = dmat3(dvec3(s0.xy - origin, 1.0lf), dvec3(s1.xy - origin, 1.0lf), dvec3(s2.xy - origin, 1.0lf));
    if (determinant(S) == 0.0lf) return dmat3(0.0lf);
    return dmat3(b0, b1, b2) * inverse(S);
}

// Rasterizes a small triangle (its box of pixel centres at most SMALL_BOX on
// a side, not empty) into the visibility buffer. lavapipe runs 8 lanes as one
// SIMD group and every branch of it under a lane mask, so a loop costs its
// longest lane's trip count, and the costly per-pixel work (the float64
// depth, the key and the 64-bit atomicMin, a loop over the lanes) is what
// to run as seldom as possible. So the box is walked in
// chunks of rows: a cheap loop steps the three edge functions across the
// chunk and sets one bit per covered pixel centre, then the costly part runs
// once per set bit, not once per pixel of the box. Loops test at their end
// (do-while), so none runs an extra, all-masked trip.
//
// Exact integers throughout: the edge functions at the box's first pixel
// centre in int64 (guard band: |coordinates| < 2^30, every product < 2^62),
// stepped by the exact int64 steps one pixel right (sx) and one row down
// (sy); at a covered pixel they are evaluated again from the first one, in
// int64 (or int32, NARROW below), so the depth (w0 z0 + w1 z1 + w2 z2) / A takes the very values of
// edge(b, c, p), edge(c, a, p), edge(a, b, p): the same bits as one pixel at
// a time. Mask bit (row r of the chunk, column i) = r * 2^L + i, with 2^L the
// box width rounded up to a power of two (at most 32 for SMALL_BOX <= 32), so
// a chunk holds 32 >> L rows and a bit gives back its pixel by a shift and a
// mask. Trip counts: at most SMALL_BOX chunks, 32 pixels and 32 set bits a
// chunk (16 x (32 + 32) + 16 for SMALL_BOX 16), far below lavapipe's 65,535.
//
// NARROW (a constant at each call, so each call is compiled for one kind):
// the triangle's snapped extent is under NARROW_EXTENT (64 px) on both axes,
// so every edge function value at a pixel centre of its box, and its twice
// area, lie below 2^29 (two differences under 2^14 multiplied, twice; one
// pixel past the box, where the stepping ends a row, below 2^30): the
// coverage mask is then stepped in int32 and a covered pixel's values
// evaluated in int32 and converted to float64 from int32, the same integers
// and so the same bits, where int64 compares take two AVX2 registers for
// eight lanes, and int64 multiplies and int64 -> float64 conversions are
// emulated. A triangle clipped to a small box by the image border may be
// far larger and takes the int64 form.
const int NARROW_EXTENT = 64 * 256;

// The coverage bits of one chunk of `rows` rows of a box `bw` pixels wide:
// bit (row << L) + i for each pixel centre where the three biased edge
// functions are all >= 0, stepped by sx a pixel and sy a row from r (the
// chunk's first row), which is left at the row after the chunk. V: int64
// vectors, or int32 ones where every value fits (NARROW in raster_small).
#define DEFINE_COVERAGE_MASK(name, V) \
uint name(inout V r, V sx, V sy, int bw, int rows, int L) { \
    uint mask = 0u; \
    V w = r; \
    int i = 0, row = 0; \
    do { \
        if (all(greaterThanEqual(w, V(0)))) mask |= 1u << uint((row << L) + i); \
        w += sx; \
        if (++i == bw) { i = 0; ++row; r += sy; w = r; } \
    } while (row < rows); \
    return mask; \
}
DEFINE_COVERAGE_MASK(coverage_mask64, i64vec3)
DEFINE_COVERAGE_MASK(coverage_mask32, ivec3)

// Returns whether it covered a pixel centre.
bool raster_small(ivec2 a, ivec2 b, ivec2 c, int64_t area, dvec3 z, uint key, ivec4 box, bool NARROW) {
    double area_d = double(area);
    ivec2 p0 = pixel_centre(box.x, box.y);
    // unbiased edge functions at the first pixel centre; the coverage test adds the bias
    i64vec3 e = i64vec3(edge(b, c, p0), edge(c, a, p0), edge(a, b, p0));
    // their steps one pixel right (sx) and one row down (sy), from
    // E(u, v, p) = (v.x - u.x) (p.y - u.y) - (v.y - u.y) (p.x - u.x)
    i64vec3 sx = -256l * i64vec3(int64_t(c.y) - int64_t(b.y), int64_t(a.y) - int64_t(c.y), int64_t(b.y) - int64_t(a.y));
    i64vec3 sy = 256l * i64vec3(int64_t(c.x) - int64_t(b.x), int64_t(a.x) - int64_t(c.x), int64_t(b.x) - int64_t(a.x));
    // the same integers in int32, exact where NARROW
    ivec3 e32 = ivec3(e), sx32 = ivec3(sx), sy32 = ivec3(sy);
    int bw = box.z - box.x + 1, bh = box.w - box.y + 1;
    int L = bw <= 1 ? 0 : (bw <= 2 ? 1 : (bw <= 4 ? 2 : (bw <= 8 ? 3 : (bw <= 16 ? 4 : 5))));
    int chunk_rows = 32 >> L;
    uint width = uint(frame.size.x);
    // biased edge functions at the first pixel of the current row
    i64vec3 r64 = e + i64vec3(edge_bias(b, c), edge_bias(c, a), edge_bias(a, b));
    ivec3 r32 = ivec3(r64);
#if ROW_READS && (DRAW_PASS || CLIP_PASS)
    // the box's rows brought into the cache before its atomics (glsl/include/row_reads.glsl)
    uint touched = read_rows(vis_texels, box.x, box.y - pc.band_y0, bh, width);
    if (pc.band_rows < 0) area_d = double(touched);  // never
#endif
    int row0 = 0;  // first row of the chunk, relative to box.y
    bool covered = false;
    do {
        int rows = min(chunk_rows, bh - row0);
        uint mask;
        if (NARROW) mask = coverage_mask32(r32, sx32, sy32, bw, rows, L);
        else mask = coverage_mask64(r64, sx, sy, bw, rows, L);
        covered = covered || mask != 0u;
        if (mask != 0u) {
            do {
                int bit = findLSB(mask);
                mask &= mask - 1u;
                int di = bit & ((1 << L) - 1), dj = row0 + (bit >> L);
                dvec3 w;
                if (NARROW) w = dvec3(e32 + di * sx32 + dj * sy32);
                else w = dvec3(e + int64_t(di) * sx + int64_t(dj) * sy);
                uint64_t k = visibility_key(interpolate_depth(w, area_d, z), key);
                uint idx = uint(box.y + dj - pc.band_y0) * width + uint(box.x + di);
                // no read first: with one layer of small triangles nearly every
                // covered pixel takes the atomic anyway, and the read cost more
                // than the atomics it saved (measured, docs/benchmarks.md)
                atomicMin(vis[idx], k);
            } while (mask != 0u);
        }
        row0 += rows;
    } while (row0 < bh);
    return covered;
}

// A triangle snapped to 1/256 px, counter-clockwise on screen, with its
// depths, twice its area and the pixels whose centres its bounding box
// holds within the image and the band (empty: box.x > box.z or box.y > box.w).
struct Snapped { ivec2 a, b, c; dvec3 z; int64_t area; ivec2 lo, hi; ivec4 box; };

// The pixels whose centres lie in the snapped box [lo, hi], within the image and the band.
ivec4 pixel_box(ivec2 lo, ivec2 hi) {
    // pixel i is a candidate when its centre 256 i + 128 lies in [lo, hi]
    ivec4 box = ivec4((lo - 128 + 255) >> 8, (hi - 128) >> 8);
    return ivec4(max(box.x, 0), max(box.y, pc.band_y0),
                 min(box.z, frame.size.x - 1), min(box.w, pc.band_y0 + pc.band_rows - 1));
}

Snapped snap_triangle(dvec3 s0, dvec3 s1, dvec3 s2) {
    Snapped t;
    t.a = snap(s0.xy); t.b = snap(s1.xy); t.c = snap(s2.xy);
    t.z = dvec3(s0.z, s1.z, s2.z);
    t.area = edge(t.a, t.b, t.c);
    if (t.area < 0l) { ivec2 v = t.b; t.b = t.c; t.c = v; t.z = t.z.xzy; t.area = -t.area; }
    t.lo = min(t.a, min(t.b, t.c));
    t.hi = max(t.a, max(t.b, t.c));
    t.box = pixel_box(t.lo, t.hi);
    return t;
}

// True when the snapped triangle can cover no pixel centre of the band:
// zero snapped area, or no pixel centre in its box. Such a triangle needs
// neither weights nor (flat) a colour: no pixel will ever name it.
bool draws_nothing(Snapped t) {
    return t.area == 0l || t.box.x > t.box.z || t.box.y > t.box.w;
}

// Rasterize a snapped triangle here if small, else append it to the piece list.
void emit_snapped(Snapped t, uint key) {
    ivec2 a = t.a, b = t.b, c = t.c;
    dvec3 z = t.z;
    int64_t area = t.area;
    ivec4 box = t.box;
    if (box.z - box.x < SMALL && box.w - box.y < SMALL) {
#if TILED
        tiles_append_small(a, b, c, z, key);
        return;
#endif
        // one kind a SIMD group (lavapipe runs both sides of a branch under a lane mask; the
        // side no lane takes costs one masked trip of its loops)
        ivec2 extent = t.hi - t.lo;
        bool covered;
        if (subgroupAll(NARROW_RASTER != 0 && max(extent.x, extent.y) < NARROW_EXTENT))
            covered = raster_small(a, b, c, area, z, key, box, true);
        else
            covered = raster_small(a, b, c, area, z, key, box, false);
#if MARK_SHADE_TILES
        if (covered) mark_shade_tiles(box - ivec4(0, pc.band_y0, 0, pc.band_y0), frame.size.x, pc.band_rows);
#endif
        return;
    }
    // PIECE_TILE = 8: one raster_large lane per 8 x 8 block of the box
    int tx0 = box.x >> 3, ty0 = (box.y - pc.band_y0) >> 3;
    uint tiles_x = uint((box.z >> 3) - tx0 + 1), tiles_y = uint(((box.w - pc.band_y0) >> 3) - ty0 + 1);
    uint64_t old = atomicAdd(counters.pieces_pairs, (uint64_t(1) << 40) + uint64_t(tiles_x * tiles_y));
    uint index = uint(old >> 40);
    if (index >= pc.piece_capacity) { atomicOr(counters.overflow, 1u); return; }
    Piece piece;
    piece.z = dvec4(z, 0.0lf);
    piece.a = ivec4(a, b);
    piece.b = ivec4(c, tx0, ty0);
    piece.info = uvec4(key, tiles_x, uint(old & 0xFFFFFFFFFFul), tiles_y);
    pieces[index] = piece;
}

void emit_piece(dvec3 s0, dvec3 s1, dvec3 s2, uint key) {
    Snapped t = snap_triangle(s0, s1, s2);
    if (!draws_nothing(t)) emit_snapped(t, key);
}

#if CLIP_PASS
void emit_fan_triangle(dvec3 s0, dvec3 s1, dvec3 s2, uint key, dvec2 size) {
    if (!(beyond_guard(s0, size) || beyond_guard(s1, size) || beyond_guard(s2, size))) {
        emit_piece(s0, s1, s2, key);
        return;
    }
    dvec3 q[7];
    int m = clip_guard(s0, s1, s2, size, q);
    for (int j = 1; j < 6; ++j) {
        if (j + 1 >= m) break;
        emit_piece(q[0], q[j], q[j + 1], key);
    }
}
#endif

#if !CLIP_PASS && !DRAW_PASS
bool outside_one_plane(dvec4 c0, dvec4 c1, dvec4 c2) {
    return (outcode(c0) & outcode(c1) & outcode(c2)) != 0u;
}
#endif

#if NEED_WEIGHTS && !SCREEN_INTERPOLATION
// e_k = (r_{k+1} x r_{k+2}) . (xn, yn, 1), and (xn, yn, 1) = T (dx, dy, 1):
// the perspective-correct weights of the original triangle, whatever clipping did
dmat3 perspective_weights(dvec4 c0, dvec4 c1, dvec4 c2, dvec2 size, dvec2 origin) {
    dvec3 r0 = c0.xyw, r1 = c1.xyw, r2 = c2.xyw;
    dmat3 T = dmat3(dvec3(2.0lf / size.x, 0, 0), dvec3(0, -2.0lf / size.y, 0),
                    dvec3(2.0lf * origin.x / size.x - 1.0lf, 1.0lf - 2.0lf * origin.y / size.y, 1));
    return transpose(dmat3(cross(r1, r2), cross(r2, r0), cross(r0, r1))) * T;
}
#endif

// Weights are stored relative to a pixel near the visible part, so that
// fp16/fp32 evaluation does not cancel against huge offsets.
dvec2 weights_origin(dvec2 lo, dvec2 hi, dvec2 size) {
    return floor(0.5lf * (clamp(lo, dvec2(0), size) + clamp(hi, dvec2(0), size)));
}

// Flags for the shade pass and, with LIGHT_AT_FACET, the facet's colour.
// bit 0 drawn, bit 1 back face (two-sided), bits 2.. fan-table base + 1
uint drawn_flags(bool back, uint fan_base) {
    return 1u | (back ? 2u : 0u) | (fan_base << 2);
}

// With LIGHT_AT_FACET, the facet's colour.
void facet_color(uint t, uvec4 f, bool back) {
#if LIGHT_AT_FACET
    uint object = f.w & 0x7FFFFFFFu;
#if LIT
    sreal4 q0 = SHADE_POSITION(f.x), q1 = SHADE_POSITION(f.y), q2 = SHADE_POSITION(f.z);
    real3 p0 = TO_REAL3(q0.xyz), p1 = TO_REAL3(q1.xyz), p2 = TO_REAL3(q2.xyz);
    real3 center = CENTROID(p0, p1, p2);
    // from the stored corners (fp16: in float64, vectors.glsl), not from their float16 roundings
    real3 N = stored_face_normal(ireal3(q0.xyz), ireal3(q1.xyz), ireal3(q2.xyz));
    if (back) N = -N;
    real3 V = view_vector(-center, dvec4(frame.view_vector));
    real3 c = shade_point(center, N, V, object, TO_REAL3(frame.ambient.xyz), LIGHT_COUNTS(frame.lights));
#else
    real3 c = ambient_term(object, TO_REAL3(frame.ambient.xyz));
#endif
    facet_colors[t] = SREAL4_TO_WORDS(sreal4(clamp(c, R(0), R(1)), 0));
#endif
}

// Flags for the shade pass and, with LIGHT_AT_FACET, the facet's colour.
void finish_triangle(uint t, uvec4 f, bool back, uint fan_base) {
    tri_flags[t] = drawn_flags(back, fan_base);
    facet_color(t, f, back);
}

bool inside_near_far(dvec4 c) {
    return c.z + c.w >= 0.0lf && c.w - c.z >= 0.0lf;
}

#if !CLIP_PASS && !DRAW_PASS
// The facet pass's culling from the float64 clip positions: whether the
// triangle goes to the clip list (clipped) or draws in the draw variant (draws).
void cull_exact(uvec4 f, inout bool clipped, inout bool draws) {
    dvec4 c0 = clip_at(f.x), c1 = clip_at(f.y), c2 = clip_at(f.z);
    dvec2 size = dvec2(frame.size.xy);
    if (outside_one_plane(c0, c1, c2)) return;
    // homogeneous orientation: valid even with vertices behind the eye
    double det = determinant(dmat3(c0.xyw, c1.xyw, c2.xyw));
    bool back = det < 0.0lf;
    if (det == 0.0lf || (back && (f.w >> 31) == 0u)) return;
    // The common case, in this pass. A triangle that crosses the near or
    // far plane or leaves the guard band goes to the clip list instead:
    // the clipper's local arrays, merely present in a shader, cost
    // lavapipe more than the whole rest of this pass (measured: 150 ms
    // against 65 ms for 80k triangles at 1024^2), so they live in a
    // variant of their own.
    dvec3 s0 = to_screen(c0, size), s1 = to_screen(c1, size), s2 = to_screen(c2, size);
    clipped = !(inside_near_far(c0) && inside_near_far(c1) && inside_near_far(c2))
              || beyond_guard(s0, size) || beyond_guard(s1, size) || beyond_guard(s2, size);
    // most triangles of a mesh finer than the pixels cover no pixel
    // centre: they get neither weights nor (flat) lighting
    draws = !clipped && !draws_nothing(snap_triangle(s0, s1, s2));
}

#if SNAPPED_VERTICES
// The same decisions from the vertex pass's records (vertex_codes.glsl):
// three 8-byte reads and integer arithmetic, where cull_exact reads three
// float64 clip positions and makes nine float64 divisions. Where the records
// do not settle a triangle, it goes to the pass that decides it exactly
// anyway: the draw variant (which computes the determinant for the flags)
// or the clip variant (which computes it and clips). On lavapipe a branch
// costs its SIMD group whether or not a lane takes it, so cull_exact here,
// even for the few triangles that need it, would cost every group.
//
//   - A vertex not plain (past near or far, beyond the guard band; behind
//     the eye or not finite, which no camera of polyshade's makes of
//     coordinates within the scene limits): culled where all three are and
//     their outcodes share a plane (outside_one_plane), else the clip list,
//     whose pass culls by the determinant and facing as cull_exact does, then
//     clips (a triangle with a plain vertex beyond the same plane, which
//     cull_exact culls, is culled there by its clipping).
//   - Three plain vertices: the triangle is not clipped, and the records
//     hold the snapped corners snap_triangle computes from the same float64
//     values, so its box, and whether it holds a pixel centre, come from
//     them exactly. A box without one draws nothing, whatever the facing.
//   - Else the facing: with every w > 0, det(c0.xyw, c1.xyw, c2.xyw) =
//     w0 w1 w2 det(NDC corners, 1), and the screen map scales NDC by
//     (W/2, -H/2), so the float64 determinant has the sign opposite to the
//     exact screen area A of the unsnapped corners, unless its rounding
//     flips it. Snapping moves a corner by at most 1/2 unit (1/256 px) an
//     axis (the float64 screen mapping adds less than 2^-20 unit within the
//     guard band), which moves the area by at most (1 + 2^-19) (|e1|_1 +
//     |e2|_1) + 5 (E the snapped area, e1, e2 the snapped edges from the
//     first corner);
//     the determinant's relative rounding error is below 32 2^-53 M^2 / |A|,
//     M the largest distance of a corner from the image centre along an
//     axis. So where |E| > 2 (|e1|_1 + |e2|_1) + 64 + M^2 / 2^40, A has the
//     sign of E, |A| > M^2 / 2^40, and the float64 determinant is not zero
//     and has the sign of -E: back = E > 0, and the triangle draws unless a
//     one-sided back face. A triangle below that bound goes to the draw list:
//     the draw variant drops it where the determinant is zero or it is a
//     culled back face, as cull_exact would have. The bound's steps, and
//     its check in exact arithmetic: docs/rasterization.md, "Culling from
//     snapped vertices".
void cull_snapped(uvec4 f, inout bool clipped, inout bool draws) {
    uvec2 r0 = snapped_at(f.x), r1 = snapped_at(f.y), r2 = snapped_at(f.z);
    if (r0.x == NOT_PLAIN || r1.x == NOT_PLAIN || r2.x == NOT_PLAIN) {
        // beyond one plane (the three codes' AND, where every vertex has one) or the clip pass
        clipped = !(r0.x == NOT_PLAIN && r1.x == NOT_PLAIN && r2.x == NOT_PLAIN
                    && (r0.y & r1.y & r2.y & CODE_OUTSIDE) != 0u);
        return;
    }
    ivec2 a = ivec2(r0.xy), b = ivec2(r1.xy), c = ivec2(r2.xy);
    ivec4 box = pixel_box(min(a, min(b, c)), max(a, max(b, c)));
    if (box.x > box.z || box.y > box.w) return;
    int64_t area = edge(a, b, c);
    i64vec2 e1 = i64vec2(b - a), e2 = i64vec2(c - a);
    int64_t spread = abs(e1.x) + abs(e1.y) + abs(e2.x) + abs(e2.y);
    ivec2 centre = frame.size.xy * 128;
    ivec2 d = max(abs(a - centre), max(abs(b - centre), abs(c - centre)));
    int64_t m = int64_t(max(d.x, d.y));
    bool settled = abs(area) > 2l * spread + 64l + ((m * m) >> 40);
    draws = !settled || !(area > 0l && (f.w >> 31) == 0u);
}
#endif
#endif

void main() {
    uint id = gl_GlobalInvocationID.x + gl_GlobalInvocationID.y * gl_NumWorkGroups.x * gl_WorkGroupSize.x;
#if CLIP_PASS
    if (id >= min(counters.clip_count, pc.clip_capacity)) return;
    uint t = clip_list[id];
#elif DRAW_PASS
    if (id >= counters.draw_count) return;
    uint t = draw_list[id];
#else
    uint t = id;
    if (t >= uint(frame.size.z)) return;
#endif
    uvec4 f = face_at(t);
    dvec2 size = dvec2(frame.size.xy);
#if DRAW_PASS
    dvec4 c0 = clip_at(f.x), c1 = clip_at(f.y), c2 = clip_at(f.z);
    // A triangle the facet pass found to draw: the same orientation, screen
    // positions and snapping again (the same code, so the same bits), then
    // its weights, flags, (flat) colour and raster.
    double det = determinant(dmat3(c0.xyw, c1.xyw, c2.xyw));
    bool back = det < 0.0lf;
    dvec3 s0 = to_screen(c0, size), s1 = to_screen(c1, size), s2 = to_screen(c2, size);
    Snapped snapped = snap_triangle(s0, s1, s2);
#if SNAPPED_VERTICES
    // the culling left the facing of a few triangles to this determinant (cull_snapped): cull_exact's tests
    if (det == 0.0lf || (back && (f.w >> 31) == 0u) || draws_nothing(snapped)) return;
#endif
    dvec2 origin = weights_origin(min(s0.xy, min(s1.xy, s2.xy)), max(s0.xy, max(s1.xy, s2.xy)), size);
#if NEED_WEIGHTS && SCREEN_INTERPOLATION
    write_rows(t, screen_weights(s0, s1, s2, dvec3(1, 0, 0), dvec3(0, 1, 0), dvec3(0, 0, 1), origin), origin, false, 0.0lf);
#elif NEED_WEIGHTS
    write_rows(t, perspective_weights(c0, c1, c2, size, origin), origin, false, 0.0lf);
#endif
    finish_triangle(t, f, back, 0u);
    emit_snapped(snapped, (chunk_first_face(frame) + t) << 2);
#elif !CLIP_PASS
    // Culling only: a triangle that draws is appended to the draw list, and
    // the DRAW_PASS variant, dispatched over that list, does the rest. On
    // lavapipe a SIMD group of 8 lanes runs every branch under a lane mask,
    // so here the weights, the lighting and the raster would cost every
    // group, most of which (back faces, triangles between pixel centres)
    // draw nothing; there they cost only the groups of triangles that draw.
    // No store of the flags here (the clear sets them to 0, the draw and clip
    // variants set those of the triangles they draw) and one append site
    // each: every store and atomic is a loop over the lanes, run whether or
    // not a lane takes its branch.
    bool clipped = false, draws = false;
#if SNAPPED_VERTICES
    cull_snapped(f, clipped, draws);
#else
    cull_exact(f, clipped, draws);
#endif
    if (clipped) append_to_clip_list(t);
    if (draws) draw_list[atomicAdd(counters.draw_count, 1u)] = t;
#else
    dvec4 c0 = clip_at(f.x), c1 = clip_at(f.y), c2 = clip_at(f.z);
    // homogeneous orientation: valid even with vertices behind the eye
    double det = determinant(dmat3(c0.xyw, c1.xyw, c2.xyw));
    if (det == 0.0lf) return;
    bool back = det < 0.0lf;
    if (back && (f.w >> 31) == 0u) return;
    dvec4 P[5];
    dvec3 B[5];
    int n = clip_near_far(c0, c1, c2, P, B);
    if (n < 3) return;
    dvec3 S[5];
    dvec2 lo = dvec2(1e300), hi = dvec2(-1e300);
    for (int i = 0; i < 5; ++i) {
        if (i >= n) break;
        S[i] = to_screen(P[i], size);
        lo = min(lo, S[i].xy);
        hi = max(hi, S[i].xy);
    }
    dvec2 origin = weights_origin(lo, hi, size);

    uint fan_base = 0u;
#if NEED_WEIGHTS && SCREEN_INTERPOLATION
    write_rows(t, screen_weights(S[0], S[1], S[2], B[0], B[1], B[2], origin), origin, false, double(max(n - 3, 0)));
    if (n > 3) {
        fan_base = atomicAdd(counters.fan_count, uint(n - 3));
        if (fan_base + uint(n - 3) > pc.fan_capacity) { atomicOr(counters.overflow, 2u); return; }
        for (int k = 1; k < 3; ++k) {
            if (k + 2 >= n) break;
            write_rows(fan_base + uint(k - 1),
                       screen_weights(S[0], S[k + 1], S[k + 2], B[0], B[k + 1], B[k + 2], origin), origin, true, 0.0lf);
        }
        fan_base += 1u;
    }
#elif NEED_WEIGHTS
    write_rows(t, perspective_weights(c0, c1, c2, size, origin), origin, false, 0.0lf);
#endif
    finish_triangle(t, f, back, fan_base);
    for (int k = 0; k < 3; ++k) {
        if (k + 2 >= n) break;
        emit_fan_triangle(S[0], S[k + 1], S[k + 2], ((chunk_first_face(frame) + t) << 2) | uint(k), size);
    }
#endif
}
