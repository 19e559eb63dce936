#version 460
// Vertex pass: one lane per vertex. Clip-space position (float64) for the
// facet pass; with LIGHT_AT_VERTEX, the lighting model at the vertex, clamped, for
// the front side and (TWO_SIDED) the back side.
#extension GL_GOOGLE_include_directive : require
#extension GL_EXT_shader_explicit_arithmetic_types_int64 : require
#include "real.glsl"
#include "layouts.glsl"
#include "lighting.glsl"
#include "vectors.glsl"

layout(local_size_x = 64) in;

layout(std140, binding = 0) uniform FrameBlock { FrameData frame; };
#if LIGHT_AT_VERTEX
#include "lights.glsl"
#endif
// eye-relative world position (xyz) and object index (w)
layout(std430, binding = 2) readonly buffer Positions { dvec4 positions[]; };
layout(std430, binding = 3) writeonly buffer Clip { dvec4 clip[]; };
#if LIGHT_AT_VERTEX
#if LIT
layout(std430, binding = 4) readonly buffer ShadePositions { sreal4 shade_positions[]; };
layout(std430, binding = 5) readonly buffer Normals { sreal4 normals[]; };
#endif
layout(std430, binding = 6) writeonly buffer Colors { sreal4 colors[]; };
#endif

void main() {
    uint v = gl_GlobalInvocationID.x + gl_GlobalInvocationID.y * gl_NumWorkGroups.x * gl_WorkGroupSize.x;
    if (v >= uint(frame.size.w)) return;
    dvec4 p = positions[v];
    clip[v] = frame.clip_from_eye * dvec4(p.xyz, 1.0lf);
#if LIGHT_AT_VERTEX
    uint object = uint(p.w);
    real3 ambient = TO_REAL3(frame.ambient.xyz);
#if LIT
    real3 P = TO_REAL3(shade_positions[v].xyz);
    real3 N = real3(normals[v].xyz);
    real3 V = view_vector(-P, dvec4(frame.view_vector));
    real3 front = shade_point(P, N, V, object, ambient, LIGHT_COUNTS(frame.lights));
#if TWO_SIDED
    colors[2 * v + 1] = sreal4(clamp(shade_point(P, -N, V, object, ambient, LIGHT_COUNTS(frame.lights)), R(0), R(1)), 0);
#endif
#else
    real3 front = ambient_term(object, ambient);
#if TWO_SIDED
    colors[2 * v + 1] = sreal4(clamp(front, R(0), R(1)), 0);
#endif
#endif
    colors[TWO_SIDED != 0 ? 2 * v : v] = sreal4(clamp(front, R(0), R(1)), 0);
#endif
}
