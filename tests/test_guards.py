"""Every guard of glsl/include/guards.glsl earns its place: off, its case goes wrong.

Each guard has two tests, each with a fresh Renderer: the case rendered as
shipped (the result must be finite and match the float64 reference, or the
documented outcome; this half always runs and must pass, for every guard)
and the case compiled with ``-DPOLYSHADE_DISABLE_GUARD_<NAME>=1``
(``Renderer(shader_defines=...)``) (the result must then be NaN/Inf or
wrong; only this half is an expected failure for the guards in NOT_SHOWN). test_every_guard_has_a_test
keeps the list here and the guards in the GLSL from drifting apart.
"""

from __future__ import annotations

import dataclasses
import re

import numpy as np
import pytest

from polyshade.science import extremes as X
from polyshade.science import reference
from polyshade.render.renderer import Renderer
from polyshade.gpu.shaders import INCLUDE_DIR


def render(monkeypatch, prep, mode, precision, disable=None):
    defines = {f"POLYSHADE_DISABLE_GUARD_{disable}": 1} if disable else {}
    with Renderer(validation=True, shader_defines=defines) as r:
        return r.render(prep, mode=mode, precision=precision)


def check_on(monkeypatch, guard, prep, mode, precision, tol, broken, expect=None):
    """With the guard (as shipped): finite and within tol of the reference (and of
    ``expect``, a colour computed by hand, where given). Returns the reference used."""
    prep = dataclasses.replace(prep, mode=mode)
    ref = reference.render(prep)
    good = render(monkeypatch, prep, mode, precision)
    assert np.isfinite(good.color).all()
    if expect is not None:
        drawn = good.visibility >= 0
        assert drawn.any() and np.allclose(good.color[drawn], expect, atol=2e-3)
        ref = dataclasses.replace(ref, color=np.where(drawn[..., None], np.asarray(expect), ref.color))
    assert (good.visibility == ref.triangle).all()
    same = good.visibility == ref.triangle
    assert np.abs(good.color - ref.color)[same].max() <= tol
    return prep, ref


def check_off(monkeypatch, guard, prep, mode, precision, tol, broken, expect=None):
    """Without the guard (compiled out): whether broken(frame, ref) holds."""
    prep = dataclasses.replace(prep, mode=mode)
    ref = reference.render(prep)
    if expect is not None:
        drawn = ref.triangle >= 0
        ref = dataclasses.replace(ref, color=np.where(drawn[..., None], np.asarray(expect), ref.color))
    bad = render(monkeypatch, prep, mode, precision, disable=guard)
    return broken(bad, ref)


def nonfinite_or_wrong(tol):
    def broken(frame, ref):
        c = np.asarray(frame.color, np.float64)
        return (not np.isfinite(c).all()) or np.abs(np.nan_to_num(c, nan=9.0) - ref.color).max() > tol
    return broken


def coverage_wrong(frame, ref):
    return (frame.visibility != ref.triangle).any()


def _tilted_facet(shininess, ks=0.8, cs=(1.0, 0.5, 0.0)):
    # N tilted 60 degrees from V = L = +z: N.L = 0.5 > 0, R.V = 2 (0.5)(0.5) - 1 = -0.5
    a = np.radians(60)
    N = np.array([np.sin(a), 0.0, np.cos(a)])
    t = np.cross([0.0, 1.0, 0.0], N)
    v = [tuple(0.8 * (-t - [0, 1, 0])), tuple(0.8 * (t - [0, 1, 0])), tuple(0.8 * (t + [0, 1, 0])),
         tuple(0.8 * (-t + [0, 1, 0]))]
    return X.build(v, [(0, 1, 2), (0, 2, 3)], size=(16, 16), eye=(0, 0, 5), ortho_height=2.0, near=1, far=10,
                   normals=np.tile(N, (4, 1)), directional=(((0.0, 0.0, -1.0), (1.0, 1.0, 1.0)),),
                   materials=[{"shininess": shininess, "ks": ks, "specular_color": cs}])


def _at_vertex_nearest_eye(prep, attenuation, ks=0.5):
    # the point light exactly at the visible vertex nearest the eye: d = 0 there
    k = int(np.argmax(prep.positions[:, 2]))
    return dataclasses.replace(prep, point_position=prep.positions[k:k + 1].copy(),
                               point_attenuation=np.array([attenuation], np.float64), ks=np.full(1, ks))


def _tiny(scale=1e-25):
    # squares of 1e-25 (1e-50) are below float32's smallest subnormal (1.4e-45)
    return X.sphere_scene(16, scale, (3 * scale, scale, 0.0))


