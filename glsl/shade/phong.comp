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
#if LIT
layout(std430, binding = 4) readonly buffer ShadePositions { sreal4 shade_positions[]; };
layout(std430, binding = 5) readonly buffer Normals { sreal4 normals[]; };
#endif

void main() {
    ivec2 pb, pixel;
    if (!pixel_in_band(pb, pixel)) return;
    uint tri, fan;
    if (!visible_triangle(pb, tri, fan)) return;
    uvec4 f = faces[tri];
#if !LIT
    // no diffuse or specular light anywhere: nothing to interpolate
    write_pixel(pb, ambient_term(f.w & 0x7FFFFFFFu, TO_REAL3(frame.ambient.xyz)));
#else
    real3 b = pixel_weights(tri, fan, pixel);
    real3 p0 = TO_REAL3(shade_positions[f.x].xyz), p1 = TO_REAL3(shade_positions[f.y].xyz), p2 = TO_REAL3(shade_positions[f.z].xyz);
    // A0 + b1 (A1 - A0) + b2 (A2 - A0): equal vertex values interpolate to exactly that value
    // (in halves, guards.glsl HALF_SUB3: huge coordinates must not overflow)
    real3 P = R(2) * (R(0.5) * p0 + b.y * HALF_SUB3(p1, p0) + b.z * HALF_SUB3(p2, p0));
    real3 n0 = real3(normals[f.x].xyz);
    real3 N = n0 + b.y * (real3(normals[f.y].xyz) - n0) + b.z * (real3(normals[f.z].xyz) - n0);
    real len = length(N);
    N = (GUARD_SHORT_NORMAL != 0 && len < SHORT_NORMAL) ? face_normal(p0, p1, p2) : N / len;
    if (((tri_flags[tri] >> 1) & 1u) != 0u) N = -N;
    real3 V = view_vector(-P);
    write_pixel(pb, shade_point(P, N, V, f.w & 0x7FFFFFFFu, TO_REAL3(frame.ambient.xyz)));
#endif
}
