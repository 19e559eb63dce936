#version 460
// Scanline path: the background colour where the visibility buffer is
// empty. The spans write every covered pixel; with POISON (tests) covered
// pixels are first set to -1, so a pixel no span reached cannot pass for
// a colour.
#extension GL_GOOGLE_include_directive : require
#extension GL_EXT_shader_explicit_arithmetic_types_int64 : require
#include "layouts.glsl"
#include "raster.glsl"
#include "scanline.glsl"

layout(local_size_x = 8, local_size_y = 8) in;

layout(std140, binding = 0) uniform FrameBlock { FrameData frame; };
layout(std430, binding = 13) readonly buffer Visibility { uint64_t vis[]; };
layout(binding = 16, rgba32f) uniform writeonly image2D color_out;

layout(push_constant) uniform Push { ScanPush pc; };

void main() {
    ivec2 pb = ivec2(gl_GlobalInvocationID.xy);
    if (pb.x >= frame.size.x || pb.y >= pc.band_rows) return;
    bool empty = vis[uint(pb.y) * uint(frame.size.x) + uint(pb.x)] == VIS_EMPTY;
    if (empty) imageStore(color_out, pb, vec4(vec3(frame.background.xyz), 1.0));
#if POISON
    else imageStore(color_out, pb, vec4(-1.0));
#endif
}
