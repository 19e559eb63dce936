"""The Blinn-Phong lighting model's float64 twin (glsl/lighting/blinn-phong.glsl):

    C = ka Ia Cd + sum_i I_i (kd max(0, N.L_i) Cd + ks max(0, N.H_i)^n Cs [N.L_i > 0]),
    H_i = normalize(L_i + V)   (the specular term is 0 where L_i + V = 0),   max(0, x)^0 = 1

Arguments as in polyshade.shading.phong.
"""

from __future__ import annotations

import numpy as np

from polyshade.shading.phong import ambient  # noqa: F401  (the same ambient term)


def light(N, L, V, I, m):
    ndl = np.einsum("kc,kc->k", N, L)
    h = L + V
    hl = np.sqrt(np.einsum("kc,kc->k", h, h))
    has_h = hl > 0
    ndh = np.where(has_h, np.einsum("kc,kc->k", N, h) / np.where(has_h, hl, 1.0), 0.0)
    base = np.clip(ndh, 0.0, 1.0)
    spec = np.where((ndl > 0) & has_h, np.power(base, m["shininess"]), 0.0)[:, None]
    return I * (m["kd"][:, None] * np.maximum(ndl, 0.0)[:, None] * m["color"]
                + m["ks"][:, None] * spec * m["specular_color"])
