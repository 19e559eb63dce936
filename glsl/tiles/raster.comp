#version 460
// Tile raster: one 8 x 8 workgroup per tile (and per SEGMENT of its list),
// one pixel a lane. The lanes of a subgroup each load one entry of the
// tile's list and set up its triangle for this tile (edge functions at the
// tile's first pixel centre, their steps, the depth plane); the subgroup
// then walks those triangles with subgroupShuffle, every lane testing its
// own pixel, so the loop reads registers, not memory. The nearest key is
// kept in a register and written once: a plain store where the tile's list
// is one segment, one atomicMin per pixel and segment otherwise.
//
// Bit for bit the atomic rasterizer's coverage and depth: edge functions
// are the same integers (exact in float64 below 2^53, in int64 above), a
// small triangle's depth is the direct (w0 z0 + w1 z1 + w2 z2) / A of the
// facet pass, a large one's the plane raster_large.comp evaluates from its
// 8 x 8 block's first pixel, and a tile is that block.
#extension GL_GOOGLE_include_directive : require
#extension GL_EXT_shader_explicit_arithmetic_types_int64 : require
#extension GL_EXT_shader_atomic_int64 : require
#extension GL_KHR_shader_subgroup_basic : require
#extension GL_KHR_shader_subgroup_shuffle : require
#include "layouts.glsl"
#include "raster.glsl"
#include "tiles.glsl"

layout(local_size_x = 8, local_size_y = 8) in;

layout(std140, binding = 0) uniform FrameBlock { FrameData frame; };
layout(std430, binding = 13) buffer Visibility { uint64_t vis[]; };
layout(std430, binding = 14) readonly buffer Pieces { Piece pieces[]; };
layout(std430, binding = 22) readonly buffer SmallTris { SmallTri small_tris[]; };
layout(std430, binding = 23) readonly buffer Tiles { uvec2 tiles[]; };  // per tile: entry count, end of its entries
layout(std430, binding = 25) readonly buffer Entries { uint entries[]; };

DECLARE_TILE_PUSH;

// flags of a set-up triangle
const uint T_LARGE = 1u;  // depth from the block's plane (else direct)
const uint T_WIDE = 2u;   // edge values past 2^52: W holds int64 bits, evaluated in int64
const uint T_FULL = 4u;   // every pixel centre of the tile is covered
// bits 8, 9, 10: edge k is not top-left (its pixel needs w_k >= 1, else w_k >= 0)

