#version 460
// Roofline, memory: storage-buffer streaming. Each lane moves consecutive
// vec4s (16 bytes), the lanes of a workgroup side by side:
//   COPY 1: dst[j] = src[j]         (bytes moved: 2 x 16 per element)
//   COPY 0: read src[j] and sum     (bytes moved: 16 per element; one vec4 a lane written)
//   COPY 2: dst[j] = a constant     (bytes moved: 16 per element, written only)
// PER_LANE elements a lane, strided by the dispatch's width so that
// neighbouring lanes touch neighbouring addresses.
layout(local_size_x = 64) in;
layout(std430, binding = 0) readonly buffer Src { vec4 src[]; };
layout(std430, binding = 1) buffer Dst { vec4 dst[]; };
#ifndef PER_LANE
#define PER_LANE 16
#endif
#ifndef COPY
#define COPY 1
#endif

void main() {
    uint lanes = gl_NumWorkGroups.x * gl_WorkGroupSize.x;
    uint i = gl_GlobalInvocationID.x;
    vec4 s = vec4(0.0);
    for (uint k = 0u; k < uint(PER_LANE); ++k) {
        uint j = i + k * lanes;
#if COPY == 2
        dst[j] = vec4(float(k));
#elif COPY
        dst[j] = src[j];
#else
        s += src[j];
#endif
    }
#if COPY == 0
    dst[i] = s;
#endif
}
