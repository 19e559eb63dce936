"""``[render] arithmetic``: "exact" (the default) and "fast" (docs/lighting-models.md, "Fast arithmetic").

"exact" must be the renderer as it was, bit for bit; "fast" must stay within
a bound of the float64 reference derived below from the approximations'
error, must actually change the image (the option does something), and must
keep every guard: no NaN or Inf, colours in [0, 1], on the extreme cases too.

The bound of a fast image against the float64 reference, per colour channel:

    B = B_fp + sum over lights of I_i * (ks Cs (E_pow + n d) + kd Cd d)

- B_fp: the exact path's own bound at that precision (docs/stability.md:
  1e-4 for fp32, 0.08 for fp16; fp64's pow is float32 in the fast path, so
  fp64 is held to fp32's 1e-4);
- E_pow = 2.1e-4: the largest absolute error of the fast power on (0, 1)
  (glsl/include/lighting.glsl: a degree-3 fit of log2(f) / (f - 1) with
  relative error < 3.2e-4 and a degree-3 2^t with relative error < 8.7e-5;
  |2^(y(1 + e)) - 2^y| <= ln 2 |y| 2^y e <= e / (e ln 2) ln 2 = e / 2.718
  for the first, plus the second: 3.2e-4 / 2.718 + 8.7e-5 < 2.1e-4), checked
  on the device below;
- d = 32 float32 ulps (32 * 2^-24): the relative error of a cosine made
  from vectors normalized with inversesqrt (2 ulp, Vulkan's bound) and one
  reciprocal (2.5 ulp) instead of divisions, a dozen roundings in all;
  the specular cosine's error is multiplied by at most n (d/dx x^n <= n on
  [0, 1]).

With the lights below (attenuation 1, so each I_i is the light's own
intensity) that is 1e-4 + 2.5e-4 for fp32: 3.5e-4 against 1/255 = 3.9e-3.
"""

from __future__ import annotations

import dataclasses
import subprocess
import sys

import numpy as np
import pytest

import polyshade
from polyshade.errors import InputError
from polyshade.scene.prepare import prepare
from polyshade.science import extremes as X
from polyshade.science import reference

from probe import run_probe

MODES = ("flat", "gouraud", "phong")
KS, KD, SHININESS = 0.5, 0.7, 32.0
COLOR, SPECULAR = (0.8, 0.3, 0.2), (1.0, 1.0, 1.0)
INTENSITIES = (0.6, 0.5, 0.7)  # two point lights and a directional one, attenuation 1
E_POW = 2.1e-4
ULPS = 32 * 2.0**-24
EXACT_BOUND = {"fp16": 0.08, "fp32": 1e-4, "fp64": 1e-4}  # fp64: its power is float32 when fast


def bound(precision: str) -> float:
    per_light = KS * max(SPECULAR) * (E_POW + SHININESS * ULPS) + KD * max(COLOR) * ULPS
    return EXACT_BOUND[precision] + sum(INTENSITIES) * per_light


def scene(size: int = 64, **render) -> polyshade.Scene:
    material = polyshade.Material(color=COLOR, specular_color=SPECULAR, ka=0.1, kd=KD, ks=KS, shininess=SHININESS)
    s = polyshade.Scene(
        image=polyshade.Image(width=size, height=size),
        camera=polyshade.Camera(eye=(0.3, 0.2, 2.6), fov_y=45.0),
        lights=[polyshade.Light(type="point", position=(1.5, 1.2, 2.0), intensity=(INTENSITIES[0],) * 3),
                polyshade.Light(type="point", position=(-1.0, 0.4, 1.6), intensity=(INTENSITIES[1],) * 3),
                polyshade.Light(type="directional", direction=(0.2, -0.5, -1.0), intensity=(INTENSITIES[2],) * 3)],
        objects=[polyshade.Object(primitive="icosphere", params={"subdivisions": 3})],
    )
    s.objects[0].material = material
    return s.replace(**render) if render else s