void main() {
    uint tile = gl_WorkGroupID.x + gl_WorkGroupID.y * 65535u;
    if (tile >= tp.tiles_x * tp.tiles_y) return;
    uint count = tiles[tile].x;
    uint first = gl_WorkGroupID.z * SEGMENT;
    if (first >= count) return;
    uint n = min(count - first, SEGMENT);
    uint base = tiles[tile].y - count + first;  // the fill pass left the cursor at the list's end
    bool several = count > SEGMENT;

    ivec2 t2 = ivec2(int(tile % tp.tiles_x), int(tile / tp.tiles_x));
    ivec2 p0 = tile_corner(t2, tp.band_y0);
    ivec2 q0 = pixel_centre(p0.x, p0.y);
    uint lx = gl_LocalInvocationID.x, ly = gl_LocalInvocationID.y;
    double dx = double(lx), dy = double(ly);
    int64_t ix = int64_t(lx), iy = int64_t(ly);
    uint lane = gl_SubgroupInvocationID, size = gl_SubgroupSize;

    uint64_t best = VIS_EMPTY;
    for (uint i0 = 0u; i0 < n; i0 += size) {
        // --- this lane's entry, set up for the tile
        uint e = entries[base + min(i0 + lane, n - 1u)];
        uint index = e & ENTRY_INDEX;
        ivec2 a, b, c;
        dvec3 z;
        uint key;
        bool large = (e & ENTRY_LARGE) != 0u;
        if (large) {
            Piece p = pieces[index];
            a = p.a.xy; b = p.a.zw; c = p.b.xy; z = p.z.xyz; key = p.info.x;
        } else {
            SmallTri s = small_tris[index];
            a = s.ab.xy; b = s.ab.zw; c = s.c.xy; z = s.z.xyz; key = uint(s.c.z);
        }
        int64_t E0 = edge(b, c, q0), E1 = edge(c, a, q0), E2 = edge(a, b, q0);
        int64_t area = edge(a, b, c);
        // one pixel right adds -256 (v.y - u.y), one down 256 (v.x - u.x), for the edge u -> v
        int64_t X0 = -256l * (int64_t(c.y) - int64_t(b.y)), Y0 = 256l * (int64_t(c.x) - int64_t(b.x));
        int64_t X1 = -256l * (int64_t(a.y) - int64_t(c.y)), Y1 = 256l * (int64_t(a.x) - int64_t(c.x));
        int64_t X2 = -256l * (int64_t(b.y) - int64_t(a.y)), Y2 = 256l * (int64_t(b.x) - int64_t(a.x));
        uint flags = (large ? T_LARGE : 0u) | ((e & ENTRY_FULL) != 0u ? T_FULL : 0u)
                   | (edge_bias(b, c) != 0l ? 0x100u : 0u) | (edge_bias(c, a) != 0l ? 0x200u : 0u)
                   | (edge_bias(a, b) != 0l ? 0x400u : 0u);
        // every edge value of the tile within 2^53: the float64 sums below are exact
        int64_t reach = 8l * max(abs(X0) + abs(Y0), max(abs(X1) + abs(Y1), abs(X2) + abs(Y2)));
        bool wide = max(abs(E0), max(abs(E1), abs(E2))) + reach >= (1l << 52);
        if (wide) flags |= T_WIDE;
        dvec3 W = wide ? dvec3(int64BitsToDouble(E0), int64BitsToDouble(E1), int64BitsToDouble(E2))
                       : dvec3(double(E0), double(E1), double(E2));
        dvec3 SX = dvec3(double(X0), double(X1), double(X2)), SY = dvec3(double(Y0), double(Y1), double(Y2));
        dvec4 D;
        if (large) {
            // raster_large.comp's plane, from this block's first pixel centre
            double inv = 1.0lf / double(area);
            D = dvec4((double(E0) * z.x + double(E1) * z.y + double(E2) * z.z) * inv,
                      (double(X0) * z.x + double(X1) * z.y + double(X2) * z.z) * inv,
                      (double(Y0) * z.x + double(Y1) * z.y + double(Y2) * z.z) * inv, 0.0lf);
        } else {
            D = dvec4(z, double(area));
        }

        // --- walk them: every lane tests its pixel against each
        uint m = min(size, n - i0);
        for (uint j = 0u; j < m; ++j) {
            uint f = subgroupShuffle(flags, j);
            dvec3 w = subgroupShuffle(W, j);
            dvec3 sx = subgroupShuffle(SX, j), sy = subgroupShuffle(SY, j);
            dvec4 d4 = subgroupShuffle(D, j);
            uint k = subgroupShuffle(key, j);
            dvec3 ww;
            bool inside;
            if ((f & T_WIDE) == 0u) {
                ww = w + (dx * sx + dy * sy);
                dvec3 need = dvec3((f & 0x100u) != 0u ? 1.0lf : 0.0lf, (f & 0x200u) != 0u ? 1.0lf : 0.0lf,
                                   (f & 0x400u) != 0u ? 1.0lf : 0.0lf);
                inside = all(greaterThanEqual(ww, need));
            } else {
                i64vec3 iw = i64vec3(doubleBitsToInt64(w.x), doubleBitsToInt64(w.y), doubleBitsToInt64(w.z))
                           + ix * i64vec3(sx) + iy * i64vec3(sy);
                i64vec3 need = i64vec3((f & 0x100u) != 0u ? 1l : 0l, (f & 0x200u) != 0u ? 1l : 0l,
                                       (f & 0x400u) != 0u ? 1l : 0l);
                inside = all(greaterThanEqual(iw, need));
                ww = dvec3(iw);
            }
            inside = inside || (f & T_FULL) != 0u;
            double depth = (f & T_LARGE) != 0u ? d4.x + dx * d4.y + dy * d4.z
                                               : (ww.x * d4.x + ww.y * d4.y + ww.z * d4.z) / d4.w;
            uint64_t vk = visibility_key(depth_for_key(depth), k);
            if (inside && vk < best) best = vk;
        }
    }

    int x = p0.x + int(lx), y = t2.y * TILE + int(ly);  // y within the band
    if (x >= frame.size.x || y >= tp.band_rows || best == VIS_EMPTY) return;
    uint idx = uint(y) * uint(frame.size.x) + uint(x);
    if (several) {
        if (vis[idx] > best) atomicMin(vis[idx], best);
    } else {
        // the only workgroup of this tile in this dispatch; other chunks ran before, behind a barrier
        vis[idx] = min(vis[idx], best);
    }
}
