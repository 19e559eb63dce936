// The Blinn-Phong lighting model: Phong's, with the specular base taken from the half vector.
//   model_ambient = ka Ia Cd
//   model_light   = I (kd max(0, N.L) Cd + ks max(0, N.H)^n Cs [N.L > 0]),  H = normalize(L + V)
// The specular term is 0 where L + V = 0 (no half vector), n = 0 included.
// Interface and spaces: docs/lighting-models.md. Twin: polyshade/shading/blinn_phong.py.

// model_light is zero wherever N.L <= 0: a SIMD group none of whose lanes a
// light reaches may skip it (glsl/shade/lights.glsl)
#define MODEL_DARK_WHEN_NL_NONPOSITIVE 1

real3 model_ambient(real3 Ia, Material m) {
    return m.ka * Ia * m.Cd;
}

real3 model_light(real3 N, real3 L, real3 V, real3 I, Material m) {
    real ndl = dot(N, L);
    if (ndl <= R(0)) return R3(0);
    real3 c = R3(0);
#if DIFFUSE
    c += m.kd * ndl * m.Cd;
#endif
#if SPECULAR
    real3 H = safe_normalize(L + V);  // zero where L + V is
    if (H != R3(0)) c += m.ks * specular_power(dot(N, H), m.shininess) * m.Cs;
#endif
    return I * c;
}
