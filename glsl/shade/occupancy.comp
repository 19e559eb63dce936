#version 460
// The shade pass's tiles that show a triangle, listed, so that the shade
// pass runs over those alone and a plain pass writes the background of the
// rest (glsl/shade/run.glsl, SHADE_TILES). A tile is one shade workgroup's
// pixels: SHADE_GROUP_X x SHADE_RUN columns by SHADE_GROUP_Y rows of the band.
// lavapipe runs every branch of a SIMD group under a lane mask and never
// jumps over one, so a shade lane whose pixels are all background still
// runs the lighting model (masked) at each of them: the shade pass took as
// long with a mesh over 0.4% of the image as over 27%. A workgroup that is
// never dispatched costs nothing.
//   default: one workgroup a tile, each lane reading the keys of its run of
//            pixels; the tile's flag is set if one shows a triangle
//   LIST 1:  one lane a tile puts it at the front of the list if its flag is
//            set, at the back if not
//   SETUP 1: one lane turns the two counts into the indirect dispatches
// The host records this only for one chunk of faces (every pixel is then
// this chunk's triangle or the background, which it writes).
#extension GL_GOOGLE_include_directive : require
#extension GL_EXT_samplerless_texture_functions : require
#extension GL_EXT_shader_explicit_arithmetic_types_int64 : require
#extension GL_KHR_shader_subgroup_vote : require
#extension GL_KHR_shader_subgroup_basic : require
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
// one workgroup a tile, its lanes laid out as the shade pass's (SHADE_RUN pixels a lane: the
// workgroup shape, bindings and key reads of glsl/shade/common.glsl); each SIMD group (a subgroup)
// that sees a triangle sets the tile's flag, one atomic from one lane: no barrier, which on
// lavapipe switches between the workgroup's SIMD groups
#include "real.glsl"
#include "common.glsl"

void main() {
    int y = int(gl_GlobalInvocationID.y), x0 = int(gl_GlobalInvocationID.x) * SHADE_RUN;
    bool shown = false;
    if (y < pc.band_rows) {
        int x1 = min(x0 + SHADE_RUN, frame.size.x);
        for (int x = x0; x < x1; ++x) {
            uint tri, fan;
            shown = drawn_triangle(ivec2(x, y), tri, fan) || shown;
        }
    }
    if (subgroupAny(shown) && subgroupElect()) {
        uvec2 n = shade_tile_counts(frame.size.x, pc.band_rows);
        atomicOr(shade_tiles.list[n.x * n.y + gl_WorkGroupID.y * n.x + gl_WorkGroupID.x], 1u);
    }
}
#endif