@pytest.mark.parametrize("mode", MODES)
def test_exact_is_the_default_bit_for_bit(renderer, mode):
    base = scene()
    default = renderer.render(base, mode=mode)
    exact = renderer.render(base.replace(arithmetic="exact"), mode=mode)
    assert np.array_equal(default.color, exact.color) and np.array_equal(default.visibility, exact.visibility)
    # and the exact variant is compiled from the same defines as before: no FAST_* define at all
    defines = renderer.upload(base.replace(arithmetic="exact"), mode=mode).plan.defines
    assert not [k for k in defines if k.startswith("FAST")]
    assert renderer.upload(base.replace(arithmetic="fast"), mode=mode).plan.defines["FAST_ARITHMETIC"] == 1


@pytest.mark.parametrize("precision", ("fp32", "fp64", "fp16"))
@pytest.mark.parametrize("mode", MODES)
def test_fast_within_the_derived_bound_and_not_exact(renderer, mode, precision):
    prep = dataclasses.replace(prepare(scene()), mode=mode, precision=precision)
    ref = reference.render(prep)
    exact = renderer.render(prep)
    fast = renderer.render(dataclasses.replace(prep, arithmetic="fast"))
    assert np.array_equal(fast.visibility, ref.triangle)  # coverage is never approximated
    same = fast.visibility >= 0
    err = np.abs(fast.color.astype(np.float64) - ref.color)[same].max()
    assert err <= bound(precision), (err, bound(precision))
    # the option does something: the fast image is not the exact one
    assert not np.array_equal(fast.color, exact.color)


@pytest.mark.parametrize("path", ("graphics", "scanline"))
def test_fast_on_the_other_paths_within_the_bound(renderer, path):
    # lavapipe's own pipeline (its fragment shader takes the variant) and the scanline span pass
    settings = {"backend": "graphics"} if path == "graphics" else {"raster": "scanline"}
    prep = dataclasses.replace(prepare(scene(48)), mode="phong", **settings)
    ref = reference.render(prep)
    exact = renderer.render(prep)
    fast = renderer.render(dataclasses.replace(prep, arithmetic="fast"))
    same = (fast.visibility >= 0) & (ref.triangle >= 0)
    assert np.abs(fast.color.astype(np.float64) - ref.color)[same].max() <= bound("fp32")
    assert not np.array_equal(fast.color, exact.color)


def _pow_probe(renderer, x, n):
    pts = np.zeros((len(x), 4), np.float32)
    pts[:, 0], pts[:, 1] = x, n
    return run_probe(renderer, "guard_probe.comp", pts, len(pts), {"PROBE": 2, "PRECISION": 32,
                                                                  "FAST_ARITHMETIC": 1})[:, 0]


def test_fast_power_error_on_the_device(renderer):
    # the documented E_POW, on the device, over (0, 1) and exponents from 1/2 to 5000
    x = np.concatenate([np.linspace(1e-4, 1.0 - 2.0**-24, 4000), 1.0 - np.geomspace(2.0**-24, 0.5, 2000)])
    x = x.astype(np.float32)
    for n in (0.5, 1.0, 2.0, 5.0, 32.0, 128.0, 1000.0, 5000.0):
        got = _pow_probe(renderer, x, np.full_like(x, n)).astype(np.float64)
        want = x.astype(np.float64) ** n
        assert np.abs(got - want).max() <= E_POW, n


def test_fast_power_guards(renderer):
    # x <= 0, n = 0 (0^0 = 1), x >= 1, huge n, tiny x: finite, in [0, 1], the guarded values exact
    cases = [(0.0, 32.0, 0.0), (-0.5, 32.0, 0.0), (0.0, 0.0, 1.0), (-1.0, 0.0, 1.0), (0.3, 0.0, 1.0),
             (1.0, 32.0, 1.0), (1.0001, 1e6, 1.0), (0.999, 1e30, None), (1e-37, 2.0, None), (1e-37, 0.5, None),
             (0.5, 3e38, None), (1.0 - 2.0**-24, 1e6, None)]
    x, n, want = zip(*cases)
    got = _pow_probe(renderer, np.array(x, np.float32), np.array(n, np.float32))
    assert np.isfinite(got).all() and (got >= 0).all() and (got <= 1).all(), got
    for g, (xi, ni, w) in zip(got, cases):
        if w is not None:
            assert g == w, (xi, ni, g)
        else:  # no guard's value: within E_POW of the float64 power
            assert abs(g - float(xi) ** float(ni)) <= E_POW, (xi, ni, g)


