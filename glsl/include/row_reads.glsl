// Provides:
//   uint read_rows(utextureBuffer keys, int x0, int y0, int rows, uint width)
// the first key of rows y0 .. y0 + rows - 1 (band rows, at least one) at column x0, read through
// a uniform texel view of the visibility buffer, the keys' low words OR'ed together.
//
// The rasterizers read them before their 64-bit atomics (ROW_READS: raster_large.comp's 8x8
// blocks, facet.comp's small boxes). On lavapipe such an atomic is a loop over the lanes of a
// load and a locked compare-and-swap, and no load starts before the locked instruction ahead of
// it ends, so each atomic that missed the cache waited for memory alone (a profile put 53% of
// soup2k's frame on those two instructions). These plain reads, a lane's rows and the SIMD
// group's lanes in flight together, bring in the lines the atomics then find in the cache. The
// value decides nothing: a caller keeps it under a test that is never true (no band has fewer
// than 0 rows), so that the reads are not compiled out.
// Requires GL_EXT_samplerless_texture_functions.
#ifndef ROW_READS_GLSL
#define ROW_READS_GLSL

uint read_rows(utextureBuffer keys, int x0, int y0, int rows, uint width) {
    uint touched = 0u;
    int r = 0;
    do {
        touched |= texelFetch(keys, int(uint(y0 + r) * width + uint(x0))).x;
    } while (++r < rows);
    return touched;
}

#endif
