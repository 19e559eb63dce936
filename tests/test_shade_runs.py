"""Shade lanes colouring runs of pixels (glsl/shade/run.glsl) change no bit.

A lane reads a triangle's data once for each run of pixels showing it; the
arithmetic per pixel is the same, so every run length must give the same
image, and that image must match the float64 reference. The scenes mix
large and small triangles, several objects, two-sided faces and triangles
clipped into fans, so runs start and end on every kind of edge.
"""

from __future__ import annotations

import numpy as np
import pytest

from imagecheck import compare
from palette import INTERPOLATIONS, MODES
from polyshade.science import reference
from polyshade.render.plan import make_plan, shade_run_for
from polyshade.scene.prepare import prepare
from test_render_vs_reference import ground_through_near_plane, overlapping_objects, plane_from_behind

RUNS = (1, 2, 4, 8, 16)


@pytest.mark.parametrize("interpolation", INTERPOLATIONS)
@pytest.mark.parametrize("mode", MODES)
@pytest.mark.parametrize("build", [overlapping_objects, ground_through_near_plane, plane_from_behind],
                         ids=lambda f: f.__name__)
def test_every_run_length_gives_the_same_bits(renderer, tmp_path, build, mode, interpolation):
    scene = build(tmp_path).replace(mode=mode, interpolation=interpolation)
    frames = {n: renderer.render(scene, shade_run=n) for n in RUNS}
    first = frames[1]
    for n, f in frames.items():
        assert np.array_equal(f.color, first.color), n
        assert np.array_equal(f.visibility, first.visibility), n
    compare(frames[16], reference.render(prepare(scene)), max_coverage_mismatch=0,
            name=f"run16_{build.__name__}_{mode}_{interpolation}")


def test_run_length_follows_the_pixels_per_triangle(tmp_path):
    # 2 below 32 pixels a triangle, 4 below 1024, 8 above (hand-picked from the measurements)
    assert [shade_run_for(1024 * 1024, n) for n in (1_310_720, 81_920, 32_769, 32_768, 5_120, 1_024, 2)] == \
        [2, 2, 2, 4, 4, 8, 8]
    scene = plane_from_behind(tmp_path)  # two faces over 96 x 72 pixels
    assert make_plan(prepare(scene)).shade_run == 8


def test_bad_run_length_is_refused(renderer, tmp_path):
    from polyshade.errors import InputError

    with pytest.raises(InputError, match="shade_run 3: one of 1, 2, 4, 8, 16"):
        renderer.render(plane_from_behind(tmp_path), shade_run=3)


@pytest.mark.parametrize("mode", MODES)
def test_runs_that_end_inside_a_row_give_the_same_bits(renderer, tmp_path, mode):
    # 157 = 9 * 16 + 13 pixels a row: the last lane of every row stops inside its run, after
    # pixels of several objects and the background (the loops of glsl/shade/run.glsl leave at the
    # row's end and load no triangle for the pixels past it)
    scene = overlapping_objects(tmp_path).replace(mode=mode, width=157, height=37)
    frames = {n: renderer.render(scene, shade_run=n) for n in RUNS}
    for n, f in frames.items():
        assert np.array_equal(f.color, frames[1].color), n
        assert np.array_equal(f.visibility, frames[1].visibility), n
    assert (frames[16].visibility >= 0).any() and (frames[16].visibility < 0).any()  # both kinds of pixel
    compare(frames[16], reference.render(prepare(scene)), max_coverage_mismatch=0,
            name=f"run16_row_end_{mode}")
