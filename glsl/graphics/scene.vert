#version 460
// Graphics backend, vertex stage: vertex pulling for an unindexed draw.
// Vertex i of the draw is corner i % 3 of triangle i / 3 (firstVertex
// included), so the triangle index reaches the fragment stage as a flat
// varying without gl_PrimitiveID (which, in a fragment shader, needs the
// geometryShader feature). Per mode:
//   flat     the provoking (first) corner lights the facet at its centroid
//            with the face normal, once per triangle (front and, two-sided,
//            back); the other corners skip it
//   gouraud  every corner lights its vertex, clamped (both sides if two-sided)
//   phong    eye-relative world position and normal, for the fragment stage
#extension GL_GOOGLE_include_directive : require
#include "real.glsl"
#include "lighting.glsl"
#include "vectors.glsl"
#include "interface.glsl"
#include "lights.glsl"

layout(location = LOC_TRI) flat out uint v_tri;
#if LIGHT_AT_FACET
layout(location = LOC_A) flat out vec3 v_front;
#if TWO_SIDED
layout(location = LOC_B) flat out vec3 v_back;
#endif
#elif LIGHT_AT_VERTEX
layout(location = LOC_A) VARYING out vec3 v_front;
#if TWO_SIDED
layout(location = LOC_B) VARYING out vec3 v_back;
#endif
#else
layout(location = LOC_OBJECT) flat out uint v_object;
layout(location = LOC_A) VARYING out vec3 v_position;  // eye-relative world
layout(location = LOC_B) VARYING out vec3 v_normal;    // world, not normalized
#endif

void main() {
    uint tri = uint(gl_VertexIndex) / 3u;
    uint corner = uint(gl_VertexIndex) - 3u * tri;
    uvec4 f = faces[tri];
    uint v = corner == 0u ? f.x : (corner == 1u ? f.y : f.z);
    vec3 p = positions[v].xyz;
    // Vulkan clip space: y points down and depth runs over [0, w]; the scene's
    // projection is OpenGL's (y up, z over [-w, w]): (x, y, z, w) -> (x, -y, (z + w) / 2, w).
    // The screen mapping and depth are then those of rasterization.md §4.
    vec4 c = frame.clip_from_eye * vec4(p, 1.0);
    gl_Position = vec4(c.x, -c.y, 0.5 * (c.z + c.w), c.w);
    v_tri = tri;
    uint object = f.w & 0x7FFFFFFFu;
    real3 ambient = TO_REAL3(frame.ambient.xyz);
#if LIGHT_AT_FACET
    v_front = vec3(0.0);
#if TWO_SIDED
    v_back = vec3(0.0);
#endif
    if (corner == 0u) {
        real3 p0 = real3(p), p1 = real3(positions[f.y].xyz), p2 = real3(positions[f.z].xyz);
        real3 center = (p0 + p1 + p2) / R(3);
        real3 N = face_normal(p0, p1, p2);
        real3 V = view_vector(-center, dvec4(frame.view_vector));
        v_front = vec3(clamp(shade_point(center, N, V, object, ambient, LIGHT_COUNTS(frame.lights)), R(0), R(1)));
#if TWO_SIDED
        if ((f.w >> 31) != 0u) v_back = vec3(clamp(shade_point(center, -N, V, object, ambient, LIGHT_COUNTS(frame.lights)), R(0), R(1)));
#endif
    }
#elif LIGHT_AT_VERTEX
    real3 P = real3(p), N = real3(normals[v].xyz);
    real3 V = view_vector(-P, dvec4(frame.view_vector));
    v_front = vec3(clamp(shade_point(P, N, V, object, ambient, LIGHT_COUNTS(frame.lights)), R(0), R(1)));
#if TWO_SIDED
    v_back = vec3(0.0);
    if ((f.w >> 31) != 0u) v_back = vec3(clamp(shade_point(P, -N, V, object, ambient, LIGHT_COUNTS(frame.lights)), R(0), R(1)));
#endif
#else
    v_object = object;
    v_position = p;
    v_normal = normals[v].xyz;
#endif
}
