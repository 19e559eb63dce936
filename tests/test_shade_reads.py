"""The shade passes' ways of reading and skipping change no bit: texel-buffer
reads against storage-buffer reads, and the SIMD-group early-outs (forced on,
since lavapipe leaves them out) against none; both against the float64
reference."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from polyshade import Renderer
from polyshade.science import extremes as X
from polyshade.science import reference

VARIANTS = {"storage reads": {"POLYSHADE_NO_TEXEL_READS": 1}, "early-outs": {"POLYSHADE_EARLY_OUT": 1}}


@pytest.fixture(scope="module")
def renderers():
    rs = {k: Renderer(validation=True, shader_defines=v) for k, v in VARIANTS.items()}
    yield rs
    for r in rs.values():
        r.close()


def scenes():
    # a point light beside the sphere and a directional light from behind it: whole
    # SIMD groups unlit by one light or the other, and specular gates closed
    return {
        "sphere": X.sphere_scene(48, points=(((2.5, 0.2, -0.5), (0.9, 0.8, 0.7), (1.0, 0.1, 0.05)),),
                                 directional=(((0.3, -0.2, 1.0), (0.6, 0.6, 0.6)),)),
        "needles": X.case("needles_slivers").make(32),
    }


@pytest.mark.parametrize("precision", ["fp16", "fp32", "fp64"])
@pytest.mark.parametrize("mode", X.MODES)
def test_same_bits_every_way(renderer, renderers, mode, precision):
    for name, scene in scenes().items():
        prep = dataclasses.replace(scene, mode=mode)
        base = renderer.render(prep, mode=mode, precision=precision)
        for variant, r in renderers.items():
            f = r.render(prep, mode=mode, precision=precision)
            assert np.array_equal(f.visibility, base.visibility), (name, variant)
            assert np.array_equal(f.color, base.color), (name, variant)
        ref = reference.render(prep)
        mx, _, nonfinite, mismatches = X.compare(base.color, base.visibility, ref)
        assert nonfinite == 0 and mismatches == 0 and mx <= X.BOUNDS[precision], (name, mx)


def test_the_early_outs_have_work_to_skip(renderer):
    # the sphere scene really has pixels unlit by each light: the early-outs are
    # exercised, not vacuous (float64 reference: N.L <= 0 for some drawn pixels)
    prep = dataclasses.replace(scenes()["sphere"], mode="phong")
    ref = reference.render(prep)
    drawn = ref.triangle >= 0
    ambient_only = reference.render(dataclasses.replace(prep, dir_intensity=prep.dir_intensity * 0.0,
                                                        point_intensity=prep.point_intensity * 0.0))
    lit = np.abs(ref.color - ambient_only.color).max(axis=-1) > 1e-9
    assert drawn.sum() > 500 and (drawn & ~lit).sum() > 50 and (drawn & lit).sum() > 50
