// A triangle's shading values gathered from its corners: faces[tri], then
// its three vertices' colours (Gouraud) or positions and normals (Phong).
// The shade pass gathers them itself once per run of pixels, or, with the
// per-triangle payload (PAYLOAD 1), glsl/passes/payload.comp gathers them
// once per triangle and frame and stores them for the shade pass: the same
// functions either way, so the values are the same bits.
//   GouraudCorners gather_gouraud(uint tri)   C0 and the differences C1 - C0, C2 - C0
//   PhongCorners gather_phong(uint tri)        A0 and the halved / plain differences to A1, A2
// Requires real.glsl, texel.glsl, vectors.glsl (Phong) and the bindings
// faces, tri_flags and colors (Gouraud) or shade_positions and normals (Phong).
#ifndef SHADE_GATHER_GLSL
#define SHADE_GATHER_GLSL

#if LIGHT_AT_VERTEX
ireal3 vertex_color(uint v, uint side) {
    return ireal3(FETCH(colors, TWO_SIDED != 0 ? 2u * v + side : v).xyz);
}

struct GouraudCorners { ireal3 c0, d1, d2; };

GouraudCorners gather_gouraud(uint tri) {
    uvec4 f = FETCH(faces, tri);
    uint side = (FETCH(tri_flags, tri).x >> 1) & 1u;
    ireal3 c0 = vertex_color(f.x, side);
    return GouraudCorners(c0, vertex_color(f.y, side) - c0, vertex_color(f.z, side) - c0);
}
#endif

#if LIGHT_AT_PIXEL && LIT
// positions and normals as A0 and the halved / plain differences to A1, A2,
// in the interpolation type (ireal: float32 for fp16, real.glsl)
struct PhongCorners {
    ireal3 p0, p1, p2, h1, h2, n0, m1, m2;
    uint object;
    bool back;
};

PhongCorners gather_phong(uint tri) {
    uvec4 f = FETCH(faces, tri);
    PhongCorners d;
#if PRECISION == 16
    d.p0 = FETCH(shade_positions, f.x).xyz; d.p1 = FETCH(shade_positions, f.y).xyz; d.p2 = FETCH(shade_positions, f.z).xyz;
    d.h1 = 0.5 * d.p1 - 0.5 * d.p0; d.h2 = 0.5 * d.p2 - 0.5 * d.p0;  // halves: never Inf
#else
    d.p0 = TO_REAL3(FETCH(shade_positions, f.x).xyz); d.p1 = TO_REAL3(FETCH(shade_positions, f.y).xyz);
    d.p2 = TO_REAL3(FETCH(shade_positions, f.z).xyz);
    // in halves, guards.glsl HALF_SUB3: huge coordinates must not overflow
    d.h1 = HALF_SUB3(d.p1, d.p0); d.h2 = HALF_SUB3(d.p2, d.p0);
#endif
    d.n0 = ireal3(FETCH(normals, f.x).xyz);
    d.m1 = ireal3(FETCH(normals, f.y).xyz) - d.n0; d.m2 = ireal3(FETCH(normals, f.z).xyz) - d.n0;
    d.object = f.w & 0x7FFFFFFFu;
    d.back = ((FETCH(tri_flags, tri).x >> 1) & 1u) != 0u;
    return d;
}
#endif

#endif
