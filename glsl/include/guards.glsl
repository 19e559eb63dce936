// Provides: every numerical guard of the shaders, named in one place.
// Each guard is a flag GUARD_<NAME> (1 on, 0 off) and, where it has one,
// its threshold. Compiling with -DPOLYSHADE_DISABLE_GUARD_<NAME>=1 turns a
// guard off (tests/test_guards.py does, through POLYSHADE_EXTRA_DEFINES, to
// show that the case it protects then goes wrong). Thresholds in `real`
// need real.glsl first; the geometry ones are float64.
//
//   guard                       protects
//   SCALED_NORMALIZE            tiny (1e-20) and huge (1e20+) vectors: |v|^2 under/overflows
//   ZERO_VECTOR                 normalize(0): a zero face normal or view vector gives 0, not NaN
//   FACE_EDGE_SCALE             cross products of tiny or huge edges under/overflow
//   SHORT_NORMAL                interpolated normals that cancel fall back to the face normal
//   LIGHT_ON_SURFACE            point light at distance 0: L = N, not 0/0
//   SHININESS_ZERO              max(0, x)^0 = 1, also for x <= 0 (pow(0, 0) is undefined)
//   SPECULAR_BASE_NONPOSITIVE   pow(x, n) of x <= 0 is undefined (NaN) in GLSL
//   SPECULAR_BASE_CAP           R.V rounded above 1 with huge n overflows to Inf
//   INTENSITY_SATURATE          I / (c + l d + q d^2) overflows (c = 0 at d = 0, fp16 d^2)
//   ATTENUATION_HORNER          q d^2 overflows although q d^2 is small (fp16: d > 256);
//                               l = q = 0 with d = Inf would give 0 * Inf
//   FP16_SATURATE               fp16 data beyond 65504 (coordinates, intensity 1e6,
//                               shininess 1e6) would become Inf
//   HALF_DIFFERENCE             differences of huge coordinates (3e38 - (-3e38)) overflow:
//                               they are taken of halves, exactly, and never overflow
//   CENTROID_DIVIDE_FIRST       (p0 + p1 + p2) / 3 overflows for huge coordinates
//   GUARD_BAND                  triangles millions of pixels across overflow the
//                               int32 / int64 fixed-point raster (rasterization.md 5)
//   DEPTH_CLAMP                 depth interpolated a little outside [0, 1] at snapped
//                               edges: a negative float's bits sort after every positive
#ifndef GUARDS_GLSL
#define GUARDS_GLSL

#ifdef POLYSHADE_DISABLE_GUARD_SCALED_NORMALIZE
#define GUARD_SCALED_NORMALIZE 0
#else
#define GUARD_SCALED_NORMALIZE 1
#endif
// SCALED_NORMALIZE's fast path: dot(v, v) inside (SQ_MIN, SQ_MAX) can be
// neither Inf nor subnormal, so the plain formula is exact enough there and
// the scaled one is paid only outside
#if PRECISION == 64
#define SQ_MIN R(1e-280)
#define SQ_MAX R(1e280)
#elif PRECISION == 16
#define SQ_MIN R(1e-4)
#define SQ_MAX R(6e4)
#else
#define SQ_MIN R(1e-30)
#define SQ_MAX R(1e30)
#endif

#ifdef POLYSHADE_DISABLE_GUARD_ZERO_VECTOR
#define GUARD_ZERO_VECTOR 0
#else
#define GUARD_ZERO_VECTOR 1
#endif

#ifdef POLYSHADE_DISABLE_GUARD_FACE_EDGE_SCALE
#define GUARD_FACE_EDGE_SCALE 0
#else
#define GUARD_FACE_EDGE_SCALE 1
#endif

// docs/scene-format.md: an interpolated normal shorter than this falls back to the face normal.
#define SHORT_NORMAL R(1e-6)
#ifdef POLYSHADE_DISABLE_GUARD_SHORT_NORMAL
#define GUARD_SHORT_NORMAL 0
#else
#define GUARD_SHORT_NORMAL 1
#endif

// A point light closer than this to the shaded point lights it along N (the
// limit of L as the light approaches the surface from outside). Zero in fp16
// (1e-30 underflows there): only an exact hit takes the fallback.
#define LIGHT_ON_SURFACE_DISTANCE R(1e-30)
#ifdef POLYSHADE_DISABLE_GUARD_LIGHT_ON_SURFACE
#define GUARD_LIGHT_ON_SURFACE 0
#else
#define GUARD_LIGHT_ON_SURFACE 1
#endif

