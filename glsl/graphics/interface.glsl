// Declares what the graphics backend's vertex and fragment shaders share:
// the push constants, the scene buffers (vertex pulling) and the varyings.
//   frame            push constants: clip_from_eye (OpenGL-style clip from
//                    eye-relative world, float32), view_vector (w = 1:
//                    orthographic), ambient, lights (directional, point counts).
//                    Named `frame` like the compute passes' uniform, so the
//                    entries pass frame.view_vector and frame.lights alike.
//   faces[]          (v0, v1, v2, object | two_sided << 31) per triangle
//   positions[]      eye-relative world position (xyz), float32
//   normals[]        unit world vertex normal (xyz; zero: none), float32
//   VARYING          smooth (perspective) or noperspective (screen) interpolation
// Defines: LIGHT_AT_FACET, LIGHT_AT_VERTEX, LIGHT_AT_PIXEL (exactly one is 1: where the
// lighting model runs), TWO_SIDED, SCREEN_INTERPOLATION.
// host/graphics.py mirrors the push block (GRAPHICS_PUSH) byte for byte.
#ifndef GRAPHICS_INTERFACE_GLSL
#define GRAPHICS_INTERFACE_GLSL

layout(push_constant) uniform Push {
    mat4 clip_from_eye;
    vec4 view_vector;
    vec4 ambient;
    ivec4 lights;
} frame;

layout(std430, binding = 1) readonly buffer Faces { uvec4 faces[]; };
layout(std430, binding = 2) readonly buffer Positions { vec4 positions[]; };
#if LIGHT_AT_FACET + LIGHT_AT_VERTEX + LIGHT_AT_PIXEL != 1
#error "exactly one of LIGHT_AT_FACET, LIGHT_AT_VERTEX, LIGHT_AT_PIXEL must be 1"
#endif
#if !LIGHT_AT_FACET
layout(std430, binding = 5) readonly buffer Normals { vec4 normals[]; };
#endif

#if SCREEN_INTERPOLATION
#define VARYING noperspective
#else
#define VARYING smooth
#endif

// Location 0: the triangle index, equal at all three corners (no reliance
// on the provoking vertex). Flat colours come from the provoking vertex.
#define LOC_TRI 0
#define LOC_OBJECT 1
#define LOC_A 2
#define LOC_B 3

#endif
