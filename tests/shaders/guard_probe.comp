#version 460
// Evaluates guarded shader functions on inputs from a buffer and stores
// their raw results (no clamp to [0, 1] on the way out), so a test can show
// what a guard prevents where no whole scene makes the failure visible.
//   in[i] = (a, b, c, d), out[i] = the PROBE function of them (xyzw)
//   PROBE 1 attenuated, 2 specular_power, 4 safe_length_normalize, 5 the plain
//   normalization it guards, 6 and 7 those two in float64 (PRECISION 64) on
//   v_k = a_k 2^(2 e_k), the e_k three signed 10-bit fields of a.w's bits
//   (bits 0-9, 10-19, 20-29), their four float64 results as eight 32-bit words
//   in out[2i], out[2i + 1] (dispatched twice per input), else depth_for_key
#extension GL_GOOGLE_include_directive : require
#extension GL_EXT_shader_explicit_arithmetic_types_int64 : require
#include "real.glsl"
#include "guards.glsl"
#include "lighting.glsl"
#include "raster.glsl"

layout(local_size_x = 1) in;
layout(std430, binding = 0) readonly buffer In { vec4 inputs[]; };
#if PROBE == 6 || PROBE == 7
layout(std430, binding = 1) writeonly buffer Out { uvec4 outputs[]; };

void main() {
    uint i = gl_GlobalInvocationID.x;
    if (i >= uint(inputs.length())) return;
    vec4 a = inputs[i];
    int bits = floatBitsToInt(a.w);
    ivec3 e = ivec3(bits << 22, bits << 12, bits << 2) >> 22;  // sign-extended fields
    dvec3 v = ldexp(dvec3(a.xyz), 2 * e);
    double len;
#if PROBE == 6
    dvec3 u = safe_length_normalize(v, len);
#else
    double d2 = dot(v, v);
    dvec3 u = v * inversesqrt(d2);
    len = sqrt(d2);
#endif
    outputs[2u * i] = uvec4(unpackDouble2x32(u.x), unpackDouble2x32(u.y));
    outputs[2u * i + 1u] = uvec4(unpackDouble2x32(u.z), unpackDouble2x32(len));
}
#else
layout(std430, binding = 1) writeonly buffer Out { vec4 outputs[]; };

void main() {
    uint i = gl_GlobalInvocationID.x;
    vec4 a = inputs[i];
#if PROBE == 1
    // attenuated(I = 1, (c, l, q) = (a.x, a.y, a.z), d = a.w)
    outputs[i] = vec4(vec3(attenuated(R3(1), real3(a.xyz), real(a.w))), 0.0);
#elif PROBE == 2
    // specular_power(x = a.x, n = a.y)
    outputs[i] = vec4(float(specular_power(real(a.x), real(a.y))), 0.0, 0.0, 0.0);
#elif PROBE == 4
    // safe_length_normalize(v = a.xyz): (the unit vector, the length)
    real len;
    real3 u = safe_length_normalize(real3(a.xyz), len);
    outputs[i] = vec4(vec3(u), float(len));
#elif PROBE == 5
    // the plain formula on v = a.xyz: (v inversesqrt(v.v), sqrt(v.v)), no guard
    real d2 = dot(real3(a.xyz), real3(a.xyz));
    outputs[i] = vec4(vec3(real3(a.xyz) * inversesqrt(d2)), float(sqrt(d2)));
#else
    // depth_for_key(a.x in double): its float bits as a visibility key sorts them
    float d = depth_for_key(double(a.x) + double(a.y));
    outputs[i] = vec4(d, uintBitsToFloat(floatBitsToUint(d) >> 31), 0.0, 0.0);
#endif
}
#endif
