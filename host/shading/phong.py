"""The Phong lighting model's float64 twin (glsl/lighting/phong.glsl):

    C = ka Ia Cd + sum_i I_i (kd max(0, N.L_i) Cd + ks max(0, R_i.V)^n Cs [N.L_i > 0]),
    R_i = 2 (N.L_i) N - L_i,   max(0, x)^0 = 1

Arrays: N, L, V (K, 3) unit world vectors (a zero N means "no normal": N.L
= 0, no light); I (K, 3) or (3,) the light's intensity at the point; ``m``
the material per point: color, specular_color (K, 3), ka, kd, ks,
shininess (K,). Returns (K, 3) float64, unclamped.
"""

from __future__ import annotations

import numpy as np


def ambient(Ia, m):
    return m["ka"][:, None] * np.asarray(Ia, np.float64) * m["color"]


def light(N, L, V, I, m):
    ndl = np.einsum("kc,kc->k", N, L)
    R = 2.0 * ndl[:, None] * N - L
    # R.V <= 1 for unit vectors; the cap keeps rounding from overflowing a large power
    rv = np.clip(np.einsum("kc,kc->k", R, V), 0.0, 1.0)
    spec = np.where(ndl > 0, np.power(rv, m["shininess"]), 0.0)[:, None]
    return I * (m["kd"][:, None] * np.maximum(ndl, 0.0)[:, None] * m["color"]
                + m["ks"][:, None] * spec * m["specular_color"])
