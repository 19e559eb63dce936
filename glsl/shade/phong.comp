#version 460
// Phong shading: normals and positions interpolated, the normal
// renormalized, the lighting model evaluated at every pixel.
#extension GL_GOOGLE_include_directive : require
#extension GL_EXT_shader_explicit_arithmetic_types_int64 : require
#extension GL_KHR_shader_subgroup_vote : require
// SUBGROUP_EARLY_OUT 1: exact SIMD-group early-outs, unlit lights and closed
// specular gates (lights.glsl, lighting.glsl). The host sets it where they
// can pay (compute.py: not on a CPU device, whose compiled code runs both
// sides of every branch under a lane mask, so a vote only adds work;
// shader_defines POLYSHADE_EARLY_OUT=1 forces them on there).
#ifndef SUBGROUP_EARLY_OUT
#define SUBGROUP_EARLY_OUT 0
#endif
#include "real.glsl"
#include "layouts.glsl"
#include "raster.glsl"
#include "lighting.glsl"
#include "vectors.glsl"
#include "common.glsl"
#include "lights.glsl"

TEXEL_U4(1, Faces, faces);
#if LIT
TEXEL_F4(4, ShadePositions, shade_positions);
TEXEL_F4(5, Normals, normals);

// positions and normals as A0 and the halved / plain differences to A1, A2,
// in the interpolation type (ireal: float32 for fp16, real.glsl)
struct TriangleData {
    WeightRows w;
    ireal3 p0, p1, p2, h1, h2, n0, m1, m2;
    uint object;
    bool back;
};

TriangleData load_triangle(uint tri, uint fan) {
    uvec4 f = FETCH(faces, tri);
    TriangleData d;
    d.w = weight_rows(tri, fan);
#if PRECISION == 16
    d.p0 = FETCH(shade_positions, f.x).xyz; d.p1 = FETCH(shade_positions, f.y).xyz; d.p2 = FETCH(shade_positions, f.z).xyz;
    d.h1 = 0.5 * d.p1 - 0.5 * d.p0; d.h2 = 0.5 * d.p2 - 0.5 * d.p0;  // halves: never Inf
#else
    d.p0 = TO_REAL3(FETCH(shade_positions, f.x).xyz); d.p1 = TO_REAL3(FETCH(shade_positions, f.y).xyz);
    d.p2 = TO_REAL3(FETCH(shade_positions, f.z).xyz);
    // in halves, guards.glsl HALF_SUB3: huge coordinates must not overflow
    d.h1 = HALF_SUB3(d.p1, d.p0); d.h2 = HALF_SUB3(d.p2, d.p0);
#endif
    d.n0 = ireal3(FETCH(normals, f.x).xyz);
    d.m1 = ireal3(FETCH(normals, f.y).xyz) - d.n0; d.m2 = ireal3(FETCH(normals, f.z).xyz) - d.n0;
    d.object = f.w & 0x7FFFFFFFu;
    d.back = ((FETCH(tri_flags, tri).x >> 1) & 1u) != 0u;
    return d;
}

real3 shade_pixel(TriangleData d, ivec2 pixel) {
    ireal3 b = weights_at(d.w, pixel);
    // A0 + b1 (A1 - A0) + b2 (A2 - A0): equal vertex values interpolate to exactly that value
    ireal3 Pi = ireal(2) * (ireal(0.5) * d.p0 + b.y * d.h1 + b.z * d.h2);
    ireal3 Ni = d.n0 + b.y * d.m1 + b.z * d.m2;
    ireal len = length(Ni);
    real3 N = (GUARD_SHORT_NORMAL != 0 && len < ireal(SHORT_NORMAL)) ? stored_face_normal(d.p0, d.p1, d.p2)
                                                                     : real3(Ni / len);
    if (d.back) N = -N;
    real3 P = TO_REAL3(Pi);
    real3 V = view_vector(-P, dvec4(frame.view_vector));
    return shade_point(P, N, V, d.object, TO_REAL3(frame.ambient.xyz), LIGHT_COUNTS(frame.lights));
}
#else
// no diffuse or specular light anywhere: nothing to interpolate
struct TriangleData { uint object; };

TriangleData load_triangle(uint tri, uint fan) {
    return TriangleData(FETCH(faces, tri).w & 0x7FFFFFFFu);
}

real3 shade_pixel(TriangleData d, ivec2 pixel) {
    return ambient_term(d.object, TO_REAL3(frame.ambient.xyz));
}
#endif

#include "run.glsl"
