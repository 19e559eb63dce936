// Provides: rows of four floats stored as 64-bit words, in the buffers a pass only writes.
//   u64vec2 vec4_words(vec4 v)    (x, y) and (z, w) as two 64-bit words: v's 16 bytes
//   SREAL4_WORDS                  the element type to declare a write-only sreal4 buffer with
//   SREAL4_TO_WORDS(v)            what to store there for the sreal4 v: its bytes
// On lavapipe a store is a loop over the SIMD group's lanes that writes each
// lane's components one by one, so a vec4 costs four scalar stores a lane and
// the same bytes as two 64-bit words cost two. Words are little-endian, as
// the device reads them back as floats (and packUint2x32 puts its first
// argument in the low word). A dvec4 (fp64 shading data) is four 64-bit
// components already and is stored as it is.
// Requires real.glsl and GL_EXT_shader_explicit_arithmetic_types_int64.
#ifndef WORDS_GLSL
#define WORDS_GLSL

u64vec2 vec4_words(vec4 v) {
    uvec4 u = floatBitsToUint(v);
    return u64vec2(packUint2x32(u.xy), packUint2x32(u.zw));
}

#if PRECISION == 64
#define SREAL4_WORDS dvec4
#define SREAL4_TO_WORDS(v) (v)
#else
#define SREAL4_WORDS u64vec2
#define SREAL4_TO_WORDS(v) vec4_words(v)
#endif

#endif
