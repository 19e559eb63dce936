// Declares the scene's materials (binding 7) and lights (binding 8), and
// provides the sum of the lighting model over them:
//   real3 shade_point(real3 P, real3 N, real3 V, uint object, real3 ambient)
// P is the eye-relative world position (world position minus the eye),
// N the unit world normal (a zero N gets the ambient term only), V the unit
// vector towards the eye. This file, unlike include/, owns bindings: it is
// the one place where the lighting stages (vertex pass for Gouraud, facet
// pass for flat, phong.comp) meet the scene's data.
// Requires real.glsl and lighting.glsl.
#ifndef LIGHTS_GLSL
#define LIGHTS_GLSL

layout(constant_id = 0) const int N_DIR = 0;
layout(constant_id = 1) const int N_POINT = 0;

// per object: (Cd, ka), (Cs, kd), (ks, shininess, two_sided, 0)
layout(std430, binding = 7) readonly buffer Materials { sreal4 materials[]; };
// per light: directional (to_light, 0), (I, 0), unused; point (P_eye_rel, 0), (I, 0), (c, l, q, 0)
layout(std430, binding = 8) readonly buffer Lights { sreal4 lights[]; };

// A point light closer than this to the shaded point lights it along N
// (the limit of L as the light approaches the surface from outside).
#define LIGHT_ON_SURFACE_DISTANCE R(1e-30)

real3 shade_point(real3 P, real3 N, real3 V, uint object, real3 ambient) {
    sreal4 m0 = materials[3 * object], m1 = materials[3 * object + 1], m2 = materials[3 * object + 2];
    real3 Cd = real3(m0.xyz), Cs = real3(m1.xyz);
    real ka = real(m0.w), kd = real(m1.w), ks = real(m2.x), n = real(m2.y);
    real3 c = ka * ambient * Cd;
    for (int i = 0; i < N_DIR; ++i) {
        c += light_term(N, real3(lights[3 * i].xyz), V, real3(lights[3 * i + 1].xyz), kd, ks, n, Cd, Cs);
    }
    for (int i = 0; i < N_POINT; ++i) {
        int j = 3 * (N_DIR + i);
        real3 to_light = real3(lights[j].xyz) - P;
        real d = length(to_light);
        real3 L = d > LIGHT_ON_SURFACE_DISTANCE ? to_light / d : N;
        real3 I = attenuated(real3(lights[j + 1].xyz), real3(lights[j + 2].xyz), d);
        c += light_term(N, L, V, I, kd, ks, n, Cd, Cs);
    }
    return c;
}

#endif
