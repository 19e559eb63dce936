"""The catalogue of extreme cases (polyshade.science.extremes), each a named test.

Every case, in every mode and precision: no NaN or Inf, the visible
triangle of every pixel equal to the float64 reference's exact integer
rasterizer, and the colour within the case's documented bound
(docs/stability.md says where each bound comes from). Further tests assert
what each case is about: what must be drawn, what must not, which surface
wins, which colour a pixel must have by hand computation.
"""

from __future__ import annotations

import dataclasses
import math
import resource
import subprocess
import sys

import numpy as np
import pytest

from polyshade.science import extremes as X
from polyshade.science import reference

SIZE = 24
_REFS: dict = {}


@pytest.mark.parametrize("precision", X.PRECISIONS)
@pytest.mark.parametrize("mode", X.MODES)
@pytest.mark.parametrize("name", X.CASE_NAMES)
def test_case_against_reference(renderer, name, mode, precision):
    c = X.case(name)
    res = X.measure(renderer, c, mode, precision, SIZE, _REFS)
    assert not res.error, res.error
    assert res.nonfinite == 0
    assert res.coverage_mismatches == 0
    assert res.max_error <= c.bound(precision), (res.max_error, c.bound(precision))


def _render(renderer, name, mode="flat", precision="fp32", size=SIZE):
    prep = dataclasses.replace(X.case(name).make(size), mode=mode)
    return prep, renderer.render(prep, mode=mode, precision=precision)


@pytest.mark.parametrize("precision", X.PRECISIONS)
def test_zero_area_triangles_draw_nothing(renderer, precision):
    prep, f = _render(renderer, "zero_area", "phong", precision)
    seen = set(np.unique(f.visibility))
    assert 0 not in seen and 1 not in seen  # repeated vertex, collinear
    assert 2 in seen


def test_subpixel_and_needles_draw_something_and_match_exact_coverage(renderer):
    for name in ("subpixel", "needles_slivers"):
        prep, f = _render(renderer, name, "flat", "fp32", 32)
        ref = reference.render(prep)
        assert (f.visibility == ref.triangle).all()
        assert (f.visibility >= 0).sum() > 20


@pytest.mark.parametrize("precision", X.PRECISIONS)
def test_huge_triangle_covers_every_pixel(renderer, precision):
    # the view lies well inside the triangle: no lost pixel, no wrap-around
    for name in ("huge_1e5", "huge_1e7", "huge_3e38"):
        _, f = _render(renderer, name, "phong", precision)
        assert (f.visibility == 0).all(), name
        assert np.isfinite(f.color).all()


def test_behind_eye_draws_only_the_front_triangle(renderer):
    _, f = _render(renderer, "behind_eye", "gouraud")
    ids = set(np.unique(f.visibility))
    assert 0 not in ids and 1 in ids


def test_camera_inside_closed_mesh(renderer):
    _, f = _render(renderer, "inside_mesh_two_sided", "phong")
    assert (f.visibility >= 0).all()  # two-sided: the inside surrounds the eye
    _, f = _render(renderer, "inside_mesh_culled", "phong")
    assert (f.visibility == -1).all()  # every face seen from inside is a back face


def test_coincident_surfaces_lower_index_wins(renderer):
    for precision in X.PRECISIONS:
        _, f = _render(renderer, "coincident", "flat", precision)
        drawn = f.visibility >= 0
        assert drawn.sum() > 100
        assert (f.visibility[drawn] < 2).all()  # object 0's faces (0, 1), never object 1's


