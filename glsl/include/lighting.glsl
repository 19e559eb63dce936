// Provides: what every lighting model may use, and the scene's model itself, in `real`.
//   struct Material { real3 Cd; real ka; real3 Cs; real kd; real ks; real shininess; }
//   real specular_power(real x, real n)          max(0, x)^n with 0^0 = 1
//   real3 attenuated(real3 I, real3 abc, real d) I / (c + l d + q d^2)
//   real3 model_ambient(real3 Ia, Material m)    from the model's file, "lighting_model.glsl",
//   real3 model_light(real3 N, real3 L, real3 V, real3 I, Material m)
//                                                which the compiler finds in the model's
//                                                include directory (polyshade.gpu.shaders)
// Terms a scene lacks are compiled out: DIFFUSE, SPECULAR (or the model's own
// term names) are 0 then. Requires real.glsl.
#ifndef LIGHTING_GLSL
#define LIGHTING_GLSL

#include "guards.glsl"
#include "vectors.glsl"  // for the models: safe_normalize, safe_length

#if PRECISION == 64
// GLSL has no double pow/exp/log: x^n = 2^(n log2 x) with both halves
// evaluated in double by series (|error| < 4 ulp on [2^-1022, 1]).
double log2_d(double x) {
    int e;
    double m = frexp(x, e);  // x = m 2^e, m in [0.5, 1)
    if (m < 0.70710678118654752lf) { m *= 2.0lf; e -= 1; }
    double s = (m - 1.0lf) / (m + 1.0lf);
    double s2 = s * s;
    double term = s, sum = 0.0lf;
    for (int k = 0; k < 14; ++k) { sum += term / double(2 * k + 1); term *= s2; }
    return double(e) + 2.0lf * sum * 1.44269504088896340736lf;
}

double exp2_d(double y) {
    if (y < -1075.0lf) return 0.0lf;
    double k = floor(y);
    double f = (y - k) * 0.69314718055994530942lf;  // 2^(y-k) = e^f, f in [0, ln 2)
    double term = 1.0lf, sum = 1.0lf;
    for (int i = 1; i < 20; ++i) { term *= f / double(i); sum += term; }
    return ldexp(sum, int(k));
}

#define POW_REAL(x, n) exp2_d((n) * log2_d(x))
#else
#define POW_REAL(x, n) pow(x, n)
#endif

// SUBGROUP_EARLY_OUT (a pass that may use subgroup votes): where the gate
// x <= 0 is closed at every active lane of the SIMD group, the group skips
// the pow; exact, since each lane would return 0 anyway.
#ifndef SUBGROUP_EARLY_OUT
#define SUBGROUP_EARLY_OUT 0
#endif
real specular_power(real x, real n) {
#if GUARD_SHININESS_ZERO
    if (n == R(0)) return R(1);
#endif
#if GUARD_SPECULAR_BASE_NONPOSITIVE
#if SUBGROUP_EARLY_OUT
    if (subgroupAll(x <= R(0))) return R(0);
#endif
    if (x <= R(0)) return R(0);
#endif
#if GUARD_SPECULAR_BASE_CAP
    if (x >= R(1)) return R(1);
#endif
    return POW_REAL(x, n);
}

// A surface's material, in the precision type: Cd (diffuse and ambient
// colour), Cs (specular colour), the coefficients and the exponent.
struct Material { real3 Cd; real ka; real3 Cs; real kd; real ks; real shininess; };

// DIFFUSE = 0 / SPECULAR = 0 drop a term the scene does not have (every
// kd * Cd, or every ks * Cs, is zero): the sum is unchanged bit for bit,
// since x + 0 == x for the non-negative terms here.
#ifndef DIFFUSE
#define DIFFUSE 1
#endif
#ifndef SPECULAR
#define SPECULAR 1
#endif

// d may be Inf (a distance beyond REAL_MAX): the light then contributes 0,
// or I / c when l = q = 0.
real3 attenuated(real3 I, real3 abc, real d) {
#if GUARD_ATTENUATION_HORNER
    real att = abc.x + ((abc.y > R(0) || abc.z > R(0)) ? d * (abc.y + abc.z * d) : R(0));
#else
    real att = abc.x + abc.y * d + abc.z * d * d;
#endif
#if GUARD_INTENSITY_SATURATE
    return min(I / max(att, REAL_TINY), R3(REAL_MAX));
#else
    return I / att;
#endif
}

#include "lighting_model.glsl"

#endif
