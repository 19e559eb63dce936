#version 460
// What a storage-buffer write costs a lane, by its shape: each lane writes
// RUN consecutive 64-bit keys (or 16-byte colours) of its own stretch of the
// buffer, as on lavapipe a shade or raster lane writes its run of pixels.
//   KIND 0: one key a store (uint64_t)       1: two keys a store (u64vec2)
//        2: four keys a store (u64vec4)       3: one key an atomicMin
//        4: one colour a store (u64vec2)      5: two colours a store (u64vec4)
// The values: key i holds i * 2654435761 (and the colour's second word + 1),
// which the host checks.
#extension GL_EXT_shader_explicit_arithmetic_types_int64 : require
#extension GL_EXT_shader_atomic_int64 : require
layout(local_size_x = 64) in;
layout(std430, binding = 0) buffer Words { uint64_t w1[]; };
layout(std430, binding = 0) buffer Words2 { u64vec2 w2[]; };
layout(std430, binding = 0) buffer Words4 { u64vec4 w4[]; };

uint64_t value(uint i) { return uint64_t(i) * 2654435761ul; }

void main() {
    uint base = gl_GlobalInvocationID.x * uint(RUN);
#if KIND == 0 || KIND == 3 || KIND == 4
    for (int j = 0; j < RUN; ++j) {
        uint i = base + uint(j);
#if KIND == 0
        w1[i] = value(i);
#elif KIND == 3
        atomicMin(w1[i], value(i));
#else
        w2[i] = u64vec2(value(i), value(i) + 1ul);
#endif
    }
#elif KIND == 1
    for (int j = 0; j < RUN; j += 2) {
        uint i = base + uint(j);
        w2[i >> 1] = u64vec2(value(i), value(i + 1u));
    }
#elif KIND == 2
    for (int j = 0; j < RUN; j += 4) {
        uint i = base + uint(j);
        w4[i >> 2] = u64vec4(value(i), value(i + 1u), value(i + 2u), value(i + 3u));
    }
#elif KIND == 5
    for (int j = 0; j < RUN; j += 2) {
        uint i = base + uint(j);
        w4[i >> 1] = u64vec4(value(i), value(i) + 1ul, value(i + 1u), value(i + 1u) + 1ul);
    }
#endif
}
