#version 460
// Roofline, arithmetic: the device's fp32 fused multiply-add rate. Each lane
// runs CHAINS independent vec4 chains x = fma(x, a, b) for ITERATIONS steps
// (every step of a chain waits on the last, so independent chains keep the
// SIMD units busy), starting from values read from a buffer and writing the
// sum at the end, so that nothing can be folded away. One fma = 2 flops:
// a dispatch of L lanes does 2 * 4 * CHAINS * ITERATIONS * L flops.
// The loop runs ITERATIONS (< 65,535) times: lavapipe's loop limit.
layout(local_size_x = 64) in;
layout(std430, binding = 0) readonly buffer Seed { vec4 seed[]; };
layout(std430, binding = 1) writeonly buffer Sink { vec4 sink[]; };
#ifndef CHAINS
#define CHAINS 8
#endif
#ifndef ITERATIONS
#define ITERATIONS 1024
#endif

void main() {
    uint i = gl_GlobalInvocationID.x;
    vec4 a = seed[0], b = seed[1];
    vec4 x[CHAINS];
    for (int c = 0; c < CHAINS; ++c) x[c] = seed[2 + c] + vec4(float(i) * 1e-9);
    for (int k = 0; k < ITERATIONS; ++k) {
        for (int c = 0; c < CHAINS; ++c) x[c] = fma(x[c], a, b);
    }
    vec4 s = vec4(0.0);
    for (int c = 0; c < CHAINS; ++c) s += x[c];
    sink[i] = s;
}
