// Plane equations of the interpolants ([render] interpolants = "planes",
// PLANES 1): the payload pass (glsl/passes/payload.comp) sets them up once a
// triangle (and once a fan piece) from the facet pass's weight rows and the
// corner values; the shade pass then evaluates a few multiply-adds a pixel
// instead of the barycentric weights b = e / (e0 + e1 + e2) and the sum over
// the corners. It rounds differently from the weights: an option, never the
// default (its error against the float64 reference: tests/test_planes.py).
//
// The weight rows r0, r1, r2 give e_k = r_k . q with q = (dx, dy, 1), the
// offsets of a pixel centre from the rows' origin, and b = e / (S . q) with
// S = r0 + r1 + r2. An attribute A = A0 + b1 D1 + b2 D2 (A0 the first
// corner's value, D1, D2 the differences to the others) is, component by
// component,
//   A = A0 + (P . q) / (S . q),    P = D1 r1 + D2 r2     (perspective: the
//        planes of A/w and 1/w, up to a common factor, as GPUs interpolate)
//   A = (A0 + P.z / S.z) + (P.x / S.z) dx + (P.y / S.z) dy     (screen: there
//        the weights are affine in x, y and S . q is the constant S.z)
// A0 stays apart in the perspective form, and P is 0 where the corners are
// equal, so equal corner values still interpolate to exactly that value.
//
// Rows a triangle (PLANE_ROWS, the host's polyshade.render.plan.plane_rows),
// kept in buffers of three rows a triangle each (tri_planes0..2), the size of
// the weight rows, so a mesh splits into the same chunks:
//   Gouraud screen       (Cx, ox) (Cy, oy) (C, 0)
//   Gouraud perspective  (Px, ox) (Py, oy) (Pz, 0) (C0, 0) (S, 0)
//   Phong screen         (Hx, ox) (Hy, oy) (H, obj) (Mx, Nf.x) (My, Nf.y) (M, Nf.z)
//   Phong perspective    the same six with H, M the constants Pz, then
//                        (p0 / 2, 0) (n0, 0) (S, 0)
// where C is the colour, H the position in halves (Pi = 2 H, as the weights'
// path halves its differences: huge coordinates must not overflow), M the
// normal, ox, oy the rows' origin, obj = object + 1, negated for a back
// face, and Nf the stored face normal (the short-normal fallback).
// Guards: the setup runs in float64. In the perspective form P and S are
// divided by a common power of two where the sums a pixel makes would pass
// half float32's range (vertices at 3e38); a triangle whose planes still
// cannot be finite over the image (screen: a sliver with huge coordinates,
// a degenerate fan piece with S.z = 0) gets constant planes, its first
// corner's value, so no pixel can see a NaN or an infinity.
// Requires real.glsl, texel.glsl (and the payload pass's or shade pass's bindings).
#ifndef SHADE_PLANES_GLSL
#define SHADE_PLANES_GLSL

#ifndef PLANES
#define PLANES 0
#endif

#if PLANES
#ifndef ireal2
#if PRECISION == 64
#define ireal2 dvec2
#else
#define ireal2 vec2
#endif
#endif
#if LIGHT_AT_VERTEX
#define PLANE_VECTORS 1
#else
#define PLANE_VECTORS 2
#endif
#if SCREEN_INTERPOLATION
#define PLANE_ROWS (3 * PLANE_VECTORS)
#else
#define PLANE_ROWS (4 * PLANE_VECTORS + 1)
#endif

// one attribute's planes: the coefficients of dx, of dy and the constant, per component
struct Planes3 { dvec3 x, y, z; };

#ifdef PLANES_SETUP
// A bound on what a pixel's evaluation sums, (|x| + |y|) (W + H) + |z|: kept
// at most half the interpolation type's largest finite value (2^127 in
// float32), every partial sum and the result stay finite. (A0 is a stored
// value: finite; in the perspective form (P . q) / (S . q) is a weighted sum
// of the differences, as b1 D1 + b2 D2 is.)
#if PRECISION == 64
const double PLANE_LIMIT = 1e307lf;
#else
const double PLANE_LIMIT = 1.7e38lf;
#endif

