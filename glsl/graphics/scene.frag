#version 460
// Graphics backend, fragment stage: the colour of the visible surface and
// its visibility key. The key attachment (RG32_UINT) holds (tri << 2, depth
// bits), which read as a little-endian uint64 is the compute backend's key
// (depth bits << 32 | tri << 2). Two-sided back faces (gl_FrontFacing
// false) take the back colour (flat, Gouraud) or the negated normal (Phong).
#extension GL_GOOGLE_include_directive : require
#include "real.glsl"
#include "lighting.glsl"
#include "vectors.glsl"
#include "interface.glsl"
#include "lights.glsl"

layout(location = LOC_TRI) flat in uint v_tri;
#if LIGHT_AT_FACET
layout(location = LOC_A) flat in vec3 v_front;
#if TWO_SIDED
layout(location = LOC_B) flat in vec3 v_back;
#endif
#elif LIGHT_AT_VERTEX
layout(location = LOC_A) VARYING in vec3 v_front;
#if TWO_SIDED
layout(location = LOC_B) VARYING in vec3 v_back;
#endif
#else
layout(location = LOC_OBJECT) flat in uint v_object;
layout(location = LOC_A) VARYING in vec3 v_position;
layout(location = LOC_B) VARYING in vec3 v_normal;
#endif

layout(location = 0) out vec4 out_color;
layout(location = 1) out uvec2 out_key;

// docs/scene-format.md: an interpolated normal shorter than this falls back to the face normal.
#ifndef SHORT_NORMAL
#define SHORT_NORMAL R(1e-6)
#endif

void main() {
    out_key = uvec2(v_tri << 2, floatBitsToUint(gl_FragCoord.z));
#if LIGHT_AT_FACET || LIGHT_AT_VERTEX
#if TWO_SIDED
    vec3 c = gl_FrontFacing ? v_front : v_back;
#else
    vec3 c = v_front;
#endif
    out_color = vec4(clamp(c, 0.0, 1.0), 1.0);
#else
    real3 P = real3(v_position), N = real3(v_normal);
    real len = length(N);
    if (len < SHORT_NORMAL) {
        uvec4 f = faces[v_tri];
        N = face_normal(real3(positions[f.x].xyz), real3(positions[f.y].xyz), real3(positions[f.z].xyz));
    } else {
        N /= len;
    }
    if (!gl_FrontFacing) N = -N;
    real3 V = view_vector(-P, dvec4(frame.view_vector));
    real3 c = shade_point(P, N, V, v_object, TO_REAL3(frame.ambient.xyz), LIGHT_COUNTS(frame.lights));
    out_color = vec4(vec3(clamp(c, R(0), R(1))), 1.0);
#endif
}
