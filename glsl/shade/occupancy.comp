#version 460
// The shade pass's tiles that show a triangle, listed, so that the shade
// pass runs over those alone and a plain pass writes the background of the
// rest (glsl/shade/run.glsl, SHADE_TILES). A tile is one shade workgroup's
// pixels: SHADE_GROUP_X x SHADE_RUN columns by SHADE_GROUP_Y rows of the band.
// lavapipe runs every branch of a SIMD group under a lane mask and never
// jumps over one, so a shade lane whose pixels are all background still
// runs the mode's shading (masked) at each of them: the Phong pass took as
// long with a mesh over 0.4% of the image as over 27%. A workgroup that is
// never dispatched costs nothing. The rasterizers flag the tiles where they
// may draw (mark_shade_tiles, glsl/shade/shade_tiles.glsl: a small
// triangle's box, a large piece's block), so no pass reads the keys to find
// them.
//   LIST 1:  one lane a tile puts it at the front of the list if its flag is
//            set, at the back if not
//   SETUP 1: one lane turns the two counts into the indirect dispatches
// The host records this only for one chunk of faces (every pixel is then
// this chunk's triangle or the background, which it writes).
#extension GL_GOOGLE_include_directive : require
#extension GL_EXT_shader_explicit_arithmetic_types_int64 : require
#include "layouts.glsl"
#include "raster.glsl"
#include "shade_tiles.glsl"

#ifndef SETUP
#define SETUP 0
#endif
#ifndef LIST
#define LIST 0
#endif

#if SETUP
layout(local_size_x = 1) in;

void main() {
    shade_tiles.shade_dispatch = dispatch_grid(shade_tiles.shown);
    shade_tiles.background_dispatch = dispatch_grid(shade_tiles.empty);
}
#elif LIST
// one lane a tile: to the front of the list where its flag is set, to the back where not
layout(local_size_x = 64) in;
layout(std140, binding = 0) uniform FrameBlock { FrameData frame; };
DECLARE_PUSH_CONSTANTS;

void main() {
    uvec2 n = shade_tile_counts(frame.size.x, pc.band_rows);
    uint t = gl_GlobalInvocationID.x, count = n.x * n.y;
    if (t >= count) return;
    if (shade_tiles.list[count + t] != 0u) shade_tiles.list[atomicAdd(shade_tiles.shown, 1u)] = t;
    else shade_tiles.list[count - 1u - atomicAdd(shade_tiles.empty, 1u)] = t;
}
#else
#error "glsl/shade/occupancy.comp is built as its SETUP or its LIST variant"
#endif