def _zero_normals():
    v = [(-1, -1, 0), (1, -1, 0), (0, 1, 0)]
    return X.build(v, [(0, 1, 2)], size=(16, 16), normals=np.zeros((3, 3)), ortho_height=2.4)


def _huge_with_far_light():
    X3 = 3e38
    v = [(-X3, -X3, 0.0), (X3, -X3, 0.0), (0.0, X3, 0.0)]
    d = X3 / 1000
    return X.build(v, [(0, 1, 2)], size=(16, 16), eye=(0.1 * d, 0.2 * d, d), target=(0.1 * d, 0.2 * d, 0.0),
                   near=d / 100, far=d * 10, points=(((X3, X3, d), (0.7, 0.7, 0.7), (1.0, 0.0, 0.0)),))


def _collapsed_triangle():
    # 2e-5 wide at 1000 from the eye: in float32 (ulp 6e-5 there), the type the
    # corners are stored in, they coincide (every eye-relative coordinate near
    # 600, so that all of them round together); in float64 they do not, so the
    # triangle is drawn
    c = np.array([600.0, 600.0, 600.0])
    v = [tuple(c + d) for d in ((-1e-5, 6e-6, 4e-6), (1e-5, -6e-6, 0.0), (0.0, 1e-5, -1e-5))]
    return X.build(v, [(0, 1, 2)], size=(16, 16), eye=(0, 0, 0), target=tuple(c), fov_y=2e-6,
                   near=900.0, far=1200.0, two_sided=True)


def _highlight_sphere_fp16():
    # light from the eye, shininess 1e6 (65504 in fp16), Cs.g = 0: where R.V
    # rounds above 1, pow(R.V, n) overflows and Inf * 0 = NaN
    v, f = X.icosphere(3, 1.0)
    return X.build(v, f, size=(48, 48), eye=(0, 0, 3), ortho_height=2.4, directional=(((0, 0, -1), (1, 1, 1)),),
                   materials=[{"shininess": 1e6, "ks": 1.0, "specular_color": (1.0, 0.0, 1.0)}])


def _near_edge_with_wall():
    # camera 0.01 above a floor, near = 1: the floor's near-clipped edge crosses
    # the image, depth ~0 there; a wall far behind covers everything else
    v = [(-50, -0.01, 60), (50, -0.01, 60), (50, -0.01, -60), (-50, -0.01, -60),
         (-500, -500, -90), (500, -500, -90), (500, 500, -90), (-500, 500, -90)]
    return X.build(v, [(4, 5, 6), (4, 6, 7), (0, 1, 2), (0, 2, 3)], size=(96, 96), eye=(0, 0, 0), target=(0, 0, -1),
                   near=1.0, far=100.0, face_object=[0, 0, 1, 1], materials=[{}, {"color": (0.2, 0.7, 0.3)}])


