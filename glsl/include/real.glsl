// Provides: the shading precision's types, chosen by PRECISION (16, 32 or 64):
//   real, real2, real3, real4   arithmetic types of lighting and interpolation
//   sreal4                      storage type of shading data in buffers
//   R(x)                        a literal or value converted to real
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

#define R(x) real(x)
#define R3(x) real3(x)

#endif
