#version 460
// Evaluates the lighting model compiled in (compile_glsl's model) at points
// given in a buffer and stores model_light's raw result (no clamp):
//   in[3i] = (N, ks), in[3i + 1] = (L, kd), in[3i + 2] = (V, shininess),
//   with I = 1, Cd = Cs = 1, ka = 0; out[i] = (model_light, 0)
#extension GL_GOOGLE_include_directive : require
#extension GL_EXT_shader_explicit_arithmetic_types_int64 : require
#include "real.glsl"
#include "lighting.glsl"

layout(local_size_x = 1) in;
layout(std430, binding = 0) readonly buffer In { vec4 inputs[]; };
layout(std430, binding = 1) writeonly buffer Out { vec4 outputs[]; };

void main() {
    uint i = gl_GlobalInvocationID.x;
    vec4 n = inputs[3 * i], l = inputs[3 * i + 1], v = inputs[3 * i + 2];
    Material m = Material(R3(1), R(0), R3(1), real(l.w), real(n.w), real(v.w));
    outputs[i] = vec4(vec3(model_light(real3(n.xyz), real3(l.xyz), real3(v.xyz), R3(1), m)), 0.0);
}
