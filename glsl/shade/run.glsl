// The main() of every shade pass: each lane shades SHADE_RUN consecutive
// pixels of a row, and reads a triangle's values (weights, vertex colours,
// positions, normals: whatever the mode needs) once for each run of pixels
// that show the same triangle, not once a pixel. On lavapipe every read
// whose address differs between lanes is a loop of scalar loads, so large
// triangles pay for their data once every SHADE_RUN pixels; a pixel-sized
// triangle costs what it did with one pixel a lane.
// The mode provides, before including this file:
//   struct TriangleData
//   TriangleData load_triangle(uint tri, uint fan)
//   real3 shade_pixel(TriangleData d, ivec2 pixel)
// and may define SHADE_PREPARE(): what a lane sets up once before its run
// (frame constants such as the lights' rows, read once instead of a pixel).
// Requires common.glsl.
#ifndef SHADE_RUN_GLSL
#define SHADE_RUN_GLSL

// SHADE_TILES (the host's choice, one chunk of faces): the workgroups are
// the tiles glsl/shade/occupancy.comp listed, 1 those that show a triangle
// (the shade pass), 2 those of background only (the background pass, which
// stores the background and nothing else); 0: one workgroup a tile of the
// band, all of them. The same pixels get the same values either way.
#ifndef SHADE_TILES
#define SHADE_TILES 0
#endif
#if SHADE_TILES
#include "shade_tiles.glsl"
#endif
#if PAIR_STORES && (SHADE_RUN % 2 != 0)
#error "PAIR_STORES needs an even SHADE_RUN"
#endif

// The first pixel (x, band row) of this lane's run.
ivec2 lane_origin() {
#if SHADE_TILES
    uvec2 n = shade_tile_counts(frame.size.x, pc.band_rows);
    uint w = gl_WorkGroupID.x + gl_WorkGroupID.y * DISPATCH_ROW;
    uint t = shade_tiles.list[SHADE_TILES == 1 ? w : n.x * n.y - 1u - w];
    return ivec2(int(t % n.x) * SHADE_TILE_W + int(gl_LocalInvocationID.x) * SHADE_RUN,
                 int(t / n.x) * SHADE_GROUP_Y + int(gl_LocalInvocationID.y));
#else
    return ivec2(int(gl_GlobalInvocationID.x) * SHADE_RUN, int(gl_GlobalInvocationID.y));
#endif
}

#if SHADE_TILES == 2
// a tile where no pixel shows a triangle: the background at each pixel
void main() {
    ivec2 o = lane_origin();
    if (o.y >= pc.band_rows) return;
    vec4 c = background_value();
    int i = 0;
#if PAIR_STORES
    do {  // the width is even and the run starts at an even column: pairs end at the row's end
        if (o.x + i >= frame.size.x) break;
        store_pair(ivec2(o.x + i, o.y), c, c);
    } while ((i += 2) < SHADE_RUN);
#else
    do {
        if (o.x + i >= frame.size.x) break;
        store_color(ivec2(o.x + i, o.y), c);
    } while (++i < SHADE_RUN);
#endif
}
#else

// lavapipe runs a SIMD group's branches under a lane mask and never jumps
// over an `if`: a load under `if (key != loaded)` is executed (masked) at
// every pixel. Only a loop ends early, when no lane is left in it, and it
// looks at that after its body (a loop whose exit test comes first runs its
// body once more with every lane masked). So the triangle's load sits in an
// outer loop and the pixels that show that triangle or the background in an
// inner one, both testing their end last (do-while): a group whose lanes
// each see one triangle for the whole run loads once (runs of 8 or more
// pixels: triangles of 1024 px or more). Each pixel is shaded from the same
// values as before: the same bits.
void main() {
    ivec2 origin = lane_origin();
    int y = origin.y;
    if (y >= pc.band_rows) return;
    int x0 = origin.x;
#ifdef SHADE_PREPARE
    SHADE_PREPARE();
#endif
#if SHADE_RUN == 1
    ivec2 pb = ivec2(x0, y);
    if (pb.x >= frame.size.x) return;
    uint tri, fan;
    bool background;
    vec4 c = background_value();
    bool shown = visible_triangle(pb, tri, fan, background);
    if (shown) c = pixel_value(shade_pixel(load_triangle(tri, fan), ivec2(pb.x, pb.y + pc.band_y0)));
    if (shown || background) store_color(pb, c);
#elif SHADE_RUN < 8
    // short runs (triangles of 32 to 1024 px): a group's lanes often change
    // triangle within a run, and nested loops would then run more inner
    // iterations than the run has pixels; one loop, its end tested last
    uint loaded = 0xFFFFFFFFu;  // no key: the first visible pixel loads
    TriangleData d;
    int i = 0;
#if PAIR_STORES
    vec4 held;  // the value of the run's last even pixel, stored with the odd one after it
#endif
    do {
        ivec2 pb = ivec2(x0 + i, y);
        if (pb.x >= frame.size.x) break;
        ++i;
        uint tri, fan;
        bool background;
        vec4 c = background_value();
        bool shown = visible_triangle(pb, tri, fan, background);
        if (shown) {
            uint key = (tri << 2) | fan;
            if (key != loaded) {
                d = load_triangle(tri, fan);
                loaded = key;
            }
            c = pixel_value(shade_pixel(d, ivec2(pb.x, pb.y + pc.band_y0)));
        }
#if PAIR_STORES
        // every pixel is this chunk's (one chunk): an even pixel's value is held and stored with the
        // odd one's after it (runs start at an even column of an even width: no pair straddles a row)
        if ((i & 1) == 0) store_pair(ivec2(pb.x - 1, y), held, c); else held = c;
#else
        if (shown || background) store_color(pb, c);
#endif
    } while (i < SHADE_RUN);
#else
    // one pixel a store: pairs held across this loop's reloads cost more than the trips they save
    // (the full-screen pair's flat shade pass 60 -> 71 ms at 4096², docs/benchmarks.md "Two pixels a store")
    int i = 0;
    do {
        // the triangle of the run's next pixel (none: the background, another
        // chunk's triangle or past the row; triangle 0 is loaded and not used)
        ivec2 pb = ivec2(x0 + i, y);
        uint tri, fan;
        bool drawn = drawn_triangle(ivec2(min(pb.x, frame.size.x - 1), y), tri, fan) && pb.x < frame.size.x;
        uint key = drawn ? (tri << 2) | fan : 0xFFFFFFFFu;
        TriangleData d = load_triangle(tri, fan);
        do {
            pb = ivec2(x0 + i, y);
            if (pb.x >= frame.size.x) { i = SHADE_RUN; break; }
            uint t, f;
            bool background;
            bool shown = visible_triangle(pb, t, f, background);
            if (shown && ((t << 2) | f) != key) break;  // another triangle: the outer loop loads it
            ++i;
            vec4 c = background_value();
            if (shown) c = pixel_value(shade_pixel(d, ivec2(pb.x, pb.y + pc.band_y0)));
            if (shown || background) store_color(pb, c);
        } while (i < SHADE_RUN);
    } while (i < SHADE_RUN);
#endif
}
#endif

#endif
