#version 460
// Payload pass: one lane per listed triangle, after the facet and clip
// passes, dispatched indirectly over the draw list and then the clip list
// (glsl/passes/setup.comp), not over every face: on a fine mesh most faces
// are culled, and a lane per face would run its gathers masked for them.
// Every triangle the facet pass drew (tri_flags bit 0: the draw-list and
// clip-list entries the draw and clip variants kept) gets the values its
// shade pass would otherwise gather from its corners for each run of
// pixels (glsl/shade/gather.glsl), stored as three rows a triangle, so that
// a shade lane's triangle load is a few fetches indexed by the triangle
// with no faces -> vertex indirection:
//   Phong    tri_points  (p0, object) (h1, back) (h2, 0)
//            tri_normals (n0, Nf.x) (m1, Nf.y) (m2, Nf.z)   Nf: the stored face normal
//                                                         (the short-normal fallback)
//   Gouraud  tri_colors  (c0, 0) (c1 - c0, 0) (c2 - c0, 0)
// Every value is stored in the type it is computed in (sreal4 holds ireal
// and real exactly): the shade pass reads back the very bits.
#extension GL_GOOGLE_include_directive : require
#extension GL_EXT_samplerless_texture_functions : require
#extension GL_EXT_shader_explicit_arithmetic_types_int64 : require
#include "real.glsl"
#include "layouts.glsl"
#include "vectors.glsl"
#include "words.glsl"
#include "../shade/texel.glsl"

layout(local_size_x = 64) in;

layout(std140, binding = 0) uniform FrameBlock { FrameData frame; };
TEXEL_U4(1, Faces, faces);
TEXEL_U1(10, TriFlags, tri_flags);
layout(std430, binding = 15) readonly buffer CountersBlock { Counters counters; };
layout(std430, binding = 17) readonly buffer ClipList { uint clip_list[]; };
layout(std430, binding = 28) readonly buffer DrawList { uint draw_list[]; };
DECLARE_PUSH_CONSTANTS;
#if LIGHT_AT_VERTEX
TEXEL_F4(6, Colors, colors);
#else
TEXEL_F4(4, ShadePositions, shade_positions);
TEXEL_F4(5, Normals, normals);
#endif
#ifndef PLANES
#define PLANES 0
#endif
#if !PLANES
#if LIGHT_AT_VERTEX
layout(std430, binding = 27) writeonly buffer TriColors { SREAL4_WORDS tri_colors[]; };
#else
layout(std430, binding = 19) writeonly buffer TriPoints { SREAL4_WORDS tri_points[]; };
layout(std430, binding = 24) writeonly buffer TriNormals { SREAL4_WORDS tri_normals[]; };
#endif
#endif
#include "../shade/gather.glsl"

#if PLANES
// PLANES 1: plane equations of the interpolants (glsl/shade/planes.glsl), set
// up here from the facet pass's weight rows, for the triangle and (screen
// interpolation) each of its fan pieces
#define PLANES_SETUP
#include "../shade/planes.glsl"
TEXEL_F4(9, TriShade, tri_shade);
layout(std430, binding = 30) writeonly buffer TriPlanes0 { SREAL4_WORDS tri_planes0[]; };
#if PLANE_ROWS > 3
layout(std430, binding = 31) writeonly buffer TriPlanes1 { SREAL4_WORDS tri_planes1[]; };
#endif
#if PLANE_ROWS > 6
layout(std430, binding = 32) writeonly buffer TriPlanes2 { SREAL4_WORDS tri_planes2[]; };
#endif
#if SCREEN_INTERPOLATION
layout(std430, binding = 11) readonly buffer FanShade { sreal4 fan_shade[]; };
layout(std430, binding = 33) writeonly buffer FanPlanes0 { SREAL4_WORDS fan_planes0[]; };
#if PLANE_ROWS > 3
layout(std430, binding = 34) writeonly buffer FanPlanes1 { SREAL4_WORDS fan_planes1[]; };
#endif
#endif

// row k (0 .. PLANE_ROWS - 1) of slot's planes: buffer k / 3, entry 3 slot + k % 3
void put_row(bool fan, uint slot, int k, dvec3 v, double w) {
    SREAL4_WORDS row = SREAL4_TO_WORDS(sreal4(dvec4(v, w)));
    uint i = 3u * slot + uint(k % 3);
#if SCREEN_INTERPOLATION
    if (fan) {
        if (k < 3) fan_planes0[i] = row;
#if PLANE_ROWS > 3
        else fan_planes1[i] = row;
#endif
        return;
    }
#endif
    if (k < 3) tri_planes0[i] = row;
#if PLANE_ROWS > 3
    else if (k < 6) tri_planes1[i] = row;
#endif
#if PLANE_ROWS > 6
    else tri_planes2[i] = row;
#endif
}

