"""Grey point lights (r = g = b): one division for the attenuated intensity, the same bits.

Where every point light of a scene is grey, the plan sets GREY_POINT_LIGHTS
and ``attenuated`` (glsl/include/lighting.glsl) divides the one intensity
once instead of each channel: I.x / a, I.y / a and I.z / a are the same
division when I.x = I.y = I.z. Checked: the plan sets it exactly for such
scenes, and the images with it are bit for bit those without it (the three
divisions, forced by ``shader_defines``) and match the float64 reference, in
every mode: on the compute path in every precision, on the scanline path and
the graphics backend in float32.
"""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from polyshade.render.plan import grey_point_lights, make_plan
from polyshade.science import extremes as X
from polyshade.science import reference
from switched import switched


three_divisions = switched("three_divisions", {"GREY_POINT_LIGHTS": 0},
                           "Grey point lights attenuated with three divisions: the baseline.")


def grey_scene():
    # two grey point lights, one close to the surface (strong attenuation), and a coloured
    # directional light (directional lights are not attenuated: they do not count)
    return X.sphere_scene(40, points=(((2.0, 2.0, 2.0), (0.8, 0.8, 0.8), (1.0, 0.1, 0.05)),
                                      ((-1.1, 0.3, 0.9), (0.3, 0.3, 0.3), (0.2, 0.5, 2.0))),
                          directional=(((0.3, -0.2, 1.0), (0.2, 0.5, 0.9)),))


def test_the_plan_sets_it_only_for_grey_point_lights():
    grey = grey_scene()
    assert grey_point_lights(grey) and make_plan(grey).defines["GREY_POINT_LIGHTS"] == 1
    tinted = dataclasses.replace(grey, point_intensity=np.array([[0.8, 0.8, 0.8], [0.3, 0.3, 0.31]]))
    assert not grey_point_lights(tinted) and make_plan(tinted).defines["GREY_POINT_LIGHTS"] == 0
    none = dataclasses.replace(grey, point_position=np.zeros((0, 3)), point_intensity=np.zeros((0, 3)),
                               point_attenuation=np.zeros((0, 3)))
    assert not grey_point_lights(none)
    # the general pipeline assumes nothing about the scene
    assert make_plan(grey, specialize=False).defines["GREY_POINT_LIGHTS"] == 0


@pytest.mark.parametrize("precision", ["fp16", "fp32", "fp64"])
@pytest.mark.parametrize("mode", X.MODES)
def test_same_bits_as_three_divisions(renderer, three_divisions, mode, precision):
    prep = dataclasses.replace(grey_scene(), mode=mode)
    ref = reference.render(prep)
    # the compute path in every precision; the scanline path and the graphics backend, which take the
    # same define into the same lighting code, in float32 (each precision compiles all of their pipelines)
    hows = [{"backend": "compute"}]
    if precision == "fp32":
        hows += [{"backend": "compute", "raster": "scanline"}, {"backend": "graphics"}]
    for how in hows:
        base = renderer.render(prep, mode=mode, precision=precision, **how)
        other = three_divisions.render(prep, mode=mode, precision=precision, **how)
        assert np.array_equal(other.visibility, base.visibility), how
        assert np.array_equal(other.color, base.color), how
        mx, _, nonfinite, mismatches = X.compare(base.color, base.visibility, ref)
        assert nonfinite == 0 and mismatches == 0 and mx <= X.BOUNDS[precision], (how, mx)


def test_each_backend_compiles_the_grey_variant(renderer, three_divisions):
    # the comparison above is between two different compilations, not one pipeline twice
    prep = dataclasses.replace(grey_scene(), mode="phong")
    for r, want in ((renderer, 1), (three_divisions, 0)):
        compute = r.upload(prep)
        for name in ("vertex", "facet", "shade"):
            assert compute._variant(name)["GREY_POINT_LIGHTS"] == want, name
        graphics = r.upload(prep, backend="graphics")
        assert dict(graphics.defines, **graphics.shader_defines)["GREY_POINT_LIGHTS"] == want
