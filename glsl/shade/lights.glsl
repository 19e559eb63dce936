// Declares the scene's materials (binding 7) and, with LIT, lights
// (binding 8), and provides the scene's lighting model summed over them:
//   Material material(uint object)
//   real3 ambient_term(uint object, real3 ambient)
//   real3 shade_point(real3 P, real3 N, real3 V, uint object, real3 ambient, ivec2 counts)   (LIT)
//   void load_lights()                           (LIT) the lights' rows, read once into registers
//   real3 shade_point_with(real3 P, real3 N, real3 V, Material m, real3 ambient_part, ivec2 counts)
//        shade_point with the material and its ambient term read, after load_lights (LIT)
//   real3 view_vector(real3 minus_P, dvec4 view)
//   LIGHT_COUNTS(frame_lights)   the (directional, point) counts to pass as `counts`
// P is the eye-relative world position (world position minus the eye),
// N the unit world normal (a zero N gets the ambient term only), V the unit
// vector towards the eye. This file, unlike include/, owns bindings: it is
// the one place where the lighting stages (vertex pass for Gouraud, facet
// pass for flat, phong.comp) meet the scene's data. Values read from the
// buffers go through TO_REAL / TO_REAL3 (guards.glsl: fp16 saturates).
// Requires real.glsl and lighting.glsl.
#ifndef LIGHTS_GLSL
#define LIGHTS_GLSL

#include "guards.glsl"
#include "vectors.glsl"

#if SPECIALIZED
// light counts fixed when the pipeline is made: loops of known length
layout(constant_id = 0) const int N_DIR = 0;
layout(constant_id = 1) const int N_POINT = 0;
#define LIGHT_COUNTS(frame_lights) ivec2(N_DIR, N_POINT)
#else
// the general variant reads them per frame: (directional, point) of the frame's lights
#define LIGHT_COUNTS(frame_lights) ivec2((frame_lights).xy)
#endif

// UNIFORM_ROWS 1 (the host's choice where both fit the device's uniform-buffer
// range, polyshade.render.uniform_rows, for both backends): the materials' and
// lights' rows are uniform buffers. Every lane reads them, mostly at the same
// address; on lavapipe a storage-buffer read is a loop of scalar loads, a
// uniform-buffer read one load (or one gather), measured 13x cheaper in a
// lane's loop (glsl/bench/uload.comp, timed by bench/uniform_reads.py). The
// arrays are declared at the largest size the range allows and bound at the
// rows' own size (std140 gives an array of vec4 or dvec4 the std430 stride:
// the same bytes either way).
#ifndef UNIFORM_ROWS
#define UNIFORM_ROWS 0
#endif
#if UNIFORM_ROWS
#define ROW_BLOCK(b, Block, name) layout(std140, binding = b) uniform Block { sreal4 name[UNIFORM_ROWS_MAX]; }
#else
#define ROW_BLOCK(b, Block, name) layout(std430, binding = b) readonly buffer Block { sreal4 name[]; }
#endif
// per object: (Cd, ka), (Cs, kd), (ks, shininess, two_sided, 0)
ROW_BLOCK(7, Materials, materials);
#if LIT
// per light: directional (to_light, 0), (I, 0), unused; point (P_eye_rel, 0), (I, 0), (c, l, q, 0)
ROW_BLOCK(8, Lights, lights);
#endif

// V, the unit vector towards the eye from eye-relative position P; `view`
// is the frame's view_vector (xyz: the orthographic V, w: 1 if orthographic).
// ORTHOGRAPHIC 1 / 0 fixes the camera type in the variant; -1 (the general
// variant) decides per frame.
#ifndef ORTHOGRAPHIC
#define ORTHOGRAPHIC -1
#endif
real3 view_vector(real3 minus_P, dvec4 view) {
#if ORTHOGRAPHIC == 1
    return TO_REAL3(view.xyz);
#elif ORTHOGRAPHIC == 0
    return safe_normalize(minus_P);
#else
    return view.w != 0.0lf ? TO_REAL3(view.xyz) : safe_normalize(minus_P);
#endif
}