// The planes of one set of weight rows (the triangle's or a fan piece's)
void write_planes(bool fan, uint slot, dvec4 r0, dvec4 r1, dvec4 r2, uint t) {
    dvec3 S = r0.xyz + r1.xyz + r2.xyz;
#if LIGHT_AT_VERTEX
    GouraudCorners g = gather_gouraud(t);
    Planes3 c = planes_of(r1.xyz, r2.xyz, S, dvec3(g.c0), dvec3(g.d1), dvec3(g.d2));
#if SCREEN_INTERPOLATION
    c = guarded(c, S, dvec3(g.c0));
#else
    Planes3 none = Planes3(dvec3(0.0lf), dvec3(0.0lf), dvec3(0.0lf));
    if (!scale_planes(c, none, S)) { c = constant_planes(dvec3(g.c0)); S = dvec3(0.0lf, 0.0lf, 1.0lf); }
#endif
    put_row(fan, slot, 0, c.x, r0.w);
    put_row(fan, slot, 1, c.y, r1.w);
    put_row(fan, slot, 2, c.z, 0.0lf);
#if !SCREEN_INTERPOLATION
    put_row(fan, slot, 3, dvec3(g.c0), 0.0lf);
    put_row(fan, slot, 4, S, 0.0lf);
#endif
#else
    PhongCorners d = gather_phong(t);
#if GUARD_SHORT_NORMAL
    dvec3 nf = dvec3(stored_face_normal(d.p0, d.p1, d.p2));
#else
    dvec3 nf = dvec3(0.0lf);
#endif
    // positions in halves (0.5 p0 + b1 h1 + b2 h2), as the weights' path
    dvec3 half0 = dvec3(ireal(0.5) * d.p0);
    Planes3 h = planes_of(r1.xyz, r2.xyz, S, half0, dvec3(d.h1), dvec3(d.h2));
    Planes3 m = planes_of(r1.xyz, r2.xyz, S, dvec3(d.n0), dvec3(d.m1), dvec3(d.m2));
#if SCREEN_INTERPOLATION
    h = guarded(h, S, half0);
    m = guarded(m, S, dvec3(d.n0));
#else
    if (!scale_planes(h, m, S)) {
        h = constant_planes(half0); m = constant_planes(dvec3(d.n0)); S = dvec3(0.0lf, 0.0lf, 1.0lf);
    }
#endif
    double obj = double(d.object + 1u) * (d.back ? -1.0lf : 1.0lf);
    put_row(fan, slot, 0, h.x, r0.w);
    put_row(fan, slot, 1, h.y, r1.w);
    put_row(fan, slot, 2, h.z, obj);
    put_row(fan, slot, 3, m.x, nf.x);
    put_row(fan, slot, 4, m.y, nf.y);
    put_row(fan, slot, 5, m.z, nf.z);
#if !SCREEN_INTERPOLATION
    put_row(fan, slot, 6, half0, 0.0lf);
    put_row(fan, slot, 7, dvec3(d.n0), 0.0lf);
    put_row(fan, slot, 8, S, 0.0lf);
#endif
#endif
}
#endif

void main() {
    uint id = gl_GlobalInvocationID.x + gl_GlobalInvocationID.y * gl_NumWorkGroups.x * gl_WorkGroupSize.x;
    uint drawn = counters.draw_count;
    uint t;
    if (id < drawn) {
        t = draw_list[id];
    } else {
        if (id - drawn >= min(counters.clip_count, pc.clip_capacity)) return;
        t = clip_list[id - drawn];
    }
    // a triangle the draw variant dropped (the few whose facing the culling left to it,
    // glsl/passes/facet.comp cull_snapped) or the clip pass dropped (culled, nothing left)
    // needs no record
    if ((FETCH(tri_flags, t).x & 1u) == 0u) return;
#if PLANES
    dvec4 r0 = dvec4(FETCH(tri_shade, 3u * t)), r1 = dvec4(FETCH(tri_shade, 3u * t + 1u));
    dvec4 r2 = dvec4(FETCH(tri_shade, 3u * t + 2u));
    write_planes(false, t, r0, r1, r2, t);
#if SCREEN_INTERPOLATION
    // the fan pieces of a clipped triangle (row2.w: how many, glsl/passes/facet.comp write_rows),
    // slots from the fan-table base in tri_flags bits 2..
    uint fans = uint(r2.w);
    if (fans > 0u) {
        uint base = (FETCH(tri_flags, t).x >> 2) - 1u;
        uint k = 0u;
        do {
            uint slot = base + k;
            write_planes(true, slot, dvec4(fan_shade[3u * slot]), dvec4(fan_shade[3u * slot + 1u]),
                         dvec4(fan_shade[3u * slot + 2u]), t);
        } while (++k < fans);
    }
#endif
#elif LIGHT_AT_VERTEX
    GouraudCorners g = gather_gouraud(t);
    tri_colors[3u * t] = SREAL4_TO_WORDS(sreal4(g.c0, 0));
    tri_colors[3u * t + 1u] = SREAL4_TO_WORDS(sreal4(g.d1, 0));
    tri_colors[3u * t + 2u] = SREAL4_TO_WORDS(sreal4(g.d2, 0));
#else
    PhongCorners d = gather_phong(t);
#if GUARD_SHORT_NORMAL
    real3 nf = stored_face_normal(d.p0, d.p1, d.p2);
#else
    real3 nf = R3(0);
#endif
    // the object as a number (the host turns the payload off past 2^24 objects, where
    // float32 would round it), the back flag as 0 or 1
    tri_points[3u * t] = SREAL4_TO_WORDS(sreal4(d.p0, d.object));
    tri_points[3u * t + 1u] = SREAL4_TO_WORDS(sreal4(d.h1, d.back ? 1 : 0));
    tri_points[3u * t + 2u] = SREAL4_TO_WORDS(sreal4(d.h2, 0));
    tri_normals[3u * t] = SREAL4_TO_WORDS(sreal4(d.n0, nf.x));
    tri_normals[3u * t + 1u] = SREAL4_TO_WORDS(sreal4(d.m1, nf.y));
    tri_normals[3u * t + 2u] = SREAL4_TO_WORDS(sreal4(d.m2, nf.z));
#endif
}
