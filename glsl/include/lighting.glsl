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

// FAST_POW (on with FAST_ARITHMETIC: 1) picks the specular power's form;
// the others are kept to be timed against it (bench/arithmetic.py
// --candidates, docs/benchmarks.md "Fast arithmetic"):
//   1  fast_pow below: degree-3 polynomials, float32, no division (the fast path)
//   2  exp2(n log2 x) with GLSL's exp2 and log2, float32
//   3  Schlick's rational x / (n - n x + x) (absolute error up to 0.2: timed only)
//   4  repeated squaring over the bits of int(n) (integer n only: timed only)
//   5  fast_pow with degree-5 polynomials
#if FAST_POW == 1 || FAST_POW == 5
// x^n = 2^(n log2 x) for x in (0, 1), n > 0 (the guards of specular_power
// see to that), in float32 for every precision and without a division:
// x = f 2^e with f in [0.5, 1), log2 x = e + (f - 1) g(f), g a fit of
// log2(f) / (f - 1), so that y = n log2 x has a small *relative* error
// however close x is to 1; then 2^y = 2^k 2^t (k = floor y, t in [0, 1)),
// 2^t a polynomial and 2^k added to its exponent bits. y is clamped at
// -126: below, 2^-126 q (about 1e-38) stands for 0. Degree 3 (FAST_POW 1):
// |g error| / g < 3.2e-4, 2^t relative error < 8.7e-5, so |fast_pow - x^n|
// < 3.2e-4 max_y(ln 2 |y| 2^y) + 8.7e-5 = 3.2e-4 / e + 8.7e-5 < 2.1e-4
// (tests/test_arithmetic.py checks it, and the images, against float64).
float fast_pow(float x, float n) {
    int bits = floatBitsToInt(x);
    float e = float((bits >> 23) - 126);
    float f = intBitsToFloat((bits & 0x007FFFFF) | 0x3F000000);
    float d = f - 0.75;
#if FAST_POW == 1
    float g = ((-0.9888860583305359 * d + 0.9787403345108032) * d - 1.0524545907974243) * d
              + 1.6596359014511108;
#else
    float g = ((((-1.2210066318511963 * d + 1.0774749517440796) * d - 0.8962876200675964) * d
               + 0.9114679098129272) * d - 1.0538151264190674) * d + 1.6601606607437134;
#endif
    float y = max(n * (e + (f - 1.0) * g), -126.0);
    float k = floor(y);
    float t = y - k;
#if FAST_POW == 1
    float q = ((0.07706151902675629 * t + 0.22765089571475983) * t + 0.6951155066490173) * t + 1.0;
#else
    float q = ((((0.0018670783611014485 * t + 0.009017136879265308) * t + 0.05579983815550804) * t
               + 0.24016447365283966) * t + 0.6931512951850891) * t + 1.0;
#endif
    return intBitsToFloat(floatBitsToInt(q) + (int(k) << 23));
}
#undef POW_REAL
// float(x) of a double just below 1 may round to 1.0, whose bits give e = 1,
// f = 0.5 and a log2 off by the fit's error at f = 0.5: held below 1
#define POW_REAL(x, n) real(fast_pow(min(float(x), 0.99999994), float(n)))
#elif FAST_POW == 2
#undef POW_REAL
#define POW_REAL(x, n) real(exp2(float(n) * log2(float(x))))
#elif FAST_POW == 3
#undef POW_REAL
#define POW_REAL(x, n) ((x) / ((n) - (n) * (x) + (x)))
#elif FAST_POW == 4
real pow_squaring(real x, real n) {
    real r = R(1), b = x;
    for (int k = int(n); k > 0; k >>= 1) {
        if ((k & 1) != 0) r *= b;
        b *= b;
    }
    return r;
}
#undef POW_REAL
#define POW_REAL(x, n) pow_squaring(x, n)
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
// GREY_POINT_LIGHTS 1: every point light's intensity has r = g = b (set by
// polyshade.render.plan for the specialized pipelines, and by the graphics backend)
#ifndef GREY_POINT_LIGHTS
#define GREY_POINT_LIGHTS 0
#endif
real3 attenuated(real3 I, real3 abc, real d) {
#if GUARD_ATTENUATION_HORNER
    real att = abc.x + ((abc.y > R(0) || abc.z > R(0)) ? d * (abc.y + abc.z * d) : R(0));
#else
    real att = abc.x + abc.y * d + abc.z * d * d;
#endif
#if GREY_POINT_LIGHTS
    // every point light grey (the plan knows): I.x / a is I.y / a and I.z / a bit for bit, so one
    // division gives the three channels where three were made
    real g = I.x;
#else
    real3 g = I;
#endif
#if GUARD_INTENSITY_SATURATE && FAST_DIVIDE
    // one reciprocal, then multiplies (arithmetic = "fast"); 1 / REAL_TINY is finite
    return R3(min(g * (R(1) / max(att, REAL_TINY)), REAL_MAX));
#elif GUARD_INTENSITY_SATURATE
    return R3(min(g / max(att, REAL_TINY), REAL_MAX));
#else
    return R3(g / att);
#endif
}

#include "lighting_model.glsl"

#endif
