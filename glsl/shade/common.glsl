// Declares what every shade pass reads (frame, visibility, per-triangle
// weights and flags, the output image) and provides the per-pixel start:
//   bool visible_triangle(ivec2 pixel_band, out uint tri, out uint fan, out bool background)
//        false: the background (background: true where this chunk writes it, the first chunk
//        does) or another chunk's triangle
//   bool drawn_triangle(ivec2 pixel_band, out uint tri, out uint fan)
//        the same, with tri = fan = 0 where false (a safe index to load)
//   WeightRows weight_rows(uint tri, uint fan)                a triangle's weights, read once
//   ireal3 weights_at(WeightRows w, ivec2 pixel)              b0 + b1 + b2 = 1 (ireal: real.glsl)
//   vec4 pixel_value(real3 color), vec4 background_value()   what a pixel is set to
//   void store_color(ivec2 pixel_band, vec4 value)             one store a pixel
//   void store_pair(ivec2 pixel_band, vec4 a, vec4 b)           (PAIR_STORES) two pixels, x even, in one store
// Requires real.glsl, layouts.glsl, raster.glsl.
#ifndef SHADE_COMMON_GLSL
#define SHADE_COMMON_GLSL

// SHADE_RUN pixels a lane (consecutive in a row, run.glsl), lanes of a
// workgroup SHADE_GROUP_X x SHADE_GROUP_Y
layout(local_size_x = SHADE_GROUP_X, local_size_y = SHADE_GROUP_Y) in;

layout(std140, binding = 0) uniform FrameBlock { FrameData frame; };

#include "texel.glsl"
#include "words.glsl"

TEXEL_F4(9, TriShade, tri_shade);
TEXEL_U1(10, TriFlags, tri_flags);
#if SCREEN_INTERPOLATION
layout(std430, binding = 11) readonly buffer FanShade { sreal4 fan_shade[]; };
#endif
#if TEXEL_READS
// the visibility keys as (low, high) words: one gather a lane, not a loop of 64-bit loads
layout(binding = 13) uniform utextureBuffer vis;
uint64_t vis_key(uint i) { return packUint2x32(texelFetch(vis, int(i)).xy); }
#else
layout(std430, binding = 13) readonly buffer Visibility { uint64_t vis[]; };
uint64_t vis_key(uint i) { return vis[i]; }
#endif
#if COLOR_IMAGE
layout(binding = 16, rgba32f) uniform writeonly image2D color_out;
#elif COLOR_RGBA8
// 8-bit output: one packed RGBA8 word a pixel, quantized here exactly as the
// host quantizes a float32 colour (polyshade.frame.quantize).
layout(std430, binding = 16) writeonly buffer ColorOut { uint color_out[]; };
#if QUANTIZE_TABLE
// q8(k) is the smallest float32 value the host turns into k or more (k =
// 1..255). The code comes from a float32 estimate, within one of the exact
// code (the float32 sRGB curve is off by a few ulps), settled by the two
// thresholds around it: two table reads a channel, both made (lavapipe runs
// both sides of a branch under a lane mask; indices clamped to the table),
// then a select (1.02-1.07x faster than the branches it replaced, timed off
// against on in one run). QUANTIZE_TEXEL_READS 1 (the host's choice, with
// TEXEL_READS): the table is a uniform texel buffer,
// a gather a read where a storage-buffer read is a loop of scalar loads over
// the lanes; the same floats.
#if QUANTIZE_TEXEL_READS
layout(binding = 18) uniform textureBuffer quantize_texels;
float q8(uint k) { return texelFetch(quantize_texels, int(k)).x; }
#else
layout(std430, binding = 18) readonly buffer Quantize { float quantize_rows[]; };
float q8(uint k) { return quantize_rows[k]; }
#endif

uint quantize8(float c) {
#if SRGB_OUTPUT
    float e = c <= 0.0031308 ? 12.92 * c : 1.055 * pow(c, 1.0 / 2.4) - 0.055;
#else
    float e = c;
#endif
    uint k = uint(clamp(floor(255.0 * e + 0.5), 0.0, 255.0));
    float lo = q8(max(k, 1u)), hi = q8(min(k + 1u, 255u));
    return (k > 0u && c < lo) ? k - 1u : ((k < 255u && c >= hi) ? k + 1u : k);
}
#else
// linear output: floor(255 c + 0.5) in float64, the host's very operations
uint quantize8(float c) {
    return uint(floor(255.0lf * double(c) + 0.5lf));
}
#endif
#else
// lavapipe stores to a storage image at ~20 ns a pixel, to a buffer at
// ~2.5 ns: by default the colours go straight into the mapped readback buffer,
// RGBA32F as two 64-bit words (include/words.glsl: two stores a lane, not four)
layout(std430, binding = 16) writeonly buffer ColorOut { u64vec2 color_out[]; };
#endif
// PAIR_STORES 1 (the host's choice on Mesa 22's lavapipe, for one chunk of faces, an even width and
// an even run): a lane stores two neighbouring pixels of its run (the first at an even column, so
// at an even index) at once, through a view of the same buffer in pairs: in runs of 2 and 4 pixels
// and in the background pass (glsl/shade/run.glsl). A store there is a loop
// over the SIMD group's lanes, and one trip of it writing both pixels costs less than two trips
// (docs/benchmarks.md "Stores: their shapes": two colours a store 1.25x faster a colour). Every
// pixel of a one-chunk scene is written (its triangle's colour or the background), so a pair
// never covers a pixel another chunk owns. The same bytes either way.
#ifndef PAIR_STORES
#define PAIR_STORES 0
#endif
#if PAIR_STORES && COLOR_RGBA8
layout(std430, binding = 16) writeonly buffer ColorPairs { uint64_t color_pairs[]; };
#elif PAIR_STORES && !COLOR_IMAGE
layout(std430, binding = 16) writeonly buffer ColorPairs { u64vec4 color_pairs[]; };
#endif

