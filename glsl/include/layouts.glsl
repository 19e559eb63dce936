// Provides: the GPU structs shared by host and shaders; host/layouts.py
// mirrors every one of them byte for byte (tests/test_layouts.py checks).
//   struct FrameData, struct Piece, struct Counters, PIECE_TILE, DECLARE_PUSH_CONSTANTS
//   uint chunk_first_face(FrameData f), bool chunk_writes_background(FrameData f)
//   DISPATCH_ROW, uvec4 dispatch_grid(uint groups)
#ifndef LAYOUTS_GLSL
#define LAYOUTS_GLSL

// Constants of one frame (std140 uniform).
struct FrameData {
    dmat4 clip_from_eye;  // eye-relative world position -> clip (projection * view rotation)
    dvec4 view_vector;    // orthographic V (unit, world); w = 1 for orthographic
    dvec4 ambient;        // I_ambient (rgb)
    dvec4 background;     // linear rgb
    ivec4 size;           // width, height, face count, vertex count
    ivec4 lights;         // directional count, point count (read by the general variant),
                          // first face of this chunk (its visibility keys start there),
                          // 1 if this chunk's shade pass writes the background
};

// A scene too large for one set of buffers is drawn in chunks of faces, all
// into one visibility buffer; keys hold scene-wide face numbers.
uint chunk_first_face(FrameData f) { return uint(f.lights.z); }
bool chunk_writes_background(FrameData f) { return f.lights.w != 0; }

// An indirect dispatch of `groups` workgroups, in rows of at most DISPATCH_ROW
// (maxComputeWorkGroupCount per dimension); a workgroup's index in it is
// gl_WorkGroupID.x + gl_WorkGroupID.y * DISPATCH_ROW.
const uint DISPATCH_ROW = 65535u;
uvec4 dispatch_grid(uint groups) {
    return uvec4(min(groups, DISPATCH_ROW), (groups + DISPATCH_ROW - 1u) / DISPATCH_ROW, 1u, 0u);
}

// A triangle (or piece of one) too large to rasterize in the facet pass,
// waiting for one raster_large lane per PIECE_TILE x PIECE_TILE block.
struct Piece {
    dvec4 z;     // depth of the three vertices (w unused)
    ivec4 a;     // snapped x0, y0, x1, y1 (1/256 px)
    ivec4 b;     // snapped x2, y2, first tile column, first tile row
    uvec4 info;  // visibility key, tiles per row, first pair index, tile rows
};

// Append counters; dispatch is read by vkCmdDispatchIndirect.
struct Counters {
    uint64_t pieces_pairs;  // (pieces << 40) | tile pairs, bumped by one atomicAdd
    uint fan_count;         // fan-table entries used
    uint overflow;          // 1: a list ran out of room, the host grows it and renders again
    uvec4 dispatch;         // x, y, z workgroups (of 64 lanes, one per pair) for the large-triangle pass
    uint clip_count;        // triangles the facet pass left to the clip pass
    uint draw_count;        // triangles the facet pass left to its draw variant (they draw)
    uint pad1, pad2;
    uvec4 clip_dispatch;    // x, y, z workgroups for the clip pass
    uvec4 draw_dispatch;    // x, y, z workgroups for the draw variant of the facet pass
    uvec4 count_dispatch;   // the exclusive-blocks count pass (raster_large.comp): as dispatch, or none
    uvec4 payload_dispatch; // x, y, z workgroups for the payload pass (draw list, then clip list)
};

const int PIECE_TILE = 8;

// Push constants of the facet, clip, raster_large and shade passes (per band).
#define DECLARE_PUSH_CONSTANTS layout(push_constant) uniform Push { \
    int band_y0;          /* first image row of the band */ \
    int band_rows;        /* rows in the band */ \
    uint piece_capacity;  /* room in the piece list */ \
    uint fan_capacity;    /* room in the fan table */ \
    uint clip_capacity;   /* room in the clip list */ \
} pc

#endif
