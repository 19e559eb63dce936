"""The passes' ways of reading and skipping change no bit: texel-buffer reads
against storage-buffer reads, the materials' and lights' rows in uniform
buffers against storage buffers, and the SIMD-group early-outs (forced on,
since lavapipe leaves them out) against none; all against the float64
reference. A scene with more lights than a uniform buffer holds falls back
to storage buffers and still matches the reference."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from polyshade import Renderer
from polyshade.science import extremes as X
from polyshade.science import reference

VARIANTS = {"storage reads": {"POLYSHADE_NO_TEXEL_READS": 1}, "early-outs": {"POLYSHADE_EARLY_OUT": 1},
            "storage rows": {"POLYSHADE_UNIFORM_ROWS": 0}}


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


# lavapipe's maxUniformBufferRange is 65,536 bytes; the Vulkan minimum is 16,384
UBO_BYTES = 65536


@pytest.mark.parametrize("precision", ["fp32", "fp64"])
def test_rows_are_uniform_buffers_where_they_fit(renderer, precision):
    # two lights and one material: 9 rows of 16 (fp32) or 32 (fp64) bytes, far below the range
    # the pass that lights: the facet pass (flat), the vertex pass (Gouraud), the shade pass (Phong)
    for mode, lighting in (("flat", "facet"), ("gouraud", "vertex"), ("phong", "shade")):
        gs = renderer.upload(dataclasses.replace(scenes()["sphere"], mode=mode), precision=precision)
        assert gs.uniform_rows
        kinds = gs.passes[lighting].bindings
        assert kinds.get(7) == "uniform" and kinds.get(8) == "uniform", (mode, kinds)  # materials, lights
        # the declared arrays: the whole range, in rows of the precision's vec4
        assert gs.defines["UNIFORM_ROWS_MAX"] == min(renderer.ctx.info.max_uniform_buffer_range, UBO_BYTES) // (
            32 if precision == "fp64" else 16)


@pytest.mark.parametrize("mode", ["gouraud", "phong"])
def test_too_many_lights_fall_back_to_storage_buffers(renderer, mode):
    # 1,400 point lights: 4,200 rows of 16 bytes = 67,200 bytes, above the 65,536 a uniform buffer
    # may hold on lavapipe (4,096 rows); the rows go to storage buffers and the image is still the
    # reference's. Each light is dim (0.6 / 1400 of white), spread on a ring around the sphere.
    n = 1400
    prep = dataclasses.replace(X.ring_of_lights_scene(n), mode=mode)
    limit = min(renderer.ctx.info.max_uniform_buffer_range, UBO_BYTES)
    assert 3 * n * 16 > limit
    gs = renderer.upload(prep)
    assert not gs.uniform_rows
    assert gs.passes["shade" if mode == "phong" else "vertex"].bindings.get(8) == "storage"
    f = renderer.render(prep)
    ref = reference.render(prep)
    mx, _, nonfinite, mismatches = X.compare(f.color, f.visibility, ref)
    assert nonfinite == 0 and mismatches == 0 and mx <= X.BOUNDS["fp32"], mx
    # and the sum of 1,400 lights is not the ambient term alone
    lit = ref.color[ref.triangle >= 0]
    assert lit.max() > 0.2
