#version 460
// Tile raster: each subgroup of 8 lanes owns one 8 x 8 tile with a
// non-empty list (a workgroup holds eight, from the scan's list of busy
// tiles) and walks one SEGMENT of its list; a lane owns
// one column of the tile, 8 pixels. Each lane loads one entry of the list
// and sets up its triangle for the tile (edge functions at the tile's first
// pixel centre, their steps, the depth plane); the subgroup then walks those
// triangles with subgroupShuffle (32-bit values only: lavapipe's 64-bit
// shuffle was 9x slower here), every lane testing its 8 pixels against
// each, so the loop reads registers, not memory. The nearest depth and key
// per pixel are kept in registers and written once: a plain store where
// the tile's list is one segment, one atomicMin per pixel and segment
// otherwise. lavapipe runs a loop's body at least once, under an empty mask
// where no lane enters it, and both sides of every branch: so there is one
// walk for every kind of triangle (flags pick the depth formula), and no
// workgroup for a tile without triangles.
//
// Bit for bit the atomic rasterizer's coverage and depth: an edge value at
// a pixel is round(E + i sx + j sy) with E the exact int64 value at the
// tile's first pixel centre held as hi + lo (hi = double(E), lo the exact
// rest), computed hi + (lo + i sx + j sy): the bracket is exact, so one
// rounding gives double() of the exact integer, as the facet pass converts
// it, and its sign tests are exact. A small triangle's depth is the facet
// pass's direct (w0 z0 + w1 z1 + w2 z2) / A, a large one's the plane
// raster_large.comp evaluates from its 8 x 8 block's first pixel: a tile is
// that block.
#extension GL_GOOGLE_include_directive : require
#extension GL_EXT_shader_explicit_arithmetic_types_int64 : require
#extension GL_EXT_shader_atomic_int64 : require
#extension GL_EXT_control_flow_attributes : require
#extension GL_KHR_shader_subgroup_basic : require
#extension GL_KHR_shader_subgroup_shuffle : require
#extension GL_KHR_shader_subgroup_arithmetic : require
#include "layouts.glsl"
#include "raster.glsl"
#include "tiles.glsl"

layout(local_size_x = 8, local_size_y = 8) in;

layout(std140, binding = 0) uniform FrameBlock { FrameData frame; };
layout(std430, binding = 13) buffer Visibility { uint64_t vis[]; };
layout(std430, binding = 14) readonly buffer Pieces { Piece pieces[]; };
layout(std430, binding = 22) readonly buffer SmallTris { SmallTri small_tris[]; };
layout(std430, binding = 23) readonly buffer Tiles { uvec4 tiles[]; };
layout(std430, binding = 25) readonly buffer Entries { uint entries[]; };
layout(std430, binding = 26) readonly buffer TileCountersBlock { TileCounters tile_counters; };
layout(std430, binding = 29) readonly buffer BusyTiles { uint busy_tiles[]; };  // the tiles with entries

DECLARE_TILE_PUSH;

// flags of a set-up triangle
const uint T_LARGE = 1u;  // depth from the block's plane (else direct)
const uint T_FULL = 2u;   // every pixel centre of the tile is covered
const uint T_NONE = 4u;   // no triangle (past the end of this tile's list)
// bits 8, 9, 10: edge k is not top-left (its pixels need w_k >= 1, else w_k >= 0)

double shuffle64(double x, uint lane) {
    return packDouble2x32(subgroupShuffle(unpackDouble2x32(x), lane));
}

// per lane: the nearest depth bits and key of each of its 8 pixels (rows)
uint best_depth[TILE], best_key[TILE];

