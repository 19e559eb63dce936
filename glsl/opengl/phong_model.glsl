// The OpenGL peer's lighting: the rendering contract's Phong model, summed
// over the scene's lights, written out plainly as an OpenGL program would
// carry it (polyshade's own passes use glsl/lighting/phong.glsl and
// glsl/shade/lights.glsl; the bench checks that the two give the same image):
//   c = ka Ia Cd + sum_i I_i (kd max(0, N.L) Cd + ks max(0, R.V)^n Cs [N.L > 0]),  R = 2 (N.L) N - L
// point lights attenuated by I / (c + l d + q d^2). P is eye-relative (world
// position minus the eye), N a unit normal, V the unit vector towards the eye.
// N_DIR, N_POINT: the light counts, fixed when the program is compiled.
uniform vec3 u_ambient;
uniform vec3 u_Cd;
uniform vec3 u_Cs;
uniform vec4 u_coeffs;  // ka, kd, ks, shininess
#if N_DIR > 0
uniform vec3 u_dir_L[N_DIR];  // unit vectors towards each light
uniform vec3 u_dir_I[N_DIR];
#endif
#if N_POINT > 0
uniform vec3 u_point_P[N_POINT];  // eye-relative
uniform vec3 u_point_I[N_POINT];
uniform vec3 u_point_att[N_POINT];  // constant, linear, quadratic
#endif

vec3 light_one(vec3 N, vec3 L, vec3 V, vec3 I) {
    float ndl = dot(N, L);
    if (ndl <= 0.0) return vec3(0.0);
    vec3 R = 2.0 * ndl * N - L;
    float s = u_coeffs.w == 0.0 ? 1.0 : pow(max(dot(R, V), 0.0), u_coeffs.w);
    return I * (u_coeffs.y * ndl * u_Cd + u_coeffs.z * s * u_Cs);
}

vec3 shade(vec3 P, vec3 N, vec3 V) {
    vec3 c = u_coeffs.x * u_ambient * u_Cd;
#if N_DIR > 0
    for (int i = 0; i < N_DIR; ++i) c += light_one(N, u_dir_L[i], V, u_dir_I[i]);
#endif
#if N_POINT > 0
    for (int i = 0; i < N_POINT; ++i) {
        vec3 to_light = u_point_P[i] - P;
        float d = length(to_light);
        vec3 a = u_point_att[i];
        c += light_one(N, to_light / d, V, u_point_I[i] / (a.x + a.y * d + a.z * d * d));
    }
#endif
    return clamp(c, 0.0, 1.0);
}

uniform vec4 u_view;  // xyz: the orthographic V; w = 1: orthographic
vec3 view_to_eye(vec3 P) {
    return u_view.w != 0.0 ? u_view.xyz : normalize(-P);
}
