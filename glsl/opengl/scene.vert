// The OpenGL peer's vertex stage (compiled with `#version 450 core`, the
// mode's LIGHT_AT_* defines and the light counts put first by
// polyshade.science.opengl).
//   LIGHT_AT_FACET (flat)      vertex pulling (gl_VertexID = 3 face + corner):
//                              the first (provoking) corner lights the facet at
//                              its centroid with the face normal, the others skip it
//   LIGHT_AT_VERTEX (Gouraud)  indexed draw: every vertex lit once, the colour
//                              interpolated
//   LIGHT_AT_PIXEL (Phong)     indexed draw: eye-relative position and normal for
//                              the fragment stage
// TWO_SIDED: back faces take the lighting of the negated normal.
uniform mat4 u_clip_from_eye;  // eye-relative world -> OpenGL clip space

#if LIGHT_AT_FACET
layout(std430, binding = 0) readonly buffer Faces { uint faces[]; };  // 3 per face
layout(std430, binding = 1) readonly buffer Positions { float positions[]; };  // 3 per vertex
vec3 corner(uint v) { return vec3(positions[3u * v], positions[3u * v + 1u], positions[3u * v + 2u]); }
flat out vec3 v_front;
#if TWO_SIDED
flat out vec3 v_back;
#endif
#else
in vec3 in_position;  // eye-relative world
in vec3 in_normal;
#if LIGHT_AT_VERTEX
smooth out vec3 v_front;
#if TWO_SIDED
smooth out vec3 v_back;
#endif
#else
smooth out vec3 v_position;
smooth out vec3 v_normal;
#endif
#endif

void main() {
#if LIGHT_AT_FACET
    uint tri = uint(gl_VertexID) / 3u, k = uint(gl_VertexID) % 3u;
    vec3 p = corner(faces[3u * tri + k]);
    gl_Position = u_clip_from_eye * vec4(p, 1.0);
    v_front = vec3(0.0);
#if TWO_SIDED
    v_back = vec3(0.0);
#endif
    if (k == 0u) {
        vec3 p0 = p, p1 = corner(faces[3u * tri + 1u]), p2 = corner(faces[3u * tri + 2u]);
        vec3 center = (p0 + p1 + p2) / 3.0;
        vec3 N = normalize(cross(p1 - p0, p2 - p0));
        vec3 V = view_to_eye(center);
        v_front = shade(center, N, V);
#if TWO_SIDED
        v_back = shade(center, -N, V);
#endif
    }
#else
    gl_Position = u_clip_from_eye * vec4(in_position, 1.0);
#if LIGHT_AT_VERTEX
    vec3 V = view_to_eye(in_position);
    v_front = shade(in_position, in_normal, V);
#if TWO_SIDED
    v_back = shade(in_position, -in_normal, V);
#endif
#else
    v_position = in_position;
    v_normal = in_normal;
#endif
#endif
}
