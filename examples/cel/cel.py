"""Two-band cel shading: the float64 twin of cel.glsl.

    ambient   ka Ia Cd
    diffuse   I kd (0.3 s(N.L; 0, 0.05) + 0.7 s(N.L; 0.45, 0.55)) Cd
    highlight I ks s(N.L; 0, 0.05) s(R.V; 0.9, 0.95) Cs,   R = 2 (N.L) N - L

both 0 where N.L <= 0; s(x; lo, hi) is the smoothstep from 0 at lo to 1 at hi, so the
model is continuous everywhere, the terminator included.
"""

import numpy as np

NAME = "cel"
# each term: the material keys that must all be non-zero for it to exist, whether it needs
# a light (per_light) and whether it reads V (a perspective camera then varies it across a facet)
TERMS = {
    "ambient": {"gates": ["ka", "color"], "per_light": False},
    "diffuse": {"gates": ["kd", "color"]},
    "highlight": {"gates": ["ks", "specular_color"], "view": True},
}


def _smooth_band(x, lo, hi):
    t = np.clip((x - lo) / (hi - lo), 0.0, 1.0)
    return t * t * (3.0 - 2.0 * t)


def ambient(Ia, m):
    return m["ka"][:, None] * Ia * m["color"]


def light(N, L, V, I, m):
    ndl = np.einsum("kc,kc->k", N, L)
    R = 2.0 * ndl[:, None] * N - L
    lit = _smooth_band(ndl, 0.0, 0.05)
    band = 0.3 * lit + 0.7 * _smooth_band(ndl, 0.45, 0.55)
    highlight = lit * _smooth_band(np.einsum("kc,kc->k", R, V), 0.9, 0.95)
    c = (m["kd"] * band)[:, None] * m["color"] + (m["ks"] * highlight)[:, None] * m["specular_color"]
    return np.where((ndl > 0)[:, None], I * c, 0.0)
