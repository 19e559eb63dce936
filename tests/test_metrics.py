"""The metrics on synthetic images whose answers are known by construction."""

from __future__ import annotations

import math

import numpy as np
import pytest

from polyshade.science import metrics


def test_luminance_weights():
    assert metrics.luminance(np.array([[[1.0, 1.0, 1.0]]]))[0, 0] == pytest.approx(1.0)
    assert metrics.luminance(np.array([[[0.0, 1.0, 0.0]]]))[0, 0] == pytest.approx(0.7152)


def test_shading_error_constant_offset():
    t = np.full((10, 10, 3), 0.5)
    c = t + 0.1
    both = np.zeros((10, 10), bool)
    both[:, :5] = True
    c[:, 5:] = 0.0  # outside the mask: must not count
    e = metrics.shading_error(c, t, both)
    assert e["rmse"] == pytest.approx(0.1) and e["max"] == pytest.approx(0.1)
    assert e["psnr"] == pytest.approx(20.0) and e["pixels"] == 50
    assert metrics.shading_error(t, t, both)["psnr"] == math.inf
    assert metrics.shading_error(c, t, np.zeros((10, 10), bool))["rmse"] is None


def test_shading_error_rmse_of_mixed_errors():
    t = np.zeros((1, 2, 3))
    c = np.array([[[0.3, 0.0, 0.0], [0.0, 0.0, 0.4]]])
    e = metrics.shading_error(c, t, np.ones((1, 2), bool))
    assert e["rmse"] == pytest.approx(math.sqrt((0.09 + 0.16) / 6)) and e["max"] == pytest.approx(0.4)


def test_silhouette_error_counts_both_sides():
    a = np.zeros((20, 20))
    b = np.zeros((20, 20))
    a[2:12, 2:12] = 1  # 100 px
    b[4:12, 2:12] = 1  # 80 px, inside a
    b[15, 15] = 1  # 1 px only in b
    s = metrics.silhouette_error(a, b)
    assert s["extra"] == 20 and s["missing"] == 1 and s["pixels"] == 21
    assert s["fraction"] == pytest.approx(21 / 81)
    half = metrics.silhouette_error(np.full((2, 2), 0.5), np.ones((2, 2)))
    assert half["missing"] == pytest.approx(2.0)


def _blob(cx, cy, peak, sigma, shape=(64, 64)):
    y, x = np.mgrid[: shape[0], : shape[1]] + 0.5
    return peak * np.exp(-((x - cx) ** 2 + (y - cy) ** 2) / (2 * sigma**2))


def test_highlight_position_peak_and_area():
    t = _blob(30.5, 20.5, 0.8, 4.0)
    s = _blob(33.5, 24.5, 0.6, 4.0)  # moved (3, 4): 5 px; peak 0.2 lower
    h = metrics.highlight(s, t)
    assert h["position_error"] == pytest.approx(5.0)
    assert h["peak_error"] == pytest.approx(-0.2)
    # the render never reaches 0.5 * 0.8 outside its own blob's 0.4 / 0.6 level
    r_t = 4.0 * math.sqrt(2 * math.log(2))  # radius of the truth's half-peak disc
    assert h["truth_area"] == pytest.approx(math.pi * r_t**2, rel=0.1)
    same = metrics.highlight(t, t)
    assert same["area_lost"] == 0 and same["area_gained"] == 0 and same["position_error"] == 0
    assert metrics.highlight(s, np.zeros_like(t))["peak_error"] is None


def test_highlight_area_lost_of_a_dimmer_highlight():
    t = np.zeros((10, 10))
    t[2:6, 2:6] = 1.0  # 16 px at the peak
    s = t.copy()
    s[2:4, 2:6] = 0.4  # half of it below 0.5 of the truth's peak
    h = metrics.highlight(s, t)
    assert h["area_lost"] == pytest.approx(0.5) and h["area_gained"] == 0
    # a plateau's peak sits at its centroid
    assert h["position_error"] == pytest.approx(1.0)


def test_highlight_rgb_uses_luminance():
    t = np.zeros((8, 8, 3))
    t[4, 4] = 1.0
    h = metrics.highlight(t * 0.5, t)
    assert h["peak_error"] == pytest.approx(-0.5)


