// Provides: scale-safe vector helpers in `real` (requires real.glsl).
//   real max_abs(real3 v)
//   real safe_length(real3 v)         |v| without overflow or underflow of |v|^2
//                                     (Inf only where |v| itself is beyond REAL_MAX)
//   real3 safe_normalize(real3 v)     zero stays zero; no overflow or underflow
//                                     for any finite v (scaled first: by a power of two
//                                     from max |v_i| in fp32 and fp64, by max |v_i| in fp16)
//   real3 safe_length_normalize(real3 v, out real len)   both of the above for one v, the
//                                     same bits, with the scaling done once
//   real3 face_normal(real3 p0, real3 p1, real3 p2)   normalize(cross(p1-p0, p2-p0)),
//                                     zero for a triangle degenerate in `real`
//   real3 stored_face_normal(ireal3 p0, ireal3 p1, ireal3 p2)   the face normal of corners as
//                                     stored (float32 for fp16): for fp16 in float64, so that a
//                                     sliver keeps a normal that float16 edges would lose
#ifndef VECTORS_GLSL
#define VECTORS_GLSL

#include "guards.glsl"

real max_abs(real3 v) {
    real3 a = abs(v);
    return max(a.x, max(a.y, a.z));
}

#if FAST_NORMALIZE
// [render] arithmetic = "fast" (docs/lighting-models.md, "Fast arithmetic"):
// v scaled by a power of two chosen from max |v_i| (exact), then by one
// reciprocal of max |v_i| and normalized with inversesqrt: one division
// where the exact scaled path pays six and two square roots (lavapipe runs
// both sides of its branch). The scale keeps 1 / m normal for any finite
// m, so zero stays zero and no finite v gives NaN or Inf (|v| itself
// beyond REAL_MAX excepted, as in the exact path).
// fp16 normalizes in float32 (then rounds once): the scaling, the
// reciprocal and the inversesqrt each rounding in float16 put the unit
// vector 1e-3 off, which a high exponent (n = 5000) turns into a wrong
// highlight.
#if PRECISION == 64
#define nreal double
#define nreal3 dvec3
#define FAST_SCALE_HI 1.3407807929942597e154lf  // 2^512
#define FAST_SCALE_LO 7.458340731200207e-155lf  // 2^-512
#else
#define nreal float
#define nreal3 vec3
#define FAST_SCALE_HI 18446744073709551616.0    // 2^64
#define FAST_SCALE_LO 5.421010862427522e-20     // 2^-64
#endif
real3 fast_length_normalize(real3 v_in, out real len) {
    nreal3 v = nreal3(v_in);
    nreal3 a = abs(v);
    nreal m = max(a.x, max(a.y, a.z));
    nreal s = m > FAST_SCALE_HI ? FAST_SCALE_LO : (m < FAST_SCALE_LO ? FAST_SCALE_HI : nreal(1));
    nreal3 u = (s * v) * (nreal(1) / (s * m));  // max |u_i| = 1 (within an ulp)
    nreal d2 = dot(u, u);                       // in [1, 3]
    nreal q = inversesqrt(d2);
    bool nonzero = m > nreal(0);
    len = nonzero ? real(m * (d2 * q)) : R(0);
    return nonzero ? real3(u * q) : R3(0);
}
#undef nreal
#undef nreal3
#endif

#ifndef POLYSHADE_DIVIDED_NORMALIZE
#define POLYSHADE_DIVIDED_NORMALIZE 0
#endif

#define POW2_NORMALIZE (!FAST_NORMALIZE && GUARD_SCALED_NORMALIZE && PRECISION != 16 && !POLYSHADE_DIVIDED_NORMALIZE)
#if FAST_NORMALIZE
real3 safe_length_normalize(real3 v, out real len) {
    return fast_length_normalize(v, len);
}
#elif POW2_NORMALIZE
// u = v 2^S, where 2^S (S = T - E, E the exponent of m = max |v_i|,
// m = 2^E f with 1 <= f < 2; T = 60 in float32, 500 in float64) is a power
// of two made from m's exponent bits: u is exact, its largest component lies
// in [2^T, 2^(T+1)) (below that for m under 2^(T-127), where 2^S stops at
// 2^127), so |u|^2 can neither overflow nor underflow whatever the scale of
// v; then the plain formula on u, and the length scaled back by 2^-S. Square
// root and division commute with powers of four (lavapipe's inversesqrt is a
// square root and a division), so u inversesqrt(u.u) and sqrt(u.u) 2^-S are
// the very bits of v inversesqrt(v.v) and sqrt(v.v) wherever those neither
// overflow nor underflow, and within a few roundings of the exact values
// where they would (tests/test_normalize.py). T is large so that a
// unit-vector component that is subnormal is rounded once, in the last
// product, as the plain formula rounds it. No branch and no division by m:
// lavapipe runs both sides of a branch under a lane mask, so a branch
// between the plain formula and a path scaled by 1 / m paid six divisions
// and a square root more at every pixel and light.
#if PRECISION == 64
#define POW2_DOWN_BITS 0x9F200000u   // (T + 2 x 1023) << 20, T = 500: 2^S's high word is this - hi
#define POW2_HI_LO 0x1F400000u       // E >= T - 1023 (2^S at most 2^1023)
#define POW2_HI_HI 0x7FE00000u       // E <= 1023 (Inf and NaN as the largest finite m)
#define POW2_UP_A 3.054936363499605e-151lf  // 2^-500
// down = 2^S and up = 2^E' (E' = max(E, T - 1023) in float64, max(E, T - 127) in float32), so
// that 2^-S = 2^-T 2^E': powers of two written straight into the exponent bits
void pow2_scales(double m, out double down, out double up) {
    uint hi = clamp(unpackDouble2x32(m).y & 0x7FF00000u, POW2_HI_LO, POW2_HI_HI);
    down = packDouble2x32(uvec2(0u, POW2_DOWN_BITS - hi));
    up = packDouble2x32(uvec2(0u, hi));
}
#else
#define POW2_DOWN_BITS 0x9D000000u   // (T + 2 x 127) << 23, T = 60
#define POW2_HI_LO 0x1E000000u       // E >= T - 127 (2^S at most 2^127)
#define POW2_HI_HI 0x7F000000u       // E <= 127 (Inf and NaN as the largest finite m)
#define POW2_UP_A 8.673617379884035e-19  // 2^-60
void pow2_scales(float m, out float down, out float up) {
    uint hi = clamp(floatBitsToUint(m) & 0x7F800000u, POW2_HI_LO, POW2_HI_HI);
    down = uintBitsToFloat(POW2_DOWN_BITS - hi);
    up = uintBitsToFloat(hi);
}
#endif

