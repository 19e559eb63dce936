#version 460
// Flat shading: the colour the facet pass lit, once per facet, at every
// covered pixel.
#extension GL_GOOGLE_include_directive : require
#extension GL_EXT_samplerless_texture_functions : require
#extension GL_EXT_shader_explicit_arithmetic_types_int64 : require
#include "real.glsl"
#include "layouts.glsl"
#include "raster.glsl"
#include "common.glsl"

TEXEL_F4(12, FacetColors, facet_colors);

struct TriangleData { real3 color; };

TriangleData load_triangle(uint tri, uint fan) {
    return TriangleData(real3(FETCH(facet_colors, tri).xyz));
}

real3 shade_pixel(TriangleData d, ivec2 pixel) {
    return d.color;
}

#include "run.glsl"
