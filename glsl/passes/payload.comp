#version 460
// Payload pass: one lane per listed triangle, after the facet and clip
// passes, dispatched indirectly over the draw list and then the clip list
// (glsl/passes/setup.comp), not over every face: on a fine mesh most faces
// are culled, and a lane per face would run its gathers masked for them.
// Every triangle the facet pass drew (tri_flags bit 0: every draw-list
// entry, and the clip-list entries the clip pass kept) gets the values its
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
#extension GL_EXT_shader_explicit_arithmetic_types_int64 : require
#include "real.glsl"
#include "layouts.glsl"
#include "vectors.glsl"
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
layout(std430, binding = 27) writeonly buffer TriColors { sreal4 tri_colors[]; };
#else
TEXEL_F4(4, ShadePositions, shade_positions);
TEXEL_F4(5, Normals, normals);
layout(std430, binding = 19) writeonly buffer TriPoints { sreal4 tri_points[]; };
layout(std430, binding = 24) writeonly buffer TriNormals { sreal4 tri_normals[]; };
#endif
#include "../shade/gather.glsl"

void main() {
    uint id = gl_GlobalInvocationID.x + gl_GlobalInvocationID.y * gl_NumWorkGroups.x * gl_WorkGroupSize.x;
    uint drawn = counters.draw_count;
    uint t;
    if (id < drawn) {
        t = draw_list[id];  // the draw variant set its flags: it draws
    } else {
        if (id - drawn >= min(counters.clip_count, pc.clip_capacity)) return;
        t = clip_list[id - drawn];
        // a clipped triangle the clip pass dropped (culled, nothing left) needs no record
        if ((FETCH(tri_flags, t).x & 1u) == 0u) return;
    }
#if LIGHT_AT_VERTEX
    GouraudCorners g = gather_gouraud(t);
    tri_colors[3u * t] = sreal4(g.c0, 0);
    tri_colors[3u * t + 1u] = sreal4(g.d1, 0);
    tri_colors[3u * t + 2u] = sreal4(g.d2, 0);
#else
    PhongCorners d = gather_phong(t);
#if GUARD_SHORT_NORMAL
    real3 nf = stored_face_normal(d.p0, d.p1, d.p2);
#else
    real3 nf = R3(0);
#endif
    // the object as a number (the host turns the payload off past 2^24 objects, where
    // float32 would round it), the back flag as 0 or 1
    tri_points[3u * t] = sreal4(d.p0, d.object);
    tri_points[3u * t + 1u] = sreal4(d.h1, d.back ? 1 : 0);
    tri_points[3u * t + 2u] = sreal4(d.h2, 0);
    tri_normals[3u * t] = sreal4(d.n0, nf.x);
    tri_normals[3u * t + 1u] = sreal4(d.m1, nf.y);
    tri_normals[3u * t + 2u] = sreal4(d.m2, nf.z);
#endif
}
