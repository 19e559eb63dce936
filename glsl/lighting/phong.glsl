// The Phong lighting model (the default, and the rendering contract's):
//   model_ambient = ka Ia Cd
//   model_light   = I (kd max(0, N.L) Cd + ks max(0, R.V)^n Cs [N.L > 0]),  R = 2 (N.L) N - L
// Interface and spaces: docs/lighting-models.md. Twin: polyshade/shading/phong.py.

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
#if FAST_RV
    // arithmetic = "fast": R.V = 2 (N.L)(N.V) - L.V, two dots where R takes six operations more
    c += m.ks * specular_power(R(2) * ndl * dot(N, V) - dot(L, V), m.shininess) * m.Cs;
#else
    real3 Rv = R(2) * ndl * N - L;
    c += m.ks * specular_power(dot(Rv, V), m.shininess) * m.Cs;
#endif
#endif
    return I * c;
}
