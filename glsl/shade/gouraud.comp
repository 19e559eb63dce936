#version 460
// Gouraud shading: the vertex pass's clamped vertex colours, interpolated.
#extension GL_GOOGLE_include_directive : require
#extension GL_EXT_shader_explicit_arithmetic_types_int64 : require
#include "real.glsl"
#include "layouts.glsl"
#include "raster.glsl"
#include "common.glsl"

TEXEL_U4(1, Faces, faces);
TEXEL_F4(6, Colors, colors);

ireal3 vertex_color(uint v, uint side) {
    return ireal3(FETCH(colors, TWO_SIDED != 0 ? 2u * v + side : v).xyz);
}

// C0 and the differences C1 - C0, C2 - C0, with the weights' rows (ireal: real.glsl)
struct TriangleData { WeightRows w; ireal3 c0, d1, d2; };

TriangleData load_triangle(uint tri, uint fan) {
    uvec4 f = FETCH(faces, tri);
    uint side = (FETCH(tri_flags, tri).x >> 1) & 1u;
    ireal3 c0 = vertex_color(f.x, side);
    return TriangleData(weight_rows(tri, fan), c0, vertex_color(f.y, side) - c0, vertex_color(f.z, side) - c0);
}

real3 shade_pixel(TriangleData d, ivec2 pixel) {
    ireal3 b = weights_at(d.w, pixel);
    // C0 + b1 (C1 - C0) + b2 (C2 - C0): equal vertex colours give exactly that colour
    return real3(d.c0 + b.y * d.d1 + b.z * d.d2);
}

#include "run.glsl"
