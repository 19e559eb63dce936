#version 460
// Phong shading: normals and positions interpolated, the normal
// renormalized, the lighting model evaluated at every pixel.
#extension GL_GOOGLE_include_directive : require
#extension GL_EXT_samplerless_texture_functions : require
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
// POLYSHADE_LIGHTS_IN_REGISTERS 0 reads the lights' rows where they are used (to time it:
// bench/switch.py POLYSHADE_LIGHTS_IN_REGISTERS, docs/benchmarks.md "Inside the passes")
#ifndef POLYSHADE_LIGHTS_IN_REGISTERS
#define POLYSHADE_LIGHTS_IN_REGISTERS 1
#endif
#if SHADE_RUN > 1 && POLYSHADE_LIGHTS_IN_REGISTERS
#define LIGHTS_IN_REGISTERS 1  // a lane shades a run of pixels: the lights' rows once a lane
#endif
#include "lights.glsl"

// PAYLOAD 1: the triangle's values come from the payload pass's rows
// (glsl/passes/payload.comp), three fetches a buffer indexed by the
// triangle; 0: gathered here from its corners (glsl/shade/gather.glsl).
// The same values either way (polyshade.render.plan payload_for decides).
#ifndef PAYLOAD
#define PAYLOAD 0
#endif
#ifndef PLANES
#define PLANES 0
#endif
#if !PAYLOAD || !LIT
TEXEL_U4(1, Faces, faces);
#endif
#if LIT && PLANES
// PLANES 1 (interpolants = "planes"): the position's and the normal's plane
// equations from the payload pass (glsl/shade/planes.glsl), a few
// multiply-adds a pixel; it rounds differently from the weights below
#define PLANES_EVAL
#include "planes.glsl"
#include "plane_rows.glsl"

struct TriangleData {
    sreal4 r0, r1;      // the position's x and y coefficients (halves), the origin in w
    ireal3 hz, mx, my, mz;
#if !SCREEN_INTERPOLATION
    ireal3 h0, n0, S;
#endif
    real3 face;
    uint object;
    bool back;
    Material m;
    real3 ambient;
};

#define SHADE_PREPARE() load_lights()

TriangleData load_triangle(uint tri, uint fan) {
    TriangleData d;
    d.r0 = plane_row(tri, fan, 0); d.r1 = plane_row(tri, fan, 1);
    sreal4 a2 = plane_row(tri, fan, 2), a3 = plane_row(tri, fan, 3), a4 = plane_row(tri, fan, 4),
           a5 = plane_row(tri, fan, 5);
    d.hz = ireal3(a2.xyz); d.mx = ireal3(a3.xyz); d.my = ireal3(a4.xyz); d.mz = ireal3(a5.xyz);
#if !SCREEN_INTERPOLATION
    d.h0 = ireal3(plane_row(tri, fan, 6).xyz); d.n0 = ireal3(plane_row(tri, fan, 7).xyz);
    d.S = ireal3(plane_row(tri, fan, 8).xyz);
#endif
    d.face = real3(a3.w, a4.w, a5.w);
    float obj = float(a2.w);  // (object + 1), negated for a back face
    d.object = uint(abs(obj)) - 1u;
    d.back = obj < 0.0;
    d.m = material(d.object);
    d.ambient = model_ambient(TO_REAL3(frame.ambient.xyz), d.m);
    return d;
}

real3 shade_pixel(TriangleData d, ivec2 pixel) {
    ireal2 q = plane_offsets(d.r0, d.r1, pixel);
#if SCREEN_INTERPOLATION
    ireal3 Pi = ireal(2) * eval_planes(ireal3(d.r0.xyz), ireal3(d.r1.xyz), d.hz, q);
    ireal3 Ni = eval_planes(d.mx, d.my, d.mz, q);
#else
    ireal inv = eval_inverse(d.S, q);
    ireal3 Pi = ireal(2) * eval_planes(ireal3(d.r0.xyz), ireal3(d.r1.xyz), d.hz, d.h0, q, inv);
    ireal3 Ni = eval_planes(d.mx, d.my, d.mz, d.n0, q, inv);
#endif
    ireal len = length(Ni);
    real3 N = (GUARD_SHORT_NORMAL != 0 && len < ireal(SHORT_NORMAL)) ? d.face : real3(Ni / len);
    if (d.back) N = -N;
    real3 P = TO_REAL3(Pi);
    real3 V = view_vector(-P, dvec4(frame.view_vector));
    return shade_point_with(P, N, V, d.m, d.ambient, LIGHT_COUNTS(frame.lights));
}
#elif LIT
#if PAYLOAD
TEXEL_F4(19, TriPoints, tri_points);
TEXEL_F4(24, TriNormals, tri_normals);
#else
TEXEL_F4(4, ShadePositions, shade_positions);
TEXEL_F4(5, Normals, normals);
#include "gather.glsl"
#endif

