#version 460
// Flat shading: the colour the facet pass lit, once per facet, at every
// covered pixel.
#extension GL_GOOGLE_include_directive : require
#extension GL_EXT_shader_explicit_arithmetic_types_int64 : require
#include "real.glsl"
#include "layouts.glsl"
#include "raster.glsl"
#include "common.glsl"

layout(std430, binding = 12) readonly buffer FacetColors { sreal4 facet_colors[]; };

void main() {
    ivec2 pb, pixel;
    if (!pixel_in_band(pb, pixel)) return;
    uint tri, fan;
    if (!visible_triangle(pb, tri, fan)) return;
    write_pixel(pb, real3(facet_colors[tri].xyz));
}
