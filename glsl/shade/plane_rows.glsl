// The shade pass's read of the payload pass's plane rows (PLANES 1,
// glsl/shade/planes.glsl): sreal4 plane_row(uint tri, uint fan, int k), row
// k of the triangle's planes, or of its fan piece's (screen interpolation,
// a near-clipped triangle: the fan table's slot, as weight_rows finds it).
// Requires texel.glsl, planes.glsl and the tri_flags binding (common.glsl).
#ifndef SHADE_PLANE_ROWS_GLSL
#define SHADE_PLANE_ROWS_GLSL

TEXEL_F4(30, TriPlanes0, tri_planes0);
#if PLANE_ROWS > 3
TEXEL_F4(31, TriPlanes1, tri_planes1);
#endif
#if PLANE_ROWS > 6
TEXEL_F4(32, TriPlanes2, tri_planes2);
#endif
#if SCREEN_INTERPOLATION
layout(std430, binding = 33) readonly buffer FanPlanes0 { sreal4 fan_planes0[]; };
#if PLANE_ROWS > 3
layout(std430, binding = 34) readonly buffer FanPlanes1 { sreal4 fan_planes1[]; };
#endif
#endif

sreal4 plane_row(uint tri, uint fan, int k) {
    uint j = uint(k % 3);
#if SCREEN_INTERPOLATION
    if (fan != 0u) {
        uint i = 3u * ((FETCH(tri_flags, tri).x >> 2) - 1u + fan - 1u) + j;
#if PLANE_ROWS > 3
        if (k >= 3) return fan_planes1[i];
#endif
        return fan_planes0[i];
    }
#endif
    uint i = 3u * tri + j;
#if PLANE_ROWS > 6
    if (k >= 6) return sreal4(FETCH(tri_planes2, i));
#endif
#if PLANE_ROWS > 3
    if (k >= 3) return sreal4(FETCH(tri_planes1, i));
#endif
    return sreal4(FETCH(tri_planes0, i));
}

#endif
