// Provides: scale-safe vector helpers in `real` (requires real.glsl).
//   real max_abs(real3 v)
//   real3 safe_normalize(real3 v)     zero stays zero; no overflow or underflow
//                                     for any finite v (scaled by max |v_i| first)
//   real3 face_normal(real3 p0, real3 p1, real3 p2)   normalize(cross(p1-p0, p2-p0))
#ifndef VECTORS_GLSL
#define VECTORS_GLSL

real max_abs(real3 v) {
    real3 a = abs(v);
    return max(a.x, max(a.y, a.z));
}

real3 safe_normalize(real3 v) {
    real m = max_abs(v);
    if (!(m > R(0))) return R3(0);
    real3 u = v / m;
    return u / length(u);
}

real3 face_normal(real3 p0, real3 p1, real3 p2) {
    real3 e1 = p1 - p0, e2 = p2 - p0;
    // scale the edges first: the cross product of tiny edges underflows and
    // of huge ones overflows long before the normal itself is in danger
    real s = max(max_abs(e1), max_abs(e2));
    if (!(s > R(0))) return R3(0);
    return safe_normalize(cross(e1 / s, e2 / s));
}

#endif