// positions and normals as A0 and the halved / plain differences to A1, A2,
// in the interpolation type (ireal: float32 for fp16, real.glsl); for the
// short-normal fallback the stored face normal (payload) or the corners
struct TriangleData {
    WeightRows w;
    ireal3 p0, h1, h2, n0, m1, m2;
#if PAYLOAD
    real3 face;
#else
    ireal3 p1, p2;
#endif
    uint object;
    bool back;
    Material m;        // the object's material and ambient term, read once a run
    real3 ambient;
};

// the lights' rows, read once a lane before its run of pixels (run.glsl)
#define SHADE_PREPARE() load_lights()

TriangleData load_triangle(uint tri, uint fan) {
    TriangleData d;
    d.w = weight_rows(tri, fan);
#if PAYLOAD
    sreal4 a0 = sreal4(FETCH(tri_points, 3u * tri)), a1 = sreal4(FETCH(tri_points, 3u * tri + 1u));
    sreal4 a2 = sreal4(FETCH(tri_points, 3u * tri + 2u));
    sreal4 n0 = sreal4(FETCH(tri_normals, 3u * tri)), n1 = sreal4(FETCH(tri_normals, 3u * tri + 1u));
    sreal4 n2 = sreal4(FETCH(tri_normals, 3u * tri + 2u));
    d.p0 = ireal3(a0.xyz); d.h1 = ireal3(a1.xyz); d.h2 = ireal3(a2.xyz);
    d.n0 = ireal3(n0.xyz); d.m1 = ireal3(n1.xyz); d.m2 = ireal3(n2.xyz);
    d.face = real3(n0.w, n1.w, n2.w);
    d.object = uint(a0.w);
    d.back = a1.w != 0;
#else
    PhongCorners c = gather_phong(tri);
    d.p0 = c.p0; d.p1 = c.p1; d.p2 = c.p2; d.h1 = c.h1; d.h2 = c.h2;
    d.n0 = c.n0; d.m1 = c.m1; d.m2 = c.m2;
    d.object = c.object;
    d.back = c.back;
#endif
    d.m = material(d.object);
    d.ambient = model_ambient(TO_REAL3(frame.ambient.xyz), d.m);
    return d;
}

real3 face_normal_of(TriangleData d) {
#if PAYLOAD
    return d.face;
#else
    return stored_face_normal(d.p0, d.p1, d.p2);
#endif
}

real3 shade_pixel(TriangleData d, ivec2 pixel) {
    ireal3 b = weights_at(d.w, pixel);
    // A0 + b1 (A1 - A0) + b2 (A2 - A0): equal vertex values interpolate to exactly that value
    ireal3 Pi = ireal(2) * (ireal(0.5) * d.p0 + b.y * d.h1 + b.z * d.h2);
    ireal3 Ni = d.n0 + b.y * d.m1 + b.z * d.m2;
#if FAST_NORMALIZE
    // arithmetic = "fast": |Ni| < SHORT_NORMAL as |Ni|^2 < SHORT_NORMAL^2, the division an
    // inversesqrt multiply (interpolated unit normals: |Ni|^2 <= 1 cannot overflow)
    ireal n2 = dot(Ni, Ni);
    ireal short2 = ireal(SHORT_NORMAL) * ireal(SHORT_NORMAL);
    real3 N = (GUARD_SHORT_NORMAL != 0 && n2 < short2) ? face_normal_of(d) : real3(Ni * inversesqrt(n2));
#else
    ireal len = length(Ni);
    real3 N = (GUARD_SHORT_NORMAL != 0 && len < ireal(SHORT_NORMAL)) ? face_normal_of(d)
                                                                     : real3(Ni / len);
#endif
    if (d.back) N = -N;
    real3 P = TO_REAL3(Pi);
    real3 V = view_vector(-P, dvec4(frame.view_vector));
    return shade_point_with(P, N, V, d.m, d.ambient, LIGHT_COUNTS(frame.lights));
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