# the catalogue's cases whose lighting the fast arithmetic changes: scale, lights, normals, shininess
FAST_GROUPS = ("magnitude", "lights", "normals", "shininess", "fp16")
_REFS: dict = {}


@pytest.mark.parametrize("mode", MODES)
def test_fast_extreme_cases(renderer, mode):
    names = [n for n in X.CASE_NAMES if X.case(n).group in FAST_GROUPS and mode in X.case(n).modes]
    assert len(names) >= 15
    for name in names:
        c = X.case(name)
        res = X.measure(renderer, c, mode, "fp32", 16, _REFS, arithmetic="fast")
        assert not res.error, (name, res.error)
        assert res.nonfinite == 0 and res.coverage_mismatches == 0, name
        # every case's documented fp32 bound holds for the fast path too (docs/stability.md)
        assert res.max_error <= c.bound("fp32"), (name, res.max_error, c.bound("fp32"))
        # the frame measure rendered, from the renderer's kept scene (the same prepared scene and overrides)
        prep, _ = _REFS[(name, mode, 16, None)]
        frame = renderer.render(prep, mode=mode, precision="fp32", arithmetic="fast")
        assert np.isfinite(frame.color).all() and frame.color.min() >= 0.0 and frame.color.max() <= 1.0, name


def test_bad_value_in_the_scene_is_one_line():
    with pytest.raises(InputError, match=r"render\.arithmetic: must be one of exact, fast; got 'quick'"):
        polyshade.Scene.from_dict({"render": {"arithmetic": "quick"}})
    with pytest.raises(InputError, match=r"--arithmetic: must be a string, one of exact, fast; got 3"):
        scene().replace(arithmetic=3)


def test_bad_value_on_a_prepared_scene_is_an_input_error(renderer):
    # the path of `polyshade bench --compute-option arithmetic=...`: an override of a Prepared scene
    prep = prepare(scene(8))
    with pytest.raises(InputError, match=r"arithmetic 'bogus': one of exact, fast"):
        renderer.render(prep, arithmetic="bogus")
    with pytest.raises(InputError, match=r"arithmetic 'bogus': one of exact, fast"):
        renderer.render(dataclasses.replace(prep, backend="graphics", arithmetic="bogus"))


@pytest.mark.parametrize("how", ("scene", "option"))
def test_bad_value_on_the_command_line_exits_2(tmp_path, how):
    path = tmp_path / "s.toml"
    path.write_text('[render]\narithmetic = "quick"\n' if how == "scene" else "[image]\nwidth = 8\n")
    extra = [] if how == "scene" else ["--arithmetic", "approximate"]
    p = subprocess.run([sys.executable, "-m", "polyshade", "render", str(path), "-o", str(tmp_path / "o.png"), *extra],
                       capture_output=True, text=True)
    assert p.returncode == 2
    lines = [ln for ln in p.stderr.splitlines() if "note:" not in ln]
    assert len(lines) == 1 and "arithmetic" in lines[0] and "Traceback" not in p.stderr, p.stderr
    assert not (tmp_path / "o.png").exists()


def test_fast_on_the_command_line(tmp_path):
    path = tmp_path / "s.toml"
    path.write_text('[image]\nwidth = 16\nheight = 16\n[[object]]\nprimitive = "icosphere"\n')
    out = {}
    for a in ("exact", "fast"):
        p = subprocess.run([sys.executable, "-m", "polyshade", "render", str(path), "-o", str(tmp_path / f"{a}.png"),
                            "--raw", str(tmp_path / f"{a}.npy"), "--arithmetic", a], capture_output=True, text=True)
        assert p.returncode == 0, p.stderr
        out[a] = np.load(tmp_path / f"{a}.npy")
    assert not np.array_equal(out["exact"], out["fast"])
    assert np.abs(out["exact"] - out["fast"]).max() < 1e-3
