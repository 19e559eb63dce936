#version 460
// Phong shading: normals and positions interpolated, the normal
// renormalized, the lighting model evaluated at every pixel.
#extension GL_GOOGLE_include_directive : require
#extension GL_EXT_shader_explicit_arithmetic_types_int64 : require
#include "real.glsl"
#include "layouts.glsl"
#include "raster.glsl"
#include "lighting.glsl"
#include "vectors.glsl"
#include "common.glsl"
#include "lights.glsl"

layout(std430, binding = 1) readonly buffer Faces { uvec4 faces[]; };
layout(std430, binding = 4) readonly buffer ShadePositions { sreal4 shade_positions[]; };
layout(std430, binding = 5) readonly buffer Normals { sreal4 normals[]; };

// SCENE.md: an interpolated normal shorter than this falls back to the
// face normal (opposite vertex normals cancel).
#define SHORT_NORMAL R(1e-6)

void main() {
    ivec2 pb, pixel;
    if (!pixel_in_band(pb, pixel)) return;
    uint tri, fan;
    if (!visible_triangle(pb, tri, fan)) { write_background(pb); return; }
    real3 b = pixel_weights(tri, fan, pixel);
    uvec4 f = faces[tri];
    real3 p0 = real3(shade_positions[f.x].xyz), p1 = real3(shade_positions[f.y].xyz), p2 = real3(shade_positions[f.z].xyz);
    real3 P = b.x * p0 + b.y * p1 + b.z * p2;
    real3 N = b.x * real3(normals[f.x].xyz) + b.y * real3(normals[f.y].xyz) + b.z * real3(normals[f.z].xyz);
    real len = length(N);
    N = len < SHORT_NORMAL ? face_normal(p0, p1, p2) : N / len;
    if (((tri_flags[tri] >> 1) & 1u) != 0u) N = -N;
    real3 V = frame.view_vector.w != 0.0lf ? real3(frame.view_vector.xyz) : safe_normalize(-P);
    write_pixel(pb, shade_point(P, N, V, f.w & 0x7FFFFFFFu, real3(frame.ambient.xyz)));
}
