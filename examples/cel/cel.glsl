// Two-band cel shading, a user's lighting model (docs/lighting-models.md):
//   ambient   ka Ia Cd
//   diffuse   I kd band(N.L) Cd,  band = 0 at N.L = 0, 0.3 from 0.05, 1 from 0.55 (smoothsteps
//                                 over 0..0.05 and 0.45..0.55)
//   highlight I ks lit(N.L) step(R.V) Cs,  step = 0 below R.V = 0.9, 1 above 0.95 (a smoothstep),
//                                 lit = the smoothstep of N.L over 0..0.05
// Every edge is a smoothstep, the terminator too, so the model is continuous: rounding moves a
// colour by at most the steepest slope (1.5 / 0.05 = 30) times the rounding, never by a band.
// Twin: cel.py beside this file.

real smooth_band(real x, real lo, real hi) {
    real t = clamp((x - lo) / (hi - lo), R(0), R(1));
    return t * t * (R(3) - R(2) * t);
}

real3 model_ambient(real3 Ia, Material m) {
    return m.ka * Ia * m.Cd;
}

real3 model_light(real3 N, real3 L, real3 V, real3 I, Material m) {
    real ndl = dot(N, L);
    if (ndl <= R(0)) return R3(0);
    real lit = smooth_band(ndl, R(0), R(0.05));
    real3 c = R3(0);
#if DIFFUSE
    c += m.kd * (R(0.3) * lit + R(0.7) * smooth_band(ndl, R(0.45), R(0.55))) * m.Cd;
#endif
#if HIGHLIGHT
    real3 Rv = R(2) * ndl * N - L;
    c += m.ks * lit * smooth_band(dot(Rv, V), R(0.9), R(0.95)) * m.Cs;
#endif
    return I * c;
}