// the unit vector, and |v| = sqrt(u.u) 2^-S in `len` as (sqrt(u.u) 2^-T) 2^E': both products
// exact (but where |v| itself leaves the range)
real3 safe_length_normalize(real3 v, out real len) {
    real m = max_abs(v), down, up;
    pow2_scales(m, down, up);
    real3 u = v * down;
    real d2 = dot(u, u);
    len = (sqrt(d2) * POW2_UP_A) * up;
    real3 n = u * inversesqrt(d2);
#if GUARD_ZERO_VECTOR
    return m > R(0) ? n : R3(0);
#else
    return n;
#endif
}
#endif

#if FAST_NORMALIZE || POW2_NORMALIZE
// one function gives both: the compiler drops the half a caller does not use
real safe_length(real3 v) {
    real len;
    safe_length_normalize(v, len);
    return len;
}

real3 safe_normalize(real3 v) {
    real len;
    return safe_length_normalize(v, len);
}
#else
// fp16 (and the guard off): the plain formula where |v|^2 is in range, a path
// scaled by max |v_i| elsewhere, both evaluated (lavapipe) and one kept;
// -DPOLYSHADE_DIVIDED_NORMALIZE=1 compiles this for float32 and float64 too (to time it)

real safe_length(real3 v) {
#if GUARD_SCALED_NORMALIZE
    real d2 = dot(v, v);
    if (d2 > SQ_MIN && d2 < SQ_MAX) return sqrt(d2);
    real m = max_abs(v);
    if (!(m > R(0))) return R(0);
    return m * length(v / m);
#else
    return length(v);
#endif
}

real3 safe_normalize(real3 v) {
#if GUARD_SCALED_NORMALIZE
    real d2 = dot(v, v);
    if (d2 > SQ_MIN && d2 < SQ_MAX) return v * inversesqrt(d2);
    real m = max_abs(v);
#if GUARD_ZERO_VECTOR
    if (!(m > R(0))) return R3(0);
#endif
    real3 u = v / m;
    return u / length(u);
#else
#if GUARD_ZERO_VECTOR
    if (!(max_abs(v) > R(0))) return R3(0);
#endif
    return v / length(v);
#endif
}

// safe_normalize(v), with safe_length(v) in `len`: the same operations on
// the same values, so the same bits, but dot(v, v) and the scaled path
// (max |v_i|, v / m, |v / m|) are evaluated once for both. On a CPU device
// both sides of a branch run under a lane mask, so the scaled path is paid
// at every pixel whether or not a lane takes it: sharing it halves that.
real3 safe_length_normalize(real3 v, out real len) {
#if GUARD_SCALED_NORMALIZE
    real d2 = dot(v, v);
    if (d2 > SQ_MIN && d2 < SQ_MAX) {
        len = sqrt(d2);
        return v * inversesqrt(d2);
    }
    real m = max_abs(v);
    if (!(m > R(0))) {
        len = R(0);
#if GUARD_ZERO_VECTOR
        return R3(0);
#endif
    }
    real3 u = v / m;
    real lu = length(u);
    if (m > R(0)) len = m * lu;
    return u / lu;
#else
    len = length(v);
#if GUARD_ZERO_VECTOR
    if (!(max_abs(v) > R(0))) return R3(0);
#endif
    return v / length(v);
#endif
}
#endif  // FAST_NORMALIZE || POW2_NORMALIZE

real3 face_normal(real3 p0, real3 p1, real3 p2) {
    // half edges: exact, and never Inf however far apart the corners are
    real3 e1 = HALF_SUB3(p1, p0), e2 = HALF_SUB3(p2, p0);
#if GUARD_FACE_EDGE_SCALE
    // scale the edges first: the cross product of tiny edges underflows and
    // of huge ones overflows long before the normal itself is in danger
    real s = max(max_abs(e1), max_abs(e2));
#if GUARD_ZERO_VECTOR
    if (!(s > R(0) && s <= REAL_MAX)) return R3(0);
#endif
    return safe_normalize(cross(e1 / s, e2 / s));
#else
    return safe_normalize(cross(e1, e2));
#endif
}

// fp16: the corners are float32 (ireal, real.glsl), so in float64 their
// differences are exact and their cross product can neither overflow nor
// underflow; a sliver 0.003 px wide at 48 px has edges whose float16 cross
// product is zero, and it would get the ambient term only. fp32 / fp64:
// face_normal in real, unchanged.
real3 stored_face_normal(ireal3 p0, ireal3 p1, ireal3 p2) {
#if PRECISION == 16
    dvec3 n = cross(dvec3(p1) - dvec3(p0), dvec3(p2) - dvec3(p0));
    double len = length(n);
    return len > 0.0lf ? real3(n / len) : R3(0);
#else
    return face_normal(p0, p1, p2);
#endif
}

#endif