// UNIFORM_MATERIAL: every object has the same material (the plan knows),
// so every lane reads row 0, one load for all instead of a gather per lane
#ifndef UNIFORM_MATERIAL
#define UNIFORM_MATERIAL 0
#endif
#if UNIFORM_MATERIAL
#define MATERIAL_ROW(object) 0u
#else
#define MATERIAL_ROW(object) (3u * (object))
#endif

Material material(uint object) {
    sreal4 m0 = materials[MATERIAL_ROW(object)], m1 = materials[MATERIAL_ROW(object) + 1u];
    sreal4 m2 = materials[MATERIAL_ROW(object) + 2u];
    return Material(TO_REAL3(m0.xyz), TO_REAL(m0.w), TO_REAL3(m1.xyz), TO_REAL(m1.w), TO_REAL(m2.x), TO_REAL(m2.y));
}

real3 ambient_term(uint object, real3 ambient) {
    return model_ambient(ambient, material(object));
}

#if LIT
// SUBGROUP_EARLY_OUT (set by a pass that may use subgroup votes): a light
// whose N.L <= 0 at every active lane of the SIMD group is skipped for the
// whole group, attenuation and model included. Exact, and only where the
// model declares MODEL_DARK_WHEN_NL_NONPOSITIVE (its model_light returns
// zero for N.L <= 0, as Phong's and Blinn-Phong's do): the skipped term is
// that zero, and c + 0 == c.
#if SUBGROUP_EARLY_OUT && defined(MODEL_DARK_WHEN_NL_NONPOSITIVE)
bool any_lane_lit(real3 N, real3 L) { return subgroupAny(!(dot(N, L) <= R(0))); }
#else
bool any_lane_lit(real3 N, real3 L) { return true; }
#endif

// The lights' rows: with the counts fixed (SPECIALIZED), a pass that shades
// many pixels a lane defines LIGHTS_IN_REGISTERS and reads them once a lane
// (load_lights) for all its pixels (shade_point_with), where a read per pixel
// and light is a loop of scalar loads on lavapipe; otherwise they are read
// where they are used.
#if SPECIALIZED && defined(LIGHTS_IN_REGISTERS)
sreal4 light_rows[3 * (N_DIR + N_POINT) + 1];  // private to the invocation: registers
void load_lights() {
    for (int r = 0; r < 3 * (N_DIR + N_POINT); ++r) light_rows[r] = lights[r];
}
#define LIGHT_ROW(r) light_rows[r]
#else
void load_lights() {}
#define LIGHT_ROW(r) lights[r]
#endif

// shade_point for a material and its ambient term already read, and the
// lights' rows loaded (load_lights)
real3 shade_point_with(real3 P, real3 N, real3 V, Material m, real3 ambient_part, ivec2 counts) {
    real3 c = ambient_part;
    for (int i = 0; i < counts.x; ++i) {
        real3 L = real3(LIGHT_ROW(3 * i).xyz);
        if (!any_lane_lit(N, L)) continue;
        c += model_light(N, L, V, TO_REAL3(LIGHT_ROW(3 * i + 1).xyz), m);
    }
    for (int i = 0; i < counts.y; ++i) {
        int j = 3 * (counts.x + i);
        real3 half_to_light = HALF_SUB3(TO_REAL3(LIGHT_ROW(j).xyz), P);
        real half_d;
        real3 to_light = safe_length_normalize(half_to_light, half_d);  // safe_normalize, safe_length
        real d = R(2) * half_d;  // Inf beyond REAL_MAX: attenuated() copes
#if GUARD_LIGHT_ON_SURFACE
        real3 L = d > LIGHT_ON_SURFACE_DISTANCE ? to_light : N;
#else
        real3 L = half_to_light / (R(0.5) * d);
#endif
        if (!any_lane_lit(N, L)) continue;
        real3 I = attenuated(TO_REAL3(LIGHT_ROW(j + 1).xyz), TO_REAL3(LIGHT_ROW(j + 2).xyz), d);
        c += model_light(N, L, V, I, m);
    }
    return c;
}

real3 shade_point(real3 P, real3 N, real3 V, uint object, real3 ambient, ivec2 counts) {
    Material m = material(object);
    load_lights();
    return shade_point_with(P, N, V, m, model_ambient(ambient, m), counts);
}
#endif  // LIT

#endif