DECLARE_PUSH_CONSTANTS;

// Writes nothing: the caller stores the pixel's value once, the triangle's colour or the
// background (run.glsl). lavapipe runs both sides of a branch under a lane mask, so a
// background store of its own, under `if`, cost a second masked store at every pixel.
bool visible_triangle(ivec2 pb, out uint tri, out uint fan, out bool background) {
    uint64_t k = vis_key(uint(pb.y) * uint(frame.size.x) + uint(pb.x));
    bool empty = k == VIS_EMPTY;
    background = empty && chunk_writes_background(frame);
    uint key = uint(k & 0xFFFFFFFFul);
    tri = (key >> 2) - chunk_first_face(frame);  // wraps past the face count for an earlier chunk's face
    fan = key & 3u;
    return !empty && tri < uint(frame.size.z);
}

// The triangle pixel pb shows, as visible_triangle, but giving triangle 0 (a
// safe index to load) where it shows none of this chunk's.
bool drawn_triangle(ivec2 pb, out uint tri, out uint fan) {
    uint64_t k = vis_key(uint(pb.y) * uint(frame.size.x) + uint(pb.x));
    uint key = uint(k & 0xFFFFFFFFul);
    uint t = (key >> 2) - chunk_first_face(frame);
    bool drawn = k != VIS_EMPTY && t < uint(frame.size.z);
    tri = drawn ? t : 0u;
    fan = drawn ? key & 3u : 0u;
    return drawn;
}

// The three rows of a triangle's (or fan piece's) interpolation weights,
// read once for every pixel of the triangle a lane shades in a row.
struct WeightRows { sreal4 r0, r1, r2; };

WeightRows weight_rows(uint tri, uint fan) {
    WeightRows w;
#if SCREEN_INTERPOLATION
    if (fan != 0u) {
        uint slot = 3u * ((FETCH(tri_flags, tri).x >> 2) - 1u + fan - 1u);
        w.r0 = fan_shade[slot]; w.r1 = fan_shade[slot + 1u]; w.r2 = fan_shade[slot + 2u];
        return w;
    }
#endif
    w.r0 = sreal4(FETCH(tri_shade, 3u * tri)); w.r1 = sreal4(FETCH(tri_shade, 3u * tri + 1u));
    w.r2 = sreal4(FETCH(tri_shade, 3u * tri + 2u));
    return w;
}

ireal3 weights_at(WeightRows w, ivec2 pixel) {
    // offsets from the stored origin are small integers + 0.5: exact in float32
    vec2 d = vec2(pixel) + 0.5 - vec2(float(w.r0.w), float(w.r1.w));
    ireal3 q = ireal3(ireal(d.x), ireal(d.y), ireal(1));
    ireal3 e = ireal3(dot(ireal3(w.r0.xyz), q), dot(ireal3(w.r1.xyz), q), dot(ireal3(w.r2.xyz), q));
#if FAST_DIVIDE
    return e * (ireal(1) / (e.x + e.y + e.z));  // arithmetic = "fast": one reciprocal
#else
    return e / (e.x + e.y + e.z);
#endif
}

#if COLOR_RGBA8
uint rgba8_word(vec4 c) { return quantize8(c.x) | (quantize8(c.y) << 8) | (quantize8(c.z) << 16) | 0xFF000000u; }
#endif

void store_color(ivec2 pb, vec4 c) {
#if COLOR_IMAGE
    imageStore(color_out, pb, c);
#elif COLOR_RGBA8
    color_out[uint(pb.y) * uint(frame.size.x) + uint(pb.x)] = rgba8_word(c);
#else
    color_out[uint(pb.y) * uint(frame.size.x) + uint(pb.x)] = vec4_words(c);
#endif
}

#if PAIR_STORES
void store_pair(ivec2 pb, vec4 a, vec4 b) {
    uint pair = (uint(pb.y) * uint(frame.size.x) + uint(pb.x)) >> 1;
#if COLOR_RGBA8
    color_pairs[pair] = packUint2x32(uvec2(rgba8_word(a), rgba8_word(b)));
#else
    color_pairs[pair] = u64vec4(vec4_words(a), vec4_words(b));
#endif
}
#endif

vec4 pixel_value(real3 color) { return vec4(vec3(clamp(color, R(0), R(1))), 1.0); }

vec4 background_value() { return vec4(vec3(frame.background.xyz), 1.0); }

#endif
