// The OpenGL peer's fragment stage: the colour into an RGBA32F attachment.
#if LIGHT_AT_FACET
flat in vec3 v_front;
#if TWO_SIDED
flat in vec3 v_back;
#endif
#elif LIGHT_AT_VERTEX
smooth in vec3 v_front;
#if TWO_SIDED
smooth in vec3 v_back;
#endif
#else
smooth in vec3 v_position;
smooth in vec3 v_normal;
#endif

layout(location = 0) out vec4 out_color;

void main() {
#if LIGHT_AT_FACET || LIGHT_AT_VERTEX
#if TWO_SIDED
    out_color = vec4(clamp(gl_FrontFacing ? v_front : v_back, 0.0, 1.0), 1.0);
#else
    out_color = vec4(clamp(v_front, 0.0, 1.0), 1.0);
#endif
#else
    vec3 N = normalize(v_normal);
    if (!gl_FrontFacing) N = -N;
    out_color = vec4(shade(v_position, N, view_to_eye(v_position)), 1.0);
#endif
}
