#version 460
// Scanline path, the classic incremental form: one lane per (fan triangle,
// block of scanlines) pair. Along the two edges that cross a scanline the
// attributes are
//     I4 = (y4 - y2)/(y1 - y2) I1 + (y1 - y4)/(y1 - y2) I2
// and along the scanline
//     Ip = (x5 - xp)/(x5 - x4) I4 + (xp - x4)/(x5 - x4) I5,
// both evaluated directly where a walk starts (the block's first row, the
// row where the short edge changes, the span's first pixel) and then
// carried by I' = I + dI from row to row and from pixel to pixel. Attributes:
// flat none (the facet colour), LIGHT_AT_VERTEX the vertex colours, otherwise
// (Phong) positions and normals; with PERSPECTIVE they are A/w and the
// scaled 1/w, divided per pixel. Each pixel is written only where the
// visibility buffer holds this triangle and fan piece.
#extension GL_GOOGLE_include_directive : require
#extension GL_EXT_shader_explicit_arithmetic_types_int64 : require
#include "real.glsl"
#include "layouts.glsl"
#include "geometry.glsl"
#include "raster.glsl"
#include "scanline.glsl"
// NORMALS: Phong with light to shade (positions and normals interpolated);
// CONSTANT: one colour per triangle (flat; Phong lit by ambient light only)
#if LIGHT_AT_FACET + LIGHT_AT_VERTEX + LIGHT_AT_PIXEL != 1
#error "exactly one of LIGHT_AT_FACET, LIGHT_AT_VERTEX, LIGHT_AT_PIXEL must be 1"
#endif
#define NORMALS (LIGHT_AT_PIXEL && LIT != 0)
#define CONSTANT (LIGHT_AT_FACET != 0 || (LIGHT_AT_PIXEL && LIT == 0))
#if LIGHT_AT_PIXEL
#include "lighting.glsl"
#include "vectors.glsl"
#endif

layout(local_size_x = SPAN_GROUP) in;

layout(std140, binding = 0) uniform FrameBlock { FrameData frame; };
#if LIGHT_AT_PIXEL
#include "lights.glsl"
#endif
layout(std430, binding = 1) readonly buffer Faces { uvec4 faces[]; };
layout(std430, binding = 3) readonly buffer Clip { dvec4 clip[]; };
layout(std430, binding = 10) readonly buffer TriFlags { uint tri_flags[]; };
layout(std430, binding = 13) readonly buffer Visibility { uint64_t vis[]; };
layout(binding = 16, rgba32f) uniform writeonly image2D color_out;
layout(std430, binding = 20) readonly buffer Jobs { SpanJob jobs[]; };
layout(std430, binding = 21) readonly buffer ScanCountersBlock { ScanCounters scan; };
#if LIGHT_AT_FACET
layout(std430, binding = 12) readonly buffer FacetColors { sreal4 facet_colors[]; };
#elif LIGHT_AT_VERTEX
layout(std430, binding = 6) readonly buffer Colors { sreal4 colors[]; };
#elif NORMALS
layout(std430, binding = 4) readonly buffer ShadePositions { sreal4 shade_positions[]; };
layout(std430, binding = 5) readonly buffer Normals { sreal4 normals[]; };
#endif

layout(push_constant) uniform Push { ScanPush pc; };

// The interpolated quantities at one point: LIGHT_AT_VERTEX a = (rgb, q); NORMALS
// a = (P, q), n = (N, 0); q = w_min / w with PERSPECTIVE, else 1 (with
// PERSPECTIVE, a.xyz and n.xyz hold A * q). CONSTANT interpolates nothing.
struct Attr {
    real4 a;
#if NORMALS
    real4 n;
#endif
};

Attr attr_mix(real u, Attr A1, real v, Attr A2) {
    Attr r;
    r.a = u * A1.a + v * A2.a;
#if NORMALS
    r.n = u * A1.n + v * A2.n;
#endif
    return r;
}

Attr attr_step(Attr A, Attr d) {
    Attr r;
    r.a = A.a + d.a;
#if NORMALS
    r.n = A.n + d.n;
#endif
    return r;
}

// (A2 - A1) * s: a difference quotient
Attr attr_slope(Attr A1, Attr A2, real s) {
    Attr r;
    r.a = (A2.a - A1.a) * s;
#if NORMALS
    r.n = (A2.n - A1.n) * s;
#endif
    return r;
}

// An edge walked down the scanlines: x in pixels (float64, geometry), the
// attributes in the shading precision.
struct Edge {
    double x, dx;
    double margin;  // SNAP_MARGIN (1 + |dx/dy|): snapping moves a steep-in-x edge sideways
    Attr A, dA;
};

