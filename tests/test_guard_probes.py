"""Guards whose failure no whole scene shows on lavapipe, shown on the function.

tests/test_guards.py renders a scene with each guard of glsl/include/guards.glsl
compiled out. For three guards lavapipe hides the failure in a scene (its
clamp() turns a NaN into 0, or the case does not arise at 1/256-pixel
snapping), so here the guarded function itself runs in a probe shader
(tests/shaders/guard_probe.comp) on the very inputs it protects against, and
its raw result is read back: wrong without the guard, right with it.
"""

from __future__ import annotations

import numpy as np

from probe import run_probe as probe_shader


def run_probe(renderer, probe, inputs, disable=None, precision=32):
    n = np.asarray(inputs, np.float32).reshape(-1, 4).shape[0]
    defines = {"PROBE": probe, "PRECISION": precision}
    if disable:
        defines[f"POLYSHADE_DISABLE_GUARD_{disable}"] = 1
    return probe_shader(renderer, "guard_probe.comp", inputs, n, defines)


def test_intensity_saturate(renderer):
    # a point light with c = 0, l = 1 at distance 0: I / (0 + 1 * 0) = 1 / 0
    x = [[0.0, 1.0, 0.0, 0.0]]
    bad = run_probe(renderer, 1, x, disable="INTENSITY_SATURATE")[0, :3]
    good = run_probe(renderer, 1, x)[0, :3]
    assert np.isinf(bad).all()
    # the attenuation is floored at the smallest normal float32 (1.18e-38):
    # I / 1.18e-38 = 8.5e37, finite, and clamped to 1 later
    assert np.isfinite(good).all() and np.allclose(good, 1.0 / np.finfo(np.float32).tiny, rtol=1e-6)


def test_specular_base_cap(renderer):
    # R.V rounded to 1.0001 (unit vectors computed in float32 can land above 1),
    # n = 1e6: 1.0001^1e6 = e^100 = 2.7e43 overflows float32
    x = [[1.0001, 1e6, 0.0, 0.0], [1.0, 1e6, 0.0, 0.0]]
    bad = run_probe(renderer, 2, x, disable="SPECULAR_BASE_CAP")[:, 0]
    good = run_probe(renderer, 2, x)[:, 0]
    assert np.isinf(bad[0])
    assert good[0] == 1.0 and good[1] == 1.0  # max(0, x)^n of a cosine is at most 1


def test_depth_clamp(renderer):
    # depth interpolated a hair below 0 or above 1 at a snapped vertex
    x = [[-1e-9, 0.0, 0.0, 0.0], [1.0 + 2.0**-22, 0.0, 0.0, 0.0], [0.25, 0.0, 0.0, 0.0]]
    bad = run_probe(renderer, 3, x, disable="DEPTH_CLAMP")
    good = run_probe(renderer, 3, x)
    # without the clamp the negative depth's sign bit is set: as key bits it
    # sorts after every positive depth, so the nearest surface would lose
    assert bad[0, 0] < 0 and bad[0, 1].view(np.uint32) == 1
    assert bad[1, 0] > 1.0
    assert good[0, 0] == 0.0 and good[0, 1].view(np.uint32) == 0
    assert good[1, 0] == 1.0 and good[2, 0] == np.float32(0.25)