void main() {
    uint item = (gl_WorkGroupID.x + gl_WorkGroupID.y * 65535u) * 8u + gl_LocalInvocationID.y;
    bool busy = item < tile_counters.busy_tiles;
    uint tile = busy ? busy_tiles[item] : 0u;
    // per tile: entries; where they start
    uint count = busy ? tiles[2u * tile].x : 0u, base = busy ? tiles[2u * tile + 1u].w : 0u;
    uint first = gl_WorkGroupID.z * SEGMENT;
    uint last = min(count, first + SEGMENT);
    // the lanes of one tile are 8 consecutive lanes of a subgroup (lavapipe's
    // subgroups are 8 wide); a wider subgroup walks the longest of its tiles' lists
    uint walk_last = subgroupMax(last);
    if (walk_last <= first) return;
    bool several = count > SEGMENT;

    ivec2 t2 = ivec2(int(tile % tp.tiles_x), int(tile / tp.tiles_x));
    ivec2 p0 = tile_corner(t2, tp.band_y0);
    ivec2 q0 = pixel_centre(p0.x, p0.y);
    uint lx = gl_LocalInvocationID.x;
    double dx = double(lx);
    uint group = gl_SubgroupInvocationID & ~7u;

    [[unroll]] for (int r = 0; r < TILE; ++r) { best_depth[r] = 0xFFFFFFFFu; best_key[r] = 0xFFFFFFFFu; }
    for (uint i0 = first; i0 < walk_last; i0 += 8u) {
        // --- this lane's entry, set up for the tile
        bool valid = i0 + lx < last;
        uint e = entries[base + min(i0 + lx, max(last, 1u) - 1u)];
        uint index = e & ENTRY_INDEX;
        bool large = (e & ENTRY_LARGE) != 0u;
        ivec2 a, b, c;
        dvec3 z;
        uint key;
        if (large) {
            Piece p = pieces[index];
            a = p.a.xy; b = p.a.zw; c = p.b.xy; z = p.z.xyz; key = p.info.x;
        } else {
            SmallTri s = small_tris[index];
            a = s.ab.xy; b = s.ab.zw; c = s.c.xy; z = s.z.xyz; key = uint(s.c.z);
        }
        int64_t E0 = edge(b, c, q0), E1 = edge(c, a, q0), E2 = edge(a, b, q0);
        dvec3 h_ = dvec3(double(E0), double(E1), double(E2));
        ivec3 lo_ = ivec3(int(E0 - int64_t(h_.x)), int(E1 - int64_t(h_.y)), int(E2 - int64_t(h_.z)));
        // the edge u -> v: one pixel right adds -256 (v.y - u.y), one down 256 (v.x - u.x)
        ivec3 ey = ivec3(c.y - b.y, a.y - c.y, b.y - a.y), ex = ivec3(c.x - b.x, a.x - c.x, b.x - a.x);
        uint flags = (large ? T_LARGE : 0u) | ((e & ENTRY_FULL) != 0u ? T_FULL : 0u) | (valid ? 0u : T_NONE)
                   | (edge_bias(b, c) != 0l ? 0x100u : 0u) | (edge_bias(c, a) != 0l ? 0x200u : 0u)
                   | (edge_bias(a, b) != 0l ? 0x400u : 0u);
        dvec4 D;
        double area = double(edge(a, b, c));
        if (large) {
            // raster_large.comp's plane, from this block's first pixel centre
            double inv = 1.0lf / area;
            dvec3 sx = -256.0lf * dvec3(ey), sy = 256.0lf * dvec3(ex);
            D = dvec4((h_.x * z.x + h_.y * z.y + h_.z * z.z) * inv,
                      (sx.x * z.x + sx.y * z.y + sx.z * z.z) * inv,
                      (sy.x * z.x + sy.y * z.y + sy.z * z.z) * inv, 0.0lf);
        } else {
            D = dvec4(z, area);
        }

        // --- walk them: every lane tests its 8 pixels against each
        for (uint j = 0u; j < 8u; ++j) {
            if (i0 + j >= walk_last) break;
            uint from = group + j;
            uint f = subgroupShuffle(flags, from);
            uint k = subgroupShuffle(key, from);
            dvec3 h = dvec3(shuffle64(h_.x, from), shuffle64(h_.y, from), shuffle64(h_.z, from));
            dvec3 l = dvec3(subgroupShuffle(lo_, from));
            dvec3 sx = -256.0lf * dvec3(subgroupShuffle(ey, from)), sy = 256.0lf * dvec3(subgroupShuffle(ex, from));
            dvec4 d4 = dvec4(shuffle64(D.x, from), shuffle64(D.y, from), shuffle64(D.z, from), shuffle64(D.w, from));
            dvec3 need = dvec3((f & 0x100u) != 0u ? 1.0lf : 0.0lf, (f & 0x200u) != 0u ? 1.0lf : 0.0lf,
                               (f & 0x400u) != 0u ? 1.0lf : 0.0lf);
            bool full = (f & T_FULL) != 0u, none = (f & T_NONE) != 0u, plane = (f & T_LARGE) != 0u;
            dvec3 cw = l + dx * sx;  // exact: the bracket of hi + (lo + i sx + j sy)
            double zx = d4.x + dx * d4.y;
            [[unroll]] for (int r = 0; r < TILE; ++r) {
                dvec3 w = h + cw;
                bool inside = !none && (full || all(greaterThanEqual(w, need)));
                double depth = plane ? zx + double(r) * d4.z : (w.x * d4.x + w.y * d4.y + w.z * d4.z) / d4.w;
                uint db = floatBitsToUint(depth_for_key(depth));
                // (db, k) < (best_depth, best_key) as the 64-bit key compares, in 32-bit halves
                if (inside && (db < best_depth[r] || (db == best_depth[r] && k < best_key[r]))) {
                    best_depth[r] = db;
                    best_key[r] = k;
                }
                cw += sy;
            }
        }
    }

    int x = p0.x + int(lx);
    if (!busy || last <= first || x >= frame.size.x) return;
    [[unroll]] for (int r = 0; r < TILE; ++r) {
        int y = t2.y * TILE + r;  // within the band
        uint64_t best = (uint64_t(best_depth[r]) << 32) | uint64_t(best_key[r]);
        if (y >= tp.band_rows || best == VIS_EMPTY) continue;
        uint idx = uint(y) * uint(frame.size.x) + uint(x);
        if (several) {
            if (vis[idx] > best) atomicMin(vis[idx], best);
        } else {
            // the only workgroup of this tile in this dispatch; other chunks ran before, behind a barrier
            vis[idx] = min(vis[idx], best);
        }
    }
}
