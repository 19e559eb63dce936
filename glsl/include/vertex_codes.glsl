// Provides: what the vertex pass records of each vertex for the facet pass's
// culling (SNAPPED_VERTICES): its screen position snapped to 1/256 px, or its
// outcode where it has no plain one, so that the facet pass culls most
// triangles from three 8-byte records, in integers, where it read three
// float64 clip positions and made nine float64 divisions
// (docs/rasterization.md, "Culling from snapped vertices").
//   uvec2 vertex_record(dvec4 clip, dvec2 size)
//   uint outcode(dvec4 clip)
//   const uint NOT_PLAIN, CODE_OUTSIDE
// Requires geometry.glsl and raster.glsl.
#ifndef VERTEX_CODES_GLSL
#define VERTEX_CODES_GLSL

// x < -w, x > w, y < -w, y > w, z < -w, z > w, one bit each (false, so 0,
// where a coordinate is NaN): three vertices lie beyond one plane where the
// AND of their codes is not 0 (facet.comp outside_one_plane)
const uint CODE_OUTSIDE = 63u;
uint outcode(dvec4 c) {
    return (c.x < -c.w ? 1u : 0u) | (c.x > c.w ? 2u : 0u) | (c.y < -c.w ? 4u : 0u)
         | (c.y > c.w ? 8u : 0u) | (c.z < -c.w ? 16u : 0u) | (c.z > c.w ? 32u : 0u);
}
// the first word of a vertex that is not plain (below); the second holds its outcode
const uint NOT_PLAIN = 0x80000000u;

// A plain vertex (w > 0, every clip coordinate finite, within the near and
// far planes and the guard band): (snapped x, snapped y), as snap_triangle
// snaps it, in 1/256 px (each within 2^30 of 0, so never NOT_PLAIN). Any
// other vertex: (NOT_PLAIN, its outcode).
uvec2 vertex_record(dvec4 c, dvec2 size) {
    bool finite = !any(isnan(c)) && !any(isinf(c));
    bool plain = finite && c.w > 0.0lf && c.z + c.w >= 0.0lf && c.w - c.z >= 0.0lf;
    uvec2 r = uvec2(NOT_PLAIN, outcode(c));
    if (plain) {
        dvec3 s = to_screen(c, size);
        if (!beyond_guard(s, size)) r = uvec2(snap(s.xy));
    }
    return r;
}

#endif
