// Provides: scale-safe vector helpers in `real` (requires real.glsl).
//   real max_abs(real3 v)
//   real safe_length(real3 v)         |v| without overflow or underflow of |v|^2
//                                     (Inf only where |v| itself is beyond REAL_MAX)
//   real3 safe_normalize(real3 v)     zero stays zero; no overflow or underflow
//                                     for any finite v (scaled by max |v_i| first)
//   real3 safe_length_normalize(real3 v, out real len)   both of the above for one v, the
//                                     same bits, with the scaled path's work done once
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
