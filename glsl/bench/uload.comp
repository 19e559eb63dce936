#version 460
// reads inside a lane's loop: storage buffer vs uniform buffer, at a uniform
// address (DIVERGENT 0) or one that differs between lanes (DIVERGENT 1)
layout(local_size_x = 64) in;
#if FROM_UBO
layout(std140, binding = 0) uniform Src { vec4 src[64]; };
#else
layout(std430, binding = 0) readonly buffer Src { vec4 src[]; };
#endif
layout(std430, binding = 1) buffer Dst { vec4 dst[]; };
void main() {
    vec4 s = vec4(0.0);
    uint o = DIVERGENT != 0 ? (gl_LocalInvocationID.x & 7u) : 0u;
    for (int r = 0; r < REPS; ++r)
        for (int k = 0; k < 48; ++k) s = s * src[k + o] + src[k + 1 + o];
    dst[gl_GlobalInvocationID.x] = s;
}
