#version 460
// Gouraud shading: the vertex pass's clamped vertex colours, interpolated.
#extension GL_GOOGLE_include_directive : require
#extension GL_EXT_shader_explicit_arithmetic_types_int64 : require
#include "real.glsl"
#include "layouts.glsl"
#include "raster.glsl"
#include "common.glsl"

layout(std430, binding = 1) readonly buffer Faces { uvec4 faces[]; };
layout(std430, binding = 6) readonly buffer Colors { sreal4 colors[]; };

real3 vertex_color(uint v, uint side) {
    return real3(colors[TWO_SIDED != 0 ? 2u * v + side : v].xyz);
}

void main() {
    ivec2 pb, pixel;
    if (!pixel_in_band(pb, pixel)) return;
    uint tri, fan;
    if (!visible_triangle(pb, tri, fan)) return;
    real3 b = pixel_weights(tri, fan, pixel);
    uvec4 f = faces[tri];
    uint side = (tri_flags[tri] >> 1) & 1u;
    // C0 + b1 (C1 - C0) + b2 (C2 - C0): equal vertex colours give exactly that colour
    real3 c0 = vertex_color(f.x, side);
    write_pixel(pb, c0 + b.y * (vertex_color(f.y, side) - c0) + b.z * (vertex_color(f.z, side) - c0));
}