#ifdef POLYSHADE_DISABLE_GUARD_SHININESS_ZERO
#define GUARD_SHININESS_ZERO 0
#else
#define GUARD_SHININESS_ZERO 1
#endif

#ifdef POLYSHADE_DISABLE_GUARD_SPECULAR_BASE_NONPOSITIVE
#define GUARD_SPECULAR_BASE_NONPOSITIVE 0
#else
#define GUARD_SPECULAR_BASE_NONPOSITIVE 1
#endif

#ifdef POLYSHADE_DISABLE_GUARD_SPECULAR_BASE_CAP
#define GUARD_SPECULAR_BASE_CAP 0
#else
#define GUARD_SPECULAR_BASE_CAP 1
#endif

#ifdef POLYSHADE_DISABLE_GUARD_INTENSITY_SATURATE
#define GUARD_INTENSITY_SATURATE 0
#else
#define GUARD_INTENSITY_SATURATE 1
#endif

#ifdef POLYSHADE_DISABLE_GUARD_ATTENUATION_HORNER
#define GUARD_ATTENUATION_HORNER 0
#else
#define GUARD_ATTENUATION_HORNER 1
#endif

#ifdef POLYSHADE_DISABLE_GUARD_FP16_SATURATE
#define GUARD_FP16_SATURATE 0
#else
#define GUARD_FP16_SATURATE 1
#endif

#ifdef POLYSHADE_DISABLE_GUARD_HALF_DIFFERENCE
#define GUARD_HALF_DIFFERENCE 0
#else
#define GUARD_HALF_DIFFERENCE 1
#endif

#ifdef POLYSHADE_DISABLE_GUARD_CENTROID_DIVIDE_FIRST
#define CENTROID(p0, p1, p2) (((p0) + (p1) + (p2)) / R(3))
#else
#define CENTROID(p0, p1, p2) ((p0) / R(3) + (p1) / R(3) + (p2) / R(3))
#endif

// Half-width of the guard band in pixels: keeps 1/256-pixel coordinates
// within int32 and edge-function products within int64 (rasterization.md 5).
#ifdef POLYSHADE_DISABLE_GUARD_GUARD_BAND
#define GUARD_BAND_PX 1.0e300lf
#else
#define GUARD_BAND_PX 2097152.0lf
#endif

#ifdef POLYSHADE_DISABLE_GUARD_DEPTH_CLAMP
#define GUARD_DEPTH_CLAMP 0
#else
#define GUARD_DEPTH_CLAMP 1
#endif

// The largest finite `real`: what an overflowing intensity or coordinate
// saturates to, so that a zero factor later gives 0 and not 0 * Inf = NaN.
#if PRECISION == 64
#define REAL_MAX 1.7976931348623157e308lf
#elif PRECISION == 16
#define REAL_MAX float16_t(65504.0)
#else
#define REAL_MAX 3.40282347e38
#endif

// The smallest normal `real`: the floor of an attenuation divisor (lavapipe
// flushes subnormals, so nothing smaller is safe to divide by).
#if PRECISION == 64
#define REAL_TINY 2.2250738585072014e-308lf
#elif PRECISION == 16
#define REAL_TINY float16_t(6.103515625e-05)
#else
#define REAL_TINY 1.17549435e-38
#endif

// Storage (float32 for fp16 and fp32, float64 for fp64) -> real. In fp16 a
// value beyond 65504 saturates instead of becoming Inf.
#if PRECISION == 16 && GUARD_FP16_SATURATE
#define TO_REAL(v) real(clamp(float(v), -65504.0, 65504.0))
#define TO_REAL3(v) real3(clamp(vec3(v), vec3(-65504.0), vec3(65504.0)))
#else
#define TO_REAL(v) real(v)
#define TO_REAL3(v) real3(v)
#endif

// (a - b) / 2 without overflow: halving is exact (powers of two), so the
// direction of the difference is exact too; its length is 2 |HALF_SUB3|.
#if GUARD_HALF_DIFFERENCE
#define HALF_SUB3(a, b) (R(0.5) * (a) - R(0.5) * (b))
#else
#define HALF_SUB3(a, b) (R(0.5) * ((a) - (b)))
#endif

#endif
