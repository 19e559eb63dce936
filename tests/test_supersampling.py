"""Anti-aliasing: render.samples = k draws k x k samples a pixel and averages them (box filter).

Held against the float64 reference drawn at k times the size and averaged
here, independently; both backends agree; samples = 1 is the plain render;
and the bands a supersampled frame is drawn in change nothing.
"""

from __future__ import annotations

import numpy as np
import pytest

from palette import LAMP, SUN
from polyshade.errors import InputError
from polyshade.scene.format import Image, Material, Object, Scene
from polyshade.scene.prepare import prepare
from polyshade.science import reference


def ball(**render):
    return Scene(image=Image(width=24, height=20), lights=[SUN, LAMP],
                 objects=[Object(primitive="icosphere", params={"subdivisions": 2},
                                 material=Material(ks=0.6, shininess=30.0))]).replace(**render)


@pytest.mark.parametrize("k", [2, 3])
@pytest.mark.parametrize("mode", ["flat", "phong"])
def test_against_the_reference_averaged_here(renderer, k, mode):
    scene = ball(mode=mode)
    frame = renderer.render(scene, samples=k)
    big = reference.render(prepare(scene.replace(width=24 * k, height=20 * k)))
    want = big.color.reshape(20, k, 24, k, 3).mean(axis=(1, 3))
    # the reference's own supersampling: the same average, the image drawn larger from the same Prepared
    assert np.abs(reference.render(prepare(scene), samples=k).color - want).max() <= 1e-12
    cover = (big.triangle >= 0).reshape(20, k, 24, k).mean(axis=(1, 3))
    assert frame.color.shape == (20, 24, 3) and frame.samples == k
    # a sample on a triangle edge may round to the neighbour: a pixel holds k^2 samples, so one such
    # sample moves it by at most 1 / k^2 of a colour difference; colour within 2e-5 elsewhere
    err = np.abs(frame.color.astype(np.float64) - want).max(axis=-1)
    assert np.median(err) <= 1e-6 and (err <= 1.0 / k**2 + 1e-4).all()
    assert np.abs(frame.coverage - cover).max() <= 1.0 / k**2 + 1e-12
    partial = (cover > 0) & (cover < 1)
    assert partial.sum() >= 10  # the silhouette's pixels are partly covered


def test_both_backends_agree(renderer):
    a = renderer.render(ball(), samples=2)
    b = renderer.render(ball(), samples=2, backend="graphics")
    assert np.abs(a.coverage - b.coverage).max() <= 0.25
    assert np.median(np.abs(a.color - b.color)) <= 1e-4


def test_one_sample_is_the_plain_render(renderer):
    assert np.array_equal(renderer.render(ball(), samples=1).color, renderer.render(ball()).color)


def test_bands_change_nothing(renderer, monkeypatch):
    whole = renderer.render(ball(), samples=4)
    monkeypatch.setattr(type(renderer), "SUPERSAMPLE_BAND_SAMPLES", 24 * 16 * 4)  # 4 pixel rows a band
    banded = renderer.render(ball(), samples=4)
    assert np.array_equal(whole.color, banded.color) and np.array_equal(whole.coverage, banded.coverage)


def test_scene_key_and_limits(renderer):
    assert renderer.render(ball(samples=2)).samples == 2
    with pytest.raises(InputError, match=r"--samples: must be"):
        ball(samples=17)
    with pytest.raises(InputError, match="supersampling needs a Scene"):
        renderer.render(prepare(ball()), samples=2)


def test_central_sample_outputs(renderer):
    """visibility and depth of a supersampled frame are those of each pixel's central sample: the image
    drawn k times larger, taken at rows and columns k // 2, k // 2 + k, ..."""
    k = 3
    frame = renderer.render(ball(), samples=k)
    big = renderer.render(ball().replace(width=24 * k, height=20 * k))
    assert np.array_equal(frame.visibility, big.visibility[1::3, 1::3])
    assert np.array_equal(frame.depth, big.depth[1::3, 1::3])
