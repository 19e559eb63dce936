// TEXEL_F4 / TEXEL_U4 / TEXEL_U1 and FETCH: how the shade passes and the
// payload pass declare and read what a lane gathers. Requires real.glsl.
#ifndef SHADE_TEXEL_GLSL
#define SHADE_TEXEL_GLSL

// TEXEL_READS 1 (the host's choice, polyshade/render/compute.py TEXEL_READ):
// what a lane gathers per triangle or vertex is read through uniform texel
// buffers, since on lavapipe a texelFetch whose index differs between lanes
// is one vector gather where a storage-buffer read is a loop of scalar
// loads. TEXEL_F4 / TEXEL_U4 / TEXEL_U1 declare such a binding, FETCH(name,
// i) reads element i (a vec4, uvec4, or a uint as .x), the same in both forms.
#ifndef TEXEL_READS
#define TEXEL_READS 0
#endif
#if TEXEL_READS
#define TEXEL_F4(b, Block, name) layout(binding = b) uniform textureBuffer name
#define TEXEL_U4(b, Block, name) layout(binding = b) uniform utextureBuffer name
#define TEXEL_U1(b, Block, name) layout(binding = b) uniform utextureBuffer name
#define FETCH(name, i) texelFetch(name, int(i))
#else
#define TEXEL_F4(b, Block, name) layout(std430, binding = b) readonly buffer Block { sreal4 name[]; }
#define TEXEL_U4(b, Block, name) layout(std430, binding = b) readonly buffer Block { uvec4 name[]; }
#define TEXEL_U1(b, Block, name) layout(std430, binding = b) readonly buffer Block { uint name[]; }
#define FETCH(name, i) name[i]
#endif

#endif
