// Provides: near/far clipping in clip space (Sutherland-Hodgman), the
// screen mapping and the guard-band clip of docs/rasterization.md §3-5.
//   int clip_near_far(dvec4 c[3], out dvec4 poly[5], out dvec3 beta[5])
//   dvec3 to_screen(dvec4 clip, dvec2 size)      (pixels, pixels, depth)
//   bool beyond_guard(dvec3 s, dvec2 size)
//   int clip_guard(dvec3 tri[3], dvec2 size, out dvec3 poly[7])
// All float64: coverage must not depend on the shading precision.
#ifndef GEOMETRY_GLSL
#define GEOMETRY_GLSL

#include "guards.glsl"

// Half-width of the guard band in pixels (guards.glsl GUARD_BAND).
const double GUARD_PX = GUARD_BAND_PX;

double plane_distance(dvec4 c, int plane) {
    return plane == 0 ? c.z + c.w : c.w - c.z;
}

// One Sutherland-Hodgman step against near (plane 0) or far (plane 1).
int clip_plane(int n, inout dvec4 p[5], inout dvec3 b[5], int plane) {
    dvec4 op[5];
    dvec3 ob[5];
    int m = 0;
    for (int i = 0; i < 5; ++i) {
        if (i >= n) break;
        int j = (i + 1 == n) ? 0 : i + 1;
        double dc = plane_distance(p[i], plane);
        double dn = plane_distance(p[j], plane);
        if (dc >= 0.0lf) { op[m] = p[i]; ob[m] = b[i]; ++m; }
        if ((dc >= 0.0lf) != (dn >= 0.0lf)) {
            double t = dc / (dc - dn);
            op[m] = p[i] + t * (p[j] - p[i]);
            ob[m] = b[i] + t * (b[j] - b[i]);
            ++m;
        }
    }
    for (int i = 0; i < 5; ++i) { p[i] = op[i]; b[i] = ob[i]; }
    return m;
}

int clip_near_far(dvec4 c0, dvec4 c1, dvec4 c2, out dvec4 p[5], out dvec3 b[5]) {
    p[0] = c0; p[1] = c1; p[2] = c2; p[3] = dvec4(0); p[4] = dvec4(0);
    b[0] = dvec3(1, 0, 0); b[1] = dvec3(0, 1, 0); b[2] = dvec3(0, 0, 1); b[3] = dvec3(0); b[4] = dvec3(0);
    bool inside = true;
    for (int i = 0; i < 3; ++i)
        inside = inside && plane_distance(p[i], 0) >= 0.0lf && plane_distance(p[i], 1) >= 0.0lf;
    if (inside) return 3;
    int n = clip_plane(3, p, b, 0);
    if (n < 3) return 0;
    return clip_plane(n, p, b, 1);
}

dvec3 to_screen(dvec4 c, dvec2 size) {
    return dvec3((c.x / c.w * 0.5lf + 0.5lf) * size.x,
                 (0.5lf - c.y / c.w * 0.5lf) * size.y,
                 c.z / c.w * 0.5lf + 0.5lf);
}

bool beyond_guard(dvec3 s, dvec2 size) {
    dvec2 d = abs(s.xy - 0.5lf * size);
    return d.x > GUARD_PX || d.y > GUARD_PX;
}

// Signed distance inside the guard square for plane k: x min, x max, y min, y max.
double guard_distance(dvec3 s, dvec2 size, int k) {
    dvec2 c = 0.5lf * size;
    if (k == 0) return s.x - (c.x - GUARD_PX);
    if (k == 1) return (c.x + GUARD_PX) - s.x;
    if (k == 2) return s.y - (c.y - GUARD_PX);
    return (c.y + GUARD_PX) - s.y;
}

int clip_guard(dvec3 t0, dvec3 t1, dvec3 t2, dvec2 size, out dvec3 p[7]) {
    dvec3 q[7];
    p[0] = t0; p[1] = t1; p[2] = t2;
    for (int i = 3; i < 7; ++i) p[i] = dvec3(0);
    int n = 3;
    for (int k = 0; k < 4; ++k) {
        int m = 0;
        for (int i = 0; i < 7; ++i) {
            if (i >= n) break;
            int j = (i + 1 == n) ? 0 : i + 1;
            double dc = guard_distance(p[i], size, k);
            double dn = guard_distance(p[j], size, k);
            if (dc >= 0.0lf) { q[m] = p[i]; ++m; }
            if ((dc >= 0.0lf) != (dn >= 0.0lf)) {
                q[m] = p[i] + (dc / (dc - dn)) * (p[j] - p[i]);
                ++m;
            }
        }
        n = m;
        for (int i = 0; i < 7; ++i) p[i] = q[i];
        if (n < 3) return 0;
    }
    return n;
}

#endif
