#version 460
// Vertex pass: one lane per vertex. Clip-space position (float64) for the
// facet pass; with LIGHT_AT_VERTEX, the lighting model at the vertex, clamped, for
// the front side and (TWO_SIDED) the back side.
#extension GL_GOOGLE_include_directive : require
#extension GL_EXT_samplerless_texture_functions : require
#extension GL_EXT_shader_explicit_arithmetic_types_int64 : require
#include "real.glsl"
#include "layouts.glsl"
#include "lighting.glsl"
#include "vectors.glsl"
#include "words.glsl"

layout(local_size_x = 64) in;

layout(std140, binding = 0) uniform FrameBlock { FrameData frame; };
#if LIGHT_AT_VERTEX
#include "lights.glsl"
#endif
// VERTEX_TEXEL_READS 1 (the host's choice, ComputeScene._vertex_sampled):
// what a lane reads (its position; with Gouraud lighting, its normal) goes
// through uniform texel buffers, as in the facet
// pass: on lavapipe a texelFetch whose index differs between lanes is one
// vector gather, a storage-buffer read a loop over the lanes. A float64 is
// read as its two 32-bit words: the same bits.
#ifndef VERTEX_TEXEL_READS
#define VERTEX_TEXEL_READS 0
#endif
#ifndef VERTEX_TEXEL_SHADING
#define VERTEX_TEXEL_SHADING 0
#endif
#if VERTEX_TEXEL_READS
// eye-relative world position (xyz) and object index (w), as two RGBA32UI texels of (low, high) words
layout(binding = 2) uniform utextureBuffer position_texels;
dvec4 position_at(uint v) {
    uvec4 xy = texelFetch(position_texels, int(2u * v)), zw = texelFetch(position_texels, int(2u * v + 1u));
    return dvec4(packDouble2x32(xy.xy), packDouble2x32(xy.zw), packDouble2x32(zw.xy), packDouble2x32(zw.zw));
}
#else
// eye-relative world position (xyz) and object index (w)
layout(std430, binding = 2) readonly buffer Positions { dvec4 positions[]; };
dvec4 position_at(uint v) { return positions[v]; }
#endif
layout(std430, binding = 3) writeonly buffer Clip { dvec4 clip[]; };
// SNAPPED_VERTICES 1 (the compute backend): each vertex's snapped screen
// position and outcode too, for the facet pass's culling (vertex_codes.glsl)
#ifndef SNAPPED_VERTICES
#define SNAPPED_VERTICES 0
#endif
#if SNAPPED_VERTICES
#include "geometry.glsl"
#include "raster.glsl"
#include "vertex_codes.glsl"
// one 64-bit word a vertex (words.glsl: one store a lane, not two)
layout(std430, binding = 36) writeonly buffer SnappedVertices { uint64_t snapped_vertices[]; };
#endif
#if LIGHT_AT_VERTEX
#if LIT
#if VERTEX_TEXEL_SHADING
// float32 normals (fp32 only): an RGBA32F texel each
layout(binding = 5) uniform textureBuffer normal_texels;
#define NORMAL(v) texelFetch(normal_texels, int(v))
#else
layout(std430, binding = 5) readonly buffer Normals { sreal4 normals[]; };
#define NORMAL(v) normals[v]
#endif
#endif
layout(std430, binding = 6) writeonly buffer Colors { SREAL4_WORDS colors[]; };
#endif

void main() {
    uint v = gl_GlobalInvocationID.x + gl_GlobalInvocationID.y * gl_NumWorkGroups.x * gl_WorkGroupSize.x;
    if (v >= uint(frame.size.w)) return;
    dvec4 p = position_at(v);
    dvec4 c = frame.clip_from_eye * dvec4(p.xyz, 1.0lf);
    clip[v] = c;
#if SNAPPED_VERTICES
    snapped_vertices[v] = packUint2x32(vertex_record(c, dvec2(frame.size.xy)));
#endif
#if LIGHT_AT_VERTEX
    uint object = uint(p.w);
    real3 ambient = TO_REAL3(frame.ambient.xyz);
#if LIT
    // the shading position from the float64 position read above: TO_REAL3 rounds it to float32
    // first, as the host rounds the shading positions the other passes read (fp64: itself), so
    // the vertex pass needs no buffer of them (the same bits)
    real3 P = TO_REAL3(p.xyz);
    real3 N = real3(NORMAL(v).xyz);
    real3 V = view_vector(-P, dvec4(frame.view_vector));
    real3 front = shade_point(P, N, V, object, ambient, LIGHT_COUNTS(frame.lights));
#if TWO_SIDED
    colors[2 * v + 1] = SREAL4_TO_WORDS(sreal4(clamp(shade_point(P, -N, V, object, ambient, LIGHT_COUNTS(frame.lights)), R(0), R(1)), 0));
#endif
#else
    real3 front = ambient_term(object, ambient);
#if TWO_SIDED
    colors[2 * v + 1] = SREAL4_TO_WORDS(sreal4(clamp(front, R(0), R(1)), 0));
#endif
#endif
    colors[TWO_SIDED != 0 ? 2 * v : v] = SREAL4_TO_WORDS(sreal4(clamp(front, R(0), R(1)), 0));
#endif
}