def _kinked(slopes, edge_at, width=40, rows=6):
    """Piecewise-linear intensity rows: slope s0 left of the kink, s1 right; ids 0 | 1."""
    x = np.arange(width) + 0.5
    s0, s1 = slopes
    I = np.where(x < edge_at, s0 * (x - edge_at), s1 * (x - edge_at)) + 0.5
    ids = np.where(x < edge_at, 0, 1)
    return np.tile(I, (rows, 1)), np.tile(ids, (rows, 1))


@pytest.mark.parametrize("edge_at", [20.0, 20.3, 20.5, 20.9])
def test_mach_slope_jump_of_a_kink(edge_at):
    I, ids = _kinked((0.01, -0.02), edge_at)
    truth = np.tile(0.5 + 0.01 * (np.arange(40) + 0.5 - edge_at), (6, 1))  # straight: no kink
    m = metrics.mach_banding(I, ids, truth)
    assert m["crossings"] == 6  # one per row; columns have no edge
    assert m["slope_jump"] == pytest.approx(0.03)
    assert m["truth_slope_jump"] == pytest.approx(0.0, abs=1e-15)
    # the boundary falls after the ceil(e - 0.5) pixels whose centre is left of the kink at e:
    # the value there is off the average slope by the slope change times the kink's offset
    boundary = math.ceil(edge_at - 0.5)
    assert m["value_step"] == pytest.approx(0.03 * abs(boundary - edge_at))


def test_mach_value_step_of_flat_facets():
    I = np.tile(np.where(np.arange(30) < 15, 0.2, 0.5), (4, 1))
    ids = np.tile(np.where(np.arange(30) < 15, 3, 7), (4, 1))
    m = metrics.mach_banding(I, ids)
    assert m["slope_jump"] == 0 and m["value_step"] == pytest.approx(0.3)
    assert "truth_slope_jump" not in m


def test_mach_needs_one_triangle_each_side_and_valid_pixels():
    I, ids = _kinked((0.01, 0.03), 20.0)
    valid = np.ones(ids.shape, bool)
    valid[:, 18] = False  # a pixel the truth does not cover: the crossing needs it
    m = metrics.mach_banding(I, ids, valid=valid)
    assert m["crossings"] == 0 and m["slope_jump"] is None
    ids[:, 21] = 5  # a one-pixel sliver right of the edge: no slope lies inside one triangle
    assert metrics.mach_banding(I, ids)["crossings"] == 0


def test_mach_counts_rows_and_columns():
    I, ids = _kinked((0.0, 0.02), 20.0, width=30, rows=30)
    m = metrics.mach_banding(I.T, ids.T)
    assert m["crossings"] == 30 and m["slope_jump"] == pytest.approx(0.02)


def test_work_by_mode():
    assert metrics.work("flat", 10, 20, 300) == {"vertices_lit": 0, "facets_lit": 20, "pixels_lit": 0, "pixels_covered": 300}
    assert metrics.work("gouraud", 10, 20, 300)["vertices_lit"] == 10
    assert metrics.work("phong", 10, 20, 300)["pixels_lit"] == 300


def test_bytes_uploaded_reads_the_backend(renderer):
    """An icosphere of 80 faces and 42 vertices, fp32 Phong, one material, one light:
    frame 256 + faces 16 x 80 + float64 positions 32 x 42 + float32 shading
    positions 16 x 42 + normals 16 x 42 + materials 48 + lights 48 bytes uploaded."""
    from polyshade.scene.format import Image, Light, Object, Scene

    scene = Scene(image=Image(width=16, height=16), lights=[Light(type="directional")],
                  objects=[Object(primitive="icosphere", params={"subdivisions": 1})])
    got = metrics.bytes_uploaded(renderer.upload(scene, mode="phong"))
    assert got["uploaded"] == 256 + 16 * 80 + 32 * 42 + 16 * 42 + 16 * 42 + 48 + 48
    assert got["allocated"] > got["uploaded"]  # work buffers too: clip, visibility, weights, readback
