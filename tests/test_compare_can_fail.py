"""The comparison helper can fail: small, real perturbations of a good image are caught."""

from __future__ import annotations


import numpy as np
import pytest

from imagecheck import compare, interior_mask
from polyshade.science import reference
from polyshade.render.frame import Frame
from polyshade.scene.prepare import prepare
from polyshade.scene.format import Image, Light, Material, Object, Scene


@pytest.fixture(scope="module")
def good(renderer):
    scene = Scene(
        image=Image(width=64, height=64, background=(0.1, 0.2, 0.3)),
        lights=[Light(type="directional")],
        objects=[Object(primitive="icosphere", params={"subdivisions": 2},
                        material=Material(color=(0.6, 0.5, 0.4), ka=0.2, kd=0.7, ks=0.3, shininess=10.0))],
    ).replace(mode="phong")
    return renderer.render(scene), reference.render(prepare(scene))


def perturbed(frame, color=None, visibility=None):
    return Frame(color=frame.color.copy() if color is None else color,
                 visibility=frame.visibility.copy() if visibility is None else visibility, srgb=frame.srgb)


def interior_covered_pixel(frame):
    inner = interior_mask(frame.visibility) & (frame.visibility >= 0)
    j, i = np.argwhere(inner)[len(np.argwhere(inner)) // 2]
    return j, i


def test_unperturbed_passes(good):
    frame, ref = good
    stats = compare(frame, ref, name="can_fail_good")
    assert stats["coverage_mismatch"] == 0 and stats["max_diff"] < 1e-4


def test_one_interior_pixel_off_by_two_steps_fails(good, tmp_path):
    frame, ref = good
    j, i = interior_covered_pixel(frame)
    color = frame.color.copy()
    color[j, i, 1] = np.clip(ref.color[j, i, 1] + 2 / 255 if ref.color[j, i, 1] < 0.5 else ref.color[j, i, 1] - 2 / 255, 0, 1)
    with pytest.raises(AssertionError, match=r"colour: 1 of .* interior pixels"):
        compare(perturbed(frame, color=color), ref, name="can_fail_color", failure_dir=tmp_path)
    for kind in ("gpu", "ref", "diff"):
        assert (tmp_path / f"can_fail_color_{kind}.png").is_file()


def test_half_a_step_passes(good):
    frame, ref = good
    j, i = interior_covered_pixel(frame)
    color = frame.color.copy()
    color[j, i, 0] = ref.color[j, i, 0] + (0.5 / 255 if ref.color[j, i, 0] < 0.5 else -0.5 / 255)
    compare(perturbed(frame, color=color), ref, name="can_fail_half_step")


def test_one_uncovered_pixel_fails(good, tmp_path):
    frame, ref = good
    j, i = interior_covered_pixel(frame)
    vis = frame.visibility.copy()
    color = frame.color.copy()
    vis[j, i] = -1
    color[j, i] = (0.1, 0.2, 0.3)  # the background, as a missing pixel would look
    with pytest.raises(AssertionError, match=r"coverage: 1 pixels differ"):
        compare(perturbed(frame, color=color, visibility=vis), ref, name="can_fail_coverage", failure_dir=tmp_path)
    # within an allowance of one pixel it passes, at zero it does not
    compare(perturbed(frame, color=color, visibility=vis), ref, max_coverage_mismatch=1, name="can_fail_cov1")


def test_wrong_triangle_id_fails(good, tmp_path):
    frame, ref = good
    j, i = interior_covered_pixel(frame)
    vis = frame.visibility.copy()
    vis[j, i] += 1
    with pytest.raises(AssertionError, match="coverage"):
        compare(perturbed(frame, visibility=vis), ref, name="can_fail_id", failure_dir=tmp_path)


@pytest.mark.filterwarnings("ignore:invalid value encountered in cast:RuntimeWarning")
def test_nan_fails(good, tmp_path):
    frame, ref = good
    color = frame.color.copy()
    j, i = interior_covered_pixel(frame)
    color[j, i, 2] = np.nan
    with pytest.raises(AssertionError, match="non-finite"):
        compare(perturbed(frame, color=color), ref, name="can_fail_nan", failure_dir=tmp_path)