// The edge from (x1, y1, I1) to (x2, y2, I2), y1 != y2, at the row centre y4.
Edge edge_at(dvec2 p1, Attr A1, dvec2 p2, Attr A2, double y4) {
    Edge e;
    double inv = 1.0lf / (p1.y - p2.y);
    double u = (y4 - p2.y) * inv, v = (p1.y - y4) * inv;
    e.x = u * p1.x + v * p2.x;
    e.dx = (p1.x - p2.x) * inv;
    e.margin = SNAP_MARGIN * (1.0lf + abs(e.dx));
    e.A = attr_mix(real(u), A1, real(v), A2);
    e.dA = attr_slope(A2, A1, real(inv));
    return e;
}

void edge_step(inout Edge e) {
    e.x += e.dx;
    e.A = attr_step(e.A, e.dA);
}

// The lit colour of one pixel from its interpolated attributes.
real3 pixel_color(Attr A, uint tri, uvec4 f, bool back, real3 p0, real3 p1, real3 p2) {
#if LIGHT_AT_FACET
    return real3(facet_colors[tri].xyz);
#elif LIGHT_AT_VERTEX
#if PERSPECTIVE
    return A.a.xyz / A.a.w;
#else
    return A.a.xyz;
#endif
#elif !NORMALS
    return ambient_term(f.w & 0x7FFFFFFFu, TO_REAL3(frame.ambient.xyz));
#else
#if PERSPECTIVE
    real3 P = A.a.xyz / A.a.w, N = A.n.xyz / A.a.w;
#else
    real3 P = A.a.xyz, N = A.n.xyz;
#endif
    real len = length(N);
    N = (GUARD_SHORT_NORMAL != 0 && len < SHORT_NORMAL) ? face_normal(p0, p1, p2) : N / len;
    if (back) N = -N;
    real3 V = frame.view_vector.w != 0.0lf ? real3(frame.view_vector.xyz) : safe_normalize(-P);
    return shade_point(P, N, V, f.w & 0x7FFFFFFFu, TO_REAL3(frame.ambient.xyz), LIGHT_COUNTS(frame.lights));
#endif
}