Planes3 planes_of(dvec3 r1, dvec3 r2, dvec3 S, dvec3 a0, dvec3 d1, dvec3 d2) {
    Planes3 p;
    p.x = d1 * r1.x + d2 * r2.x;
    p.y = d1 * r1.y + d2 * r2.y;
    p.z = d1 * r1.z + d2 * r2.z;
#if SCREEN_INTERPOLATION
    double inv = 1.0lf / S.z;
    p.x *= inv; p.y *= inv; p.z = a0 + p.z * inv;
#endif
    return p;
}

// the largest sum a pixel's evaluation of p makes (NaN propagates: the tests below fail)
double plane_bound(Planes3 p) {
    dvec3 m = (abs(p.x) + abs(p.y)) * double(frame.size.x + frame.size.y) + abs(p.z);
    return max(m.x, max(m.y, m.z));
}

// constant planes: the first corner's value everywhere
Planes3 constant_planes(dvec3 a0) {
#if SCREEN_INTERPOLATION
    return Planes3(dvec3(0.0lf), dvec3(0.0lf), a0);
#else
    return Planes3(dvec3(0.0lf), dvec3(0.0lf), dvec3(0.0lf));
#endif
}

#if SCREEN_INTERPOLATION
// screen: each attribute's planes are its values; past the bound (or S.z = 0) they are constant
Planes3 guarded(Planes3 p, dvec3 S, dvec3 a0) {
    return plane_bound(p) <= PLANE_LIMIT && S.z != 0.0lf ? p : constant_planes(a0);
}
#else
// perspective: A = A0 + (P . q) / (S . q) does not change when P and S are divided by
// the same power of two k, which brings the largest bound under PLANE_LIMIT (vertices at
// 3e38 have P past float32's range); if that is not finite, or S is 0, every attribute is
// constant (the caller's fallback)
bool scale_planes(inout Planes3 a, inout Planes3 b, inout dvec3 S) {
    double m = max(plane_bound(a), plane_bound(b));
    if (isnan(m) || isinf(m) || all(equal(S, dvec3(0.0lf)))) return false;
    int e = 0;
    frexp(m / PLANE_LIMIT, e);  // m / PLANE_LIMIT < 2^e
    double k = m > PLANE_LIMIT ? ldexp(1.0lf, e) : 1.0lf;
    a.x /= k; a.y /= k; a.z /= k; b.x /= k; b.y /= k; b.z /= k; S /= k;
    return max(abs(S.x), max(abs(S.y), abs(S.z))) >= 1e-30lf;  // S stays normal in float32
}
#endif
#endif

#ifdef PLANES_EVAL
// a pixel's offsets from the planes' origin: small integers + 0.5, exact in float32
ireal2 plane_offsets(sreal4 row0, sreal4 row1, ivec2 pixel) {
    vec2 d = vec2(pixel) + 0.5 - vec2(float(row0.w), float(row1.w));
    return ireal2(ireal(d.x), ireal(d.y));
}

#if SCREEN_INTERPOLATION
// A = C + Cx dx + Cy dy
ireal3 eval_planes(ireal3 x, ireal3 y, ireal3 z, ireal2 d) {
    return z + x * d.x + y * d.y;
}
#else
// A = A0 + (P . q) / (S . q), with inv = 1 / (S . q) shared by every attribute
ireal eval_inverse(ireal3 S, ireal2 d) {
    return ireal(1) / (S.x * d.x + S.y * d.y + S.z);
}
ireal3 eval_planes(ireal3 x, ireal3 y, ireal3 z, ireal3 a0, ireal2 d, ireal inv) {
    return a0 + (x * d.x + y * d.y + z) * inv;
}
#endif
#endif

#endif
#endif
