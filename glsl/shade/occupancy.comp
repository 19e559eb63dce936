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
//            pixels; the tile goes to the front of the list if one shows a
//            triangle, to the back if none does
//   SETUP 1: one lane turns the two counts into the indirect dispatches
// The host records this only for one chunk of faces (every pixel is then
// this chunk's triangle or the background, which it writes).
#extension GL_GOOGLE_include_directive : require
#extension GL_EXT_samplerless_texture_functions : require
#extension GL_EXT_shader_explicit_arithmetic_types_int64 : require
#extension GL_KHR_shader_subgroup_vote : require
#include "layouts.glsl"
#include "raster.glsl"
#include "tiles.glsl"

#ifndef SETUP
#define SETUP 0
#endif

#if SETUP
layout(local_size_x = 1) in;

const uint ROW = 65535u;  // maxComputeWorkGroupCount per dimension

uvec4 grid(uint groups) {
    return uvec4(min(groups, ROW), (groups + ROW - 1u) / ROW, 1u, 0u);
}

void main() {
    shade_tiles.shade_dispatch = grid(shade_tiles.shown);
    shade_tiles.background_dispatch = grid(shade_tiles.empty);
}
#else
// one workgroup a tile, its lanes laid out as the shade pass's (SHADE_RUN pixels a lane)
layout(local_size_x = SHADE_GROUP_X, local_size_y = SHADE_GROUP_Y) in;
layout(std140, binding = 0) uniform FrameBlock { FrameData frame; };
#ifndef TEXEL_READS
#define TEXEL_READS 0
#endif
#if TEXEL_READS
layout(binding = 13) uniform utextureBuffer vis;
uint64_t vis_key(uint i) { return packUint2x32(texelFetch(vis, int(i)).xy); }
#else
layout(std430, binding = 13) readonly buffer Visibility { uint64_t vis[]; };
uint64_t vis_key(uint i) { return vis[i]; }
#endif
DECLARE_PUSH_CONSTANTS;

shared uint tile_shown;

void main() {
    if (gl_LocalInvocationIndex == 0u) tile_shown = 0u;
    barrier();
    int y = int(gl_GlobalInvocationID.y), x0 = int(gl_GlobalInvocationID.x) * SHADE_RUN;
    bool shown = false;
    if (y < pc.band_rows) {
        int x1 = min(x0 + SHADE_RUN, frame.size.x);
        for (int x = x0; x < x1; ++x) {
            // a key that names a triangle of this chunk, as visible_triangle reads it (glsl/shade/common.glsl)
            uint64_t k = vis_key(uint(y) * uint(frame.size.x) + uint(x));
            uint tri = (uint(k & 0xFFFFFFFFul) >> 2) - chunk_first_face(frame);
            shown = shown || (k != VIS_EMPTY && tri < uint(frame.size.z));
        }
    }
    // every lane of a SIMD group that saw one stores the same 1
    if (subgroupAny(shown)) tile_shown = 1u;
    barrier();
    if (gl_LocalInvocationIndex == 0u) {
        uvec2 n = shade_tile_counts(frame.size.x, pc.band_rows);
        uint t = gl_WorkGroupID.y * n.x + gl_WorkGroupID.x;
        if (tile_shown != 0u) shade_tiles.list[atomicAdd(shade_tiles.shown, 1u)] = t;
        else shade_tiles.list[n.x * n.y - 1u - atomicAdd(shade_tiles.empty, 1u)] = t;
    }
}
#endif
