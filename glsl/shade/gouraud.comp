#version 460
// Gouraud shading: the vertex pass's clamped vertex colours, interpolated.
#extension GL_GOOGLE_include_directive : require
#extension GL_EXT_samplerless_texture_functions : require
#extension GL_EXT_shader_explicit_arithmetic_types_int64 : require
#include "real.glsl"
#include "layouts.glsl"
#include "raster.glsl"
#include "common.glsl"

// PAYLOAD 1: C0 and the differences from the payload pass's rows
// (glsl/passes/payload.comp), three fetches indexed by the triangle;
// 0: gathered here from the corners (glsl/shade/gather.glsl). The same bits.
#ifndef PAYLOAD
#define PAYLOAD 0
#endif
#ifndef PLANES
#define PLANES 0
#endif
#if PLANES
// PLANES 1 (interpolants = "planes"): the colour's plane equations from the
// payload pass (glsl/shade/planes.glsl), a few multiply-adds a pixel; it
// rounds differently from the weights below
#define PLANES_EVAL
#include "planes.glsl"
#include "plane_rows.glsl"

struct TriangleData {
    sreal4 r0, r1;  // the x and y coefficients, with the origin in w
    ireal3 z;
#if !SCREEN_INTERPOLATION
    ireal3 c0, S;
#endif
};

TriangleData load_triangle(uint tri, uint fan) {
    TriangleData d;
    d.r0 = plane_row(tri, fan, 0); d.r1 = plane_row(tri, fan, 1);
    d.z = ireal3(plane_row(tri, fan, 2).xyz);
#if !SCREEN_INTERPOLATION
    d.c0 = ireal3(plane_row(tri, fan, 3).xyz); d.S = ireal3(plane_row(tri, fan, 4).xyz);
#endif
    return d;
}

real3 shade_pixel(TriangleData d, ivec2 pixel) {
    ireal2 q = plane_offsets(d.r0, d.r1, pixel);
#if SCREEN_INTERPOLATION
    return real3(eval_planes(ireal3(d.r0.xyz), ireal3(d.r1.xyz), d.z, q));
#else
    return real3(eval_planes(ireal3(d.r0.xyz), ireal3(d.r1.xyz), d.z, d.c0, q, eval_inverse(d.S, q)));
#endif
}
#else
#if PAYLOAD
TEXEL_F4(27, TriColors, tri_colors);
#else
TEXEL_U4(1, Faces, faces);
TEXEL_F4(6, Colors, colors);
#include "gather.glsl"
#endif

// C0 and the differences C1 - C0, C2 - C0, with the weights' rows (ireal: real.glsl)
struct TriangleData { WeightRows w; ireal3 c0, d1, d2; };

TriangleData load_triangle(uint tri, uint fan) {
#if PAYLOAD
    return TriangleData(weight_rows(tri, fan), ireal3(FETCH(tri_colors, 3u * tri).xyz),
                        ireal3(FETCH(tri_colors, 3u * tri + 1u).xyz), ireal3(FETCH(tri_colors, 3u * tri + 2u).xyz));
#else
    GouraudCorners c = gather_gouraud(tri);
    return TriangleData(weight_rows(tri, fan), c.c0, c.d1, c.d2);
#endif
}

real3 shade_pixel(TriangleData d, ivec2 pixel) {
    ireal3 b = weights_at(d.w, pixel);
    // C0 + b1 (C1 - C0) + b2 (C2 - C0): equal vertex colours give exactly that colour
    return real3(d.c0 + b.y * d.d1 + b.z * d.d2);
}

#endif

#include "run.glsl"
