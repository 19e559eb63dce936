// Provides: the shading precision's types, chosen by PRECISION (16, 32 or 64):
//   real, real2, real3, real4   arithmetic types of lighting and interpolation
//   sreal4                      storage type of shading data in buffers
//   R(x)                        a literal or value converted to real
//   ireal, ireal3               arithmetic types of interpolation (screen-space weights and
//                               the interpolated values): real, but float32 for fp16
// Geometry (clip space, coverage, depth) never uses these: it is always
// float64 / int64, so precision changes shading and nothing else.
#ifndef REAL_GLSL
#define REAL_GLSL

#if PRECISION == 64
#define real double
#define real2 dvec2
#define real3 dvec3
#define real4 dvec4
#define sreal4 dvec4
#elif PRECISION == 16
#extension GL_EXT_shader_explicit_arithmetic_types_float16 : require
#define real float16_t
#define real2 f16vec2
#define real3 f16vec3
#define real4 f16vec4
// fp16 shading reads float32 data: storing light intensities or positions as
// fp16 would overflow (65504) before the arithmetic even starts
#define sreal4 vec4
#else
#define real float
#define real2 vec2
#define real3 vec3
#define real4 vec4
#define sreal4 vec4
#endif

// fp16 interpolates in float32: a weight is a ratio of plane equations
// evaluated hundreds of pixels from the triangle's origin, and a position is
// p0 + b1 (p1 - p0) + b2 (p2 - p0) with corners far larger than the point
// (a floor's corners lie far from the eye, its pixels near it); in float16
// both lose bits before the lighting starts, so that the error depended on
// the triangle's size and the pixel's place in it. In float32 every
// interpolated value reaches the fp16 lighting within half an fp16 ulp of
// the true value (tests/test_fp16_origin.py, docs/stability.md).
#if PRECISION == 16
#define ireal float
#define ireal3 vec3
#else
#define ireal real
#define ireal3 real3
#endif

#define R(x) real(x)
#define R3(x) real3(x)

// FAST_ARITHMETIC 1 ([render] arithmetic = "fast", docs/lighting-models.md
// "Fast arithmetic"): the lighting's costly exact operations swapped for
// cheaper ones with a bounded error; 0 (the default) compiles the exact
// code, unchanged. Its parts, each on with it: FAST_POW (the specular
// power, lighting.glsl), FAST_NORMALIZE (vectors.glsl, the Phong normal),
// FAST_DIVIDE (attenuation and interpolation weights: one reciprocal),
// FAST_RV (Phong's R.V from N.V and L.V, lighting/phong.glsl).
#ifndef FAST_ARITHMETIC
#define FAST_ARITHMETIC 0
#endif
#ifndef FAST_POW
#define FAST_POW FAST_ARITHMETIC
#endif
#ifndef FAST_NORMALIZE
#define FAST_NORMALIZE FAST_ARITHMETIC
#endif
#ifndef FAST_DIVIDE
#define FAST_DIVIDE FAST_ARITHMETIC
#endif
#ifndef FAST_RV
#define FAST_RV FAST_ARITHMETIC
#endif

#endif