GUARD_TESTS = {
    "SCALED_NORMALIZE": lambda: (_tiny(), "phong", "fp32", 1e-4, nonfinite_or_wrong(0.01)),
    # float32 cannot tell the corners apart: no face normal, ambient only, 0.1 * Cd
    "ZERO_VECTOR": lambda: (_collapsed_triangle(), "flat", "fp32", 1.0, nonfinite_or_wrong(0.02),
                            (0.08, 0.03, 0.02)),
    "FACE_EDGE_SCALE": lambda: (_tiny(), "flat", "fp32", 1e-4, nonfinite_or_wrong(0.01)),
    "SHORT_NORMAL": lambda: (_zero_normals(), "phong", "fp32", 1e-4, nonfinite_or_wrong(0.01)),
    "LIGHT_ON_SURFACE": lambda: (_at_vertex_nearest_eye(X.sphere_scene(16), (1.0, 0.0, 0.0)), "gouraud", "fp32",
                                 1e-4, nonfinite_or_wrong(0.01)),
    "SHININESS_ZERO": lambda: (_tilted_facet(0.0), "flat", "fp32", 1e-4, nonfinite_or_wrong(0.5)),
    "SPECULAR_BASE_NONPOSITIVE": lambda: (_tilted_facet(1.5), "flat", "fp32", 1e-4, nonfinite_or_wrong(0.01)),
    # Cd.g = 0.3: a NaN in g (clamped to 0 by lavapipe) shows as an error of ~0.2
    "SPECULAR_BASE_CAP": lambda: (_highlight_sphere_fp16(), "phong", "fp16", 1.0, nonfinite_or_wrong(0.15)),
    # c = 0 at d = 0: I / 0; ks = 0 and Cd.g = 0 make it Inf * 0 in green
    "INTENSITY_SATURATE": lambda: (_at_vertex_nearest_eye(X.case("light_on_surface").make(16), (0.0, 0.0, 1.0), 0.0),
                                   "gouraud", "fp32", 1e-4, nonfinite_or_wrong(0.01)),
    # fp16: the light ~9e4 away, d = Inf; with l = q = 0, 0 * Inf must not appear
    "ATTENUATION_HORNER": lambda: (X.sphere_scene(16, points=(((7e4, 7e4, 0.0), (1, 1, 1), (1.0, 0.0, 0.0)),)),
                                   "gouraud", "fp16", 0.08, nonfinite_or_wrong(0.2)),
    # fp16: ambient 1e6 becomes Inf, and Inf * Cd.g (= 0) NaN, hiding the green highlight
    "FP16_SATURATE": lambda: (dataclasses.replace(X.sphere_scene(16, materials=[{"color": (1.0, 0.0, 0.3), "ks": 0.5,
                                                                             "shininess": 1.0}]),
                                                  ambient=np.full(3, 1e6)),
                              "phong", "fp16", 0.08, nonfinite_or_wrong(0.2)),
    "HALF_DIFFERENCE": lambda: (_huge_with_far_light(), "gouraud", "fp32", 1e-4, nonfinite_or_wrong(0.01)),
    "CENTROID_DIVIDE_FIRST": lambda: (X.case("huge_3e38").make(16), "flat", "fp32", 1e-4, nonfinite_or_wrong(0.01)),
    # vertices 1e7 away seen from 1: ~2e8 px across, 5e10 in 1/256 px (int32 overflows)
    "GUARD_BAND": lambda: (X.build([(-1e7, -1e7, -1.0), (1e7, -1e7, -1.0), (0.0, 1e7, -1.0)], [(0, 1, 2)],
                                   size=(16, 16), eye=(0.1, 0.05, 0.0), target=(0.1, 0.05, -1.0), near=0.1),
                           "flat", "fp32", 1e-4, coverage_wrong),
    "DEPTH_CLAMP": lambda: (_near_edge_with_wall(), "flat", "fp32", 1e-4, coverage_wrong),
}


# Guards whose unguarded failure these cases do not (yet) show on lavapipe; the
# tests run and must keep failing (strict), so a case that starts to show it is noticed.
NOT_SHOWN = {
    "DEPTH_CLAMP": "no scene found yet whose snapped depth leaves [0, 1]; the clamp stays as a safety net",
    "INTENSITY_SATURATE": "lavapipe's clamp() turns the Inf * 0 = NaN channel into 0, which is the true value here",
    "SPECULAR_BASE_CAP": "R.V did not round above 1 where pow(R.V, 65504) would overflow fp16 in this case",
}


def test_every_guard_has_a_test():
    text = (INCLUDE_DIR / "guards.glsl").read_text()
    names = set(re.findall(r"POLYSHADE_DISABLE_GUARD_(\w+)", text))
    assert names == set(GUARD_TESTS)


@pytest.mark.parametrize("guard", sorted(GUARD_TESTS))
def test_guard_on_renders_right(monkeypatch, guard):
    # every guard, shown or not: as shipped the case must render right
    check_on(monkeypatch, guard, *GUARD_TESTS[guard]())


# Only the one assertion that cannot hold yet is expected to fail: the render
# without the guard must still succeed, and a case in NOT_SHOWN that starts to
# show its failure fails here, so that it moves out of NOT_SHOWN.
@pytest.mark.parametrize("guard", sorted(GUARD_TESTS))
def test_guard_off_goes_wrong(monkeypatch, guard):
    shown = check_off(monkeypatch, guard, *GUARD_TESTS[guard]())
    if guard in NOT_SHOWN:
        assert not shown, f"{guard} off now shows its failure: take it out of NOT_SHOWN"
        pytest.xfail(NOT_SHOWN[guard])
    assert shown, f"{guard} off: the case still renders right"

# the guards that decide coverage and depth, with the tile-binned rasterizer
@pytest.mark.parametrize("guard", ("GUARD_BAND", "DEPTH_CLAMP"))
def test_visibility_guard_tiled(monkeypatch, guard):
    prep, *case = GUARD_TESTS[guard]()
    prep = dataclasses.replace(prep, rasterizer="tiled")
    check_on(monkeypatch, guard, prep, *case)
    shown = check_off(monkeypatch, guard, prep, *case)
    if guard in NOT_SHOWN:
        assert not shown, f"{guard} off now shows its failure (tiled): take it out of NOT_SHOWN"
        pytest.xfail(NOT_SHOWN[guard])
    assert shown, f"{guard} off (tiled): the case still renders right"