void main() {
    uint pair = (gl_WorkGroupID.x + gl_WorkGroupID.y * gl_NumWorkGroups.x) * uint(SPAN_GROUP) + gl_LocalInvocationIndex;
    uint64_t packed = scan.jobs_pairs;
    if (pair >= uint(packed & 0xFFFFFFFFFFul)) return;
    // the job whose first pair is the last one <= pair (firsts increase with the index)
    uint lo = 0u, hi = min(uint(packed >> JOB_PAIR_BITS), pc.job_capacity);
    for (int i = 0; i < 40; ++i) {
        if (hi - lo <= 1u) break;
        uint mid = (lo + hi) >> 1;
        if (jobs[mid].first_pair <= pair) lo = mid; else hi = mid;
    }
    SpanJob job = jobs[lo];
    // lanes in the alignment gap before a job or its padding after: nothing to do
    if (pair < job.first_pair || pair - job.first_pair >= job.blocks * job.segs) return;
    uint index = pair - job.first_pair;
    uint blk = index / job.segs, seg = index - blk * job.segs;
    uint tri = job.key >> 2, lines = job.shape & 0xFFFFu, block = job.shape >> 16;
    int row0 = job.line0 + int(blk * block);
    int row1 = min(row0 + int(block), job.line0 + int(lines)) - 1;
    int col0 = job.x0 + int(seg * job.seg_len), col1 = col0 + int(job.seg_len) - 1;

    // --- the fan triangle in screen space, its vertex attributes
    uvec4 f = faces[tri];
    dvec4 P[3];
    dvec3 B[3];
    dvec2 size = dvec2(frame.size.xy);
    if (fan_triangle(clip[f.x], clip[f.y], clip[f.z], job.key & 3u, P, B) == 0) return;
    bool back = ((tri_flags[tri] >> 1) & 1u) != 0u;
    real3 p0 = R3(0), p1 = R3(0), p2 = R3(0);
    Attr V[3];
#if CONSTANT
    for (int j = 0; j < 3; ++j) V[j].a = real4(0);
#else
#if LIGHT_AT_VERTEX
    uint side = back ? 1u : 0u;
    real4 a0 = real4(colors[TWO_SIDED != 0 ? 2u * f.x + side : f.x]);
    real4 a1 = real4(colors[TWO_SIDED != 0 ? 2u * f.y + side : f.y]);
    real4 a2 = real4(colors[TWO_SIDED != 0 ? 2u * f.z + side : f.z]);
#else
    p0 = TO_REAL3(shade_positions[f.x].xyz); p1 = TO_REAL3(shade_positions[f.y].xyz); p2 = TO_REAL3(shade_positions[f.z].xyz);
    real4 a0 = real4(p0, 0), a1 = real4(p1, 0), a2 = real4(p2, 0);
    real4 n0 = real4(real3(normals[f.x].xyz), 0), n1 = real4(real3(normals[f.y].xyz), 0), n2 = real4(real3(normals[f.z].xyz), 0);
#endif
    double w_min = min(P[0].w, min(P[1].w, P[2].w));
    for (int j = 0; j < 3; ++j) {
        // clip-made vertices: attributes linear in clip space (rasterization.md §3)
        real3 b = real3(B[j]);
#if PERSPECTIVE
        real q = real(w_min / P[j].w);
#else
        real q = R(1);
#endif
        V[j].a = real4(((b.x * a0 + b.y * a1 + b.z * a2) * q).xyz, q);
#if NORMALS
        V[j].n = (b.x * n0 + b.y * n1 + b.z * n2) * q;
#endif
    }
#endif
    dvec2 s[3];
    for (int j = 0; j < 3; ++j) s[j] = to_screen(P[j], size).xy;

    // --- sort top (smallest y), middle, bottom
    int it = 0, im = 1, ib = 2, u;
    if (s[im].y < s[it].y) { u = it; it = im; im = u; }
    if (s[ib].y < s[im].y) { u = im; im = ib; ib = u; }
    if (s[im].y < s[it].y) { u = it; it = im; im = u; }
    dvec2 st = s[it], sm = s[im], sb = s[ib];
    Attr At = V[it], Am = V[im], Ab = V[ib];
    // the span ends, widened for snapping, stay within the triangle's box and the image
    double x_lo = max(min(st.x, min(sm.x, sb.x)) - 1.0lf, -1.0lf);
    double x_hi = min(max(st.x, max(sm.x, sb.x)) + 1.0lf, double(frame.size.x) + 1.0lf);
    if (!(sb.y > st.y)) return;  // no height: covers nothing

    // the plane's x-gradient, for rows whose span is shorter than a pixel
    // (near a vertex (I5 - I4)/(x5 - x4) is 0/0 or nearly so)
    double area = (sm.x - st.x) * (sb.y - st.y) - (sb.x - st.x) * (sm.y - st.y);
    if (area == 0.0lf) return;  // no area (unsnapped): nothing to interpolate
    Attr grad;
    {
        double gx_m = (sb.y - st.y) / area, gx_b = -(sm.y - st.y) / area;
        grad = attr_mix(real(gx_m), attr_slope(At, Am, R(1)), real(gx_b), attr_slope(At, Ab, R(1)));
    }

    // --- walk the rows of the block
    Edge el = edge_at(st, At, sb, Ab, double(row0) + 0.5lf);  // the long edge, top to bottom
    Edge es;
    int short_edge = -1;  // 0: top-middle, 1: middle-bottom
    int width = frame.size.x;
    for (int row = row0; row <= row1; ++row) {
        double yc = double(row) + 0.5lf;
        // the classic choice inside [y_top, y_bottom]; outside (rows kept by
        // snapping only) the short edge with the larger height extrapolates
        int want;
        if (yc < st.y || yc > sb.y) want = (sm.y - st.y) >= (sb.y - sm.y) ? 0 : 1;
        else want = (yc < sm.y || !(sb.y > sm.y)) ? 0 : 1;
        if (want != short_edge) {
            es = want == 0 ? edge_at(st, At, sm, Am, yc) : edge_at(sm, Am, sb, Ab, yc);
            short_edge = want;
        }
        bool long_left = el.x <= es.x;
        double x4 = long_left ? el.x : es.x, x5 = long_left ? es.x : el.x;
        double lo = max(x4 - (long_left ? el.margin : es.margin), x_lo);
        double hi = min(x5 + (long_left ? es.margin : el.margin), x_hi);
        Attr A4 = long_left ? el.A : es.A, A5 = long_left ? es.A : el.A;
        int i0 = max(int(ceil(lo - 0.5lf)), max(col0, 0));
        int i1 = min(int(floor(hi - 0.5lf)), min(col1, width - 1));
        if (i0 <= i1) {
            double xp = double(i0) + 0.5lf;
            Attr A, dA;
            if (x5 - x4 >= 1.0lf) {
                double inv = 1.0lf / (x5 - x4);
                A = attr_mix(real((x5 - xp) * inv), A4, real((xp - x4) * inv), A5);
                dA = attr_slope(A4, A5, real(inv));
            } else {
                A = attr_mix(R(1), A4, real(xp - x4), grad);
                dA = grad;
            }
            uint base = uint(row - pc.band_y0) * uint(width);
            for (int x = i0; x <= i1; ++x) {
                uint64_t k = vis[base + uint(x)];
                if (k != VIS_EMPTY && uint(k & 0xFFFFFFFFul) == job.key) {
                    real3 c = pixel_color(A, tri, f, back, p0, p1, p2);
                    imageStore(color_out, ivec2(x, row - pc.band_y0), vec4(vec3(clamp(c, R(0), R(1))), 1.0));
                }
                A = attr_step(A, dA);
            }
        }
        edge_step(el);
        edge_step(es);
    }
}