def test_depth_ratio_1e6_orders_the_nearer_quad(renderer):
    _, f = _render(renderer, "depth_ratio_1e6", "flat")
    centre = f.visibility[SIZE // 2 - 3: SIZE // 2 + 3, SIZE // 2 - 3: SIZE // 2 + 3]
    assert (centre >= 2).all()  # the nearer quad (faces 2, 3), although second in file order


def test_smallest_depth_separation(renderer):
    # near/far = 1e-6 (n = 1e-3, f = 1e3), z in [1, 2): one float32 ulp of depth
    # near 1 (2^-24) over the depth slope n f / ((f - n) z^2) is 6e-5 of z at
    # z = 1 (and 1.2e-4 at z = 2). Separations of at least that always order;
    # much smaller ones must fail somewhere among the 8 pairs (depth is float32)
    s, analytic = X.depth_separation(renderer, 1e-3, 1e3)
    assert s is not None
    assert analytic / 8 <= s <= 4 * analytic, (s, analytic)
    s2, analytic2 = X.depth_separation(renderer, 0.1, 100.0)  # near/far 1e-3
    assert analytic2 / 8 <= s2 <= 4 * analytic2, (s2, analytic2)


@pytest.mark.parametrize("precision", ["fp32", "fp64"])
def test_cancelling_normals_use_the_face_normal(renderer, precision):
    # The catalogue's "cancelling_normals" case has its zero of the interpolated
    # normal on an edge, where no pixel centre lies, so the face-normal branch
    # is never taken there. Here it is: a pixel camera (world x, y = screen
    # pixels), the triangle v0 (2.5, 2), v1 (12.5, 2), v2 (7.5, 14) with vertex
    # normals n0 = (0.6, 0, 0.8), n1 = -n0, n2 = 0. By symmetry b0 = b1 on
    # x = 7.5, the centres of column 7, so N = (b0 - b1) n0 + b2 * 0 = 0 there
    # (up to the rounding of the weights, ~1e-7 in fp32, below the 1e-6 limit):
    # those pixels must take the face normal (0, 0, 1) (cross((10, 0), (5, 12)) = +z).
    # By hand, V = (0, 0, 1), L = normalize(-(0.3, -0.2, -1)) = (-0.3, 0.2, 1) / sqrt(1.13),
    # N.L = 1 / sqrt(1.13), R = 2 (N.L) N - L = (0.3, -0.2, 1) / sqrt(1.13), R.V = 1 / sqrt(1.13):
    # C = ka Cd + kd (N.L) Cd + ks (R.V)^32 Cs with the default material.
    n = 16
    prep = X.build([(2.5, 2.0, 0.0), (12.5, 2.0, 0.0), (7.5, 14.0, 0.0)], [(0, 1, 2)],
                   normals=[(0.6, 0.0, 0.8), (-0.6, 0.0, -0.8), (0.0, 0.0, 0.0)],
                   directional=(((0.3, -0.2, -1.0), (1.0, 1.0, 1.0)),), **X.pixel_camera(n))
    prep = dataclasses.replace(prep, mode="phong")
    f = renderer.render(prep, mode="phong", precision=precision)
    ndl = 1.0 / math.sqrt(1.13)
    cd = np.array([0.8, 0.3, 0.2])
    expected = 0.1 * cd + 0.7 * ndl * cd + 0.5 * ndl ** 32
    column = f.visibility[:, 7] == 0
    assert column.sum() >= 10  # rows 2..13 (world y 13.5 .. 2.5) lie inside the triangle
    np.testing.assert_allclose(f.color[column, 7], np.broadcast_to(expected, (int(column.sum()), 3)), atol=1e-4)
    # next to it the normal is a +-n0 of length 0.1 or more: clearly another colour
    assert np.abs(f.color[column, 6] - expected).max() > 0.05
    assert np.isfinite(f.color).all()


def test_degenerate_vertex_gets_ambient_only_in_gouraud(renderer):
    prep, f = _render(renderer, "degenerate_vertex", "gouraud", "fp32", 32)
    ref = reference.render(prep)
    assert np.isfinite(f.color).all()
    assert np.abs(f.color - ref.color).max() <= 1e-4


@pytest.mark.parametrize("precision", X.PRECISIONS)
def test_light_on_surface_is_finite_and_saturates(renderer, precision):
    # The catalogue's case puts the light on a vertex (1/d^2, c = 0) that no
    # visible face uses; here it sits on the vertex nearest the eye, k, which
    # shows. By hand: at k, d = 0 and L = N (the light is in the surface), so
    # N.L = 1 and R = N, R.V = N.V > 0; the intensity is unbounded, so every
    # channel saturates: diffuse 0.7 * Cd * inf gives red and blue 1, the
    # highlight 0.5 (N.V)^32 * Cs * inf gives green 1 too: colour (1, 1, 1).
    # Every other vertex q of the unit sphere sees the light behind its
    # tangent plane (N.L = (q.k - 1) / |k - q| = -|k - q| / 2 < 0 for radial N):
    # ambient only, ka Cd = 0.1 * (1, 0, 0.5). Gouraud then gives a pixel
    # b_k (1, 1, 1) + (1 - b_k) (0.1, 0, 0.05), b_k the pixel's weight of k
    # (0 on faces without k), clamped to [0, 1]; the weights are the reference's.
    prep = dataclasses.replace(X.case("light_on_surface").make(32), mode="gouraud")
    k = int(np.argmax(prep.positions[:, 2]))
    prep = dataclasses.replace(prep, point_position=prep.positions[k:k + 1].copy())
    f = renderer.render(prep, mode="gouraud", precision=precision)
    assert np.isfinite(f.color).all()
    ref = reference.render(prep)
    drawn = ref.triangle >= 0
    assert (f.visibility == ref.triangle).all()
    faces = prep.faces[np.searchsorted(prep.face_ids, ref.triangle[drawn])]
    bk = (ref.weights[drawn] * (faces == k)).sum(axis=1)
    assert (bk > 0.5).sum() > 20  # the saturated vertex really shows
    expected = np.clip(bk[:, None] * np.ones(3) + (1 - bk[:, None]) * np.array([0.1, 0.0, 0.05]), 0.0, 1.0)
    np.testing.assert_allclose(f.color[drawn], expected, atol=X.BOUNDS[precision])


@pytest.mark.parametrize("precision", X.PRECISIONS)
def test_intensity_zero_gives_the_ambient_term(renderer, precision):
    prep, f = _render(renderer, "intensity_0", "phong", precision)
    drawn = f.visibility >= 0
    # ka * I_ambient * Cd = 0.1 * (1, 0, 0.3)
    assert np.allclose(f.color[drawn], [0.1, 0.0, 0.03], atol=1e-3)


def test_nan_in_mesh_is_an_error_naming_object_and_vertex(tmp_path):
    (tmp_path / "m.obj").write_text("v 0 0 0\nv 1 0 0\nv nan 1 0\nf 1 2 3\n")
    (tmp_path / "s.toml").write_text('[[object]]\nmesh = "m.obj"\n')
    proc = subprocess.run([sys.executable, "-m", "polyshade", "render", str(tmp_path / "s.toml"),
                           "-o", str(tmp_path / "o.png")], capture_output=True, text=True)
    assert proc.returncode == 2
    assert "object[0]" in proc.stderr and "vertex 2" in proc.stderr
    assert "Traceback" not in proc.stderr


@pytest.mark.parametrize("value", ["nan", "inf", "-inf"])
def test_nan_or_inf_scene_value_is_an_error_naming_the_key(tmp_path, value):
    (tmp_path / "s.toml").write_text(f'[[object]]\nprimitive = "box"\n[object.material]\nks = {value}\n')
    proc = subprocess.run([sys.executable, "-m", "polyshade", "render", str(tmp_path / "s.toml"),
                           "-o", str(tmp_path / "o.png")], capture_output=True, text=True)
    assert proc.returncode == 2
    assert "object[0].material.ks" in proc.stderr and "finite" in proc.stderr


def test_overflowing_transform_is_an_error_naming_the_object(tmp_path):
    (tmp_path / "s.toml").write_text('[[object]]\nprimitive = "box"\nscale = 1e18\ntranslate = [1e18, 0, 0]\n')
    proc = subprocess.run([sys.executable, "-m", "polyshade", "render", str(tmp_path / "s.toml"),
                           "-o", str(tmp_path / "o.png")], capture_output=True, text=True)
    assert proc.returncode == 2
    assert "object[0]" in proc.stderr and "Traceback" not in proc.stderr


def test_overflowing_transform_names_the_vertex(tmp_path):
    (tmp_path / "s.toml").write_text('[[object]]\nprimitive = "box"\nscale = 1e18\ntranslate = [1e18, 0, 0]\n')
    proc = subprocess.run([sys.executable, "-m", "polyshade", "render", str(tmp_path / "s.toml"),
                           "-o", str(tmp_path / "o.png")], capture_output=True, text=True)
    assert proc.returncode == 2
    # each number is within the limit of 1e18 (docs/limits.md), but trimesh's unit box has corners at
    # x = +-0.5: 0.5e18 + 1e18 = 1.5e18 passes the world-space limit of 1e18; the message names that vertex
    assert "object[0]" in proc.stderr and "vertex" in proc.stderr and "Traceback" not in proc.stderr


def _one_triangle(w, h):
    # a triangle covering the upper-left half of the image in pixel coordinates
    v = [(0.0, h, 0.0), (0.0, 0.0, 0.0), (w, h, 0.0)]
    return X.build(v, [(0, 1, 2)], size=(w, h), eye=(w / 2, h / 2, 10), target=(w / 2, h / 2, 0),
                   ortho_height=float(h), near=1, far=20, normals=[(0, 0, 1)] * 3)


@pytest.mark.parametrize("w,h", [(1, 1), (1, 16384), (16384, 1), (13, 7), (65, 33), (9, 130)])
def test_image_sizes(renderer, w, h):
    prep = _one_triangle(w, h)
    f = renderer.render(prep, mode="gouraud")
    ref = reference.render(dataclasses.replace(prep, mode="gouraud"))
    assert f.color.shape == (h, w, 3)
    assert (f.visibility == ref.triangle).all()
    assert np.abs(f.color - ref.color).max() <= 1e-4


def test_16384_square_in_bands_with_bounded_memory(renderer):
    # 16384^2: the whole image would be 3 GiB of colour and 2 GiB of ids;
    # render_bands hands over one band at a time
    n = 16384
    prep = _one_triangle(n, n)
    rss0 = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss  # KiB
    rows = covered = 0
    bands = 0
    for y0, band in renderer.render_bands(prep, mode="flat"):
        h = band.color.shape[0]
        # column i is covered in row j when the centre (i + .5, j + .5) is left of the diagonal
        j = y0 + np.arange(h)[:, None]
        expect = np.arange(n)[None, :] + 0.5 < (n - (j + 0.5))
        assert ((band.visibility == 0) == expect).all(), y0
        covered += int(expect.sum())
        rows += h
        bands += 1
        del band
    assert rows == n and bands > 1
    growth_mib = (resource.getrusage(resource.RUSAGE_SELF).ru_maxrss - rss0) / 1024
    assert growth_mib < 2048, growth_mib  # a few bands' worth, never the 5 GiB whole
