"""interpolants = "planes": plane equations of the interpolants, set up once a triangle.

The payload pass turns a triangle's weight rows and corner values into
plane equations (glsl/shade/planes.glsl) and the shade pass evaluates them:
the same function of the pixel, rounded differently. So the images are held
to the float64 reference (polyshade.science.reference) within a bound
derived below, must differ from the default weights' images somewhere (the
option really ran), must leave the default untouched, and must stay finite
and in range on the stability catalogue's slivers, huge and tiny triangles.

The bound for Gouraud, float32 (2^-24 the unit roundoff u): the origin of
a triangle's planes is the centre of its box, so over the pixels it covers
each term of C + Cx dx + Cy dy is at most the colour's variation across the
box, at most 2 (colours in [0, 1]). The coefficients are rounded once from
float64 (3 terms of at most 2: 6u), the evaluation adds two products (6u),
and the weights' path the planes are made from (rows in float32, three dot
products and a division, then C0 + b1 D1 + b2 D2 with terms at most 1) is
within 16u of exact; plus the reference's float32 vertex colours (u):
29u < 32u = 1.9e-6. For Phong the same interpolation error reaches the
normal and the position, and the lighting amplifies it by up to the
specular term's derivative: held to the bound the weights' path is held to
in float32 (polyshade.science.extremes.BOUNDS, 1e-4, docs/stability.md).
"""

from __future__ import annotations

import dataclasses
import subprocess
import sys
import textwrap

import numpy as np
import pytest

from polyshade import Renderer
from polyshade.render.plan import make_plan
from polyshade.scene.prepare import prepare
from polyshade.science import extremes as X
from polyshade.science import reference
from test_render_vs_reference import ground_through_near_plane, overlapping_objects

GOURAUD_BOUND = 32 * 2.0 ** -24


@pytest.fixture(scope="module")
def r():
    with Renderer(validation=True) as renderer:
        yield renderer


def sphere():
    return X.sphere_scene(48, points=(((2.5, 0.2, -0.5), (0.9, 0.8, 0.7), (1.0, 0.1, 0.05)),),
                          directional=(((0.3, -0.2, 1.0), (0.6, 0.6, 0.6)),))


def bound(mode):
    return GOURAUD_BOUND if mode == "gouraud" else X.BOUNDS["fp32"]


@pytest.mark.parametrize("interpolation", ["perspective", "screen"])
@pytest.mark.parametrize("mode", ["gouraud", "phong"])
def test_planes_within_bound_of_reference_and_not_the_weights(r, tmp_path, mode, interpolation):
    # the sphere, and a floor through the near plane: clipped triangles, whose fan pieces
    # (screen interpolation) get planes of their own
    scenes = [dataclasses.replace(sphere(), mode=mode, interpolation=interpolation),
              prepare(ground_through_near_plane(tmp_path).replace(mode=mode, interpolation=interpolation))]
    differs = 0
    for prep in scenes:
        assert make_plan(prep, payload=None).planes is False  # the default: weights
        planes_plan = make_plan(dataclasses.replace(prep, interpolants="planes"))
        assert planes_plan.planes and planes_plan.payload and planes_plan.defines["PLANES"] == 1
        a = r.render(prep, interpolants="planes")
        b = r.render(prep)
        assert "payload" in a.timings
        ref = reference.render(prep)
        mx, _, nonfinite, mismatches = X.compare(a.color, a.visibility, ref)
        assert nonfinite == 0 and mismatches == 0, (nonfinite, mismatches)
        assert mx <= bound(mode), mx
        assert np.array_equal(a.visibility, b.visibility)  # the planes change shading, never coverage
        assert (a.visibility >= 0).sum() >= 500
        differs += a.color.tobytes() != b.color.tobytes()
    assert differs >= 1  # rounded differently: the option really ran


def test_near_clipped_fans_have_planes_of_their_own(r, tmp_path):
    # screen interpolation: a clipped triangle's fan pieces are affine pieces of their own;
    # evaluating the triangle's first piece's planes on them would be far off the reference
    prep = prepare(ground_through_near_plane(tmp_path).replace(mode="gouraud", interpolation="screen"))
    backend = r.upload(prep, interpolants="planes")
    frame = r.render(prep, interpolants="planes")
    counters = backend.chunk_list[0].buffers["counters"]
    assert int(counters.array(np.uint32, 1, 8)[0]) >= 1  # Counters.fan_count: fan pieces were made
    fans = frame.visibility >= 0
    ref = reference.render(prep)
    mx, _, nonfinite, mismatches = X.compare(frame.color, frame.visibility, ref)
    assert fans.sum() > 1000 and nonfinite == 0 and mismatches == 0 and mx <= GOURAUD_BOUND, mx


@pytest.mark.parametrize("interpolation", ["perspective", "screen"])
def test_planes_in_chunks_and_bands(r, tmp_path, interpolation):
    # every chunk of faces has its planes' buffers, every band its payload pass over its lists
    scene = overlapping_objects(tmp_path).replace(mode="gouraud", interpolation=interpolation)
    prep = prepare(scene)
    nf = len(prep.faces)
    frame = r.render(prep, interpolants="planes", max_chunk_faces=-(-nf // 3), max_band_rows=29)
    assert frame.chunks == 3 and frame.bands >= 3
    whole = r.render(prep, interpolants="planes")
    assert np.array_equal(frame.visibility, whole.visibility)
    mx, _, nonfinite, mismatches = X.compare(frame.color, frame.visibility, reference.render(prep))
    assert nonfinite == 0 and mismatches == 0 and mx <= GOURAUD_BOUND, mx


@pytest.mark.parametrize("precision", ["fp16", "fp64"])
def test_planes_in_other_precisions(r, precision):
    for mode in ("gouraud", "phong"):
        prep = dataclasses.replace(sphere(), mode=mode, precision=precision)
        a = r.render(prep, interpolants="planes")
        mx, _, nonfinite, mismatches = X.compare(a.color, a.visibility, reference.render(prep))
        assert nonfinite == 0 and mismatches == 0 and mx <= X.BOUNDS[precision], (mode, mx)


def test_weights_unchanged(r):
    # the default and interpolants = "weights" are the code the payload tests compare
    # against the gathers from the corners: the same bytes
    with Renderer(validation=True, shader_defines={"POLYSHADE_PAYLOAD": 0}) as off:
        for mode in ("gouraud", "phong"):
            prep = dataclasses.replace(sphere(), mode=mode, width=64, height=64)
            a = r.render(prep, interpolants="weights")
            b = off.render(prep)
            assert a.color.tobytes() == b.color.tobytes()
            assert not r.upload(prep, interpolants="weights").plan.planes


EXTREMES = ["needles_slivers", "zero_area", "subpixel", "huge_1e7", "huge_3e38", "offset_1e7", "tiny_1e-20",
            "w_near_zero", "near_plane_crossing", "inside_mesh_two_sided", "cancelling_normals",
            "degenerate_vertex", "light_on_surface"]


@pytest.mark.parametrize("interpolation", ["perspective", "screen"])
@pytest.mark.parametrize("mode", ["gouraud", "phong"])
def test_extremes_finite_and_in_range(r, mode, interpolation):
    # slivers 1/1000 px wide, degenerate triangles, vertices at 3e38, a vertex 1e-12 in front
    # of the eye: planes of such triangles must not produce NaN or Inf, and each case is held
    # to the bound the catalogue holds the weights' path to
    worst = []
    for name in EXTREMES:
        c = X.case(name)
        prep = dataclasses.replace(c.make(32), mode=mode, interpolation=interpolation)
        frame = r.render(prep, interpolants="planes")
        assert np.isfinite(frame.color).all(), name
        assert frame.color.min() >= 0.0 and frame.color.max() <= 1.0, name
        mx, _, nonfinite, mismatches = X.compare(frame.color, frame.visibility, reference.render(prep))
        assert nonfinite == 0 and mismatches == 0, (name, nonfinite, mismatches)
        if mx > c.bound("fp32"):
            worst.append((name, mx, c.bound("fp32")))
    assert not worst, worst


def run_cli(*args):
    return subprocess.run([sys.executable, "-m", "polyshade", *args], capture_output=True, text=True, timeout=300,
                          env={**__import__("os").environ, "POLYSHADE_VALIDATION": "1"})


def test_bad_value_is_one_line_exit_2(tmp_path):
    scene = tmp_path / "s.toml"
    scene.write_text(textwrap.dedent("""
        [image]
        width = 16
        height = 16
        [render]
        mode = "gouraud"
        interpolants = "triangles"
        [[object]]
        primitive = "icosphere"
    """))
    for args in (("render", str(scene), "-o", str(tmp_path / "a.png")),
                 ("render", str(scene), "-o", str(tmp_path / "b.png"),
                  "--interpolants", "bogus")):
        if "--interpolants" in args:  # the command line's value, on a file whose own is valid
            scene.write_text(scene.read_text().replace('"triangles"', '"planes"'))
        res = run_cli(*args)
        assert res.returncode == 2, (res.returncode, res.stderr)
        lines = res.stderr.strip().splitlines()
        assert len(lines) == 1 and "interpolants" in lines[0] and "Traceback" not in res.stderr, res.stderr
        assert ("triangles" if "--interpolants" not in args else "bogus") in lines[0]


def test_render_cli_planes(tmp_path):
    scene = tmp_path / "s.toml"
    scene.write_text(textwrap.dedent("""
        [image]
        width = 24
        height = 24
        [render]
        mode = "phong"
        [[light]]
        type = "directional"
        direction = [0.0, 0.0, -1.0]
        [[object]]
        primitive = "icosphere"
    """))
    a, b = tmp_path / "a.npy", tmp_path / "b.npy"
    for out, extra in ((a, ("--interpolants", "planes")), (b, ())):
        res = run_cli("render", str(scene), "-o", str(out.with_suffix(".png")), "--raw", str(out), *extra)
        assert res.returncode == 0, res.stderr
    ca, cb = np.load(a), np.load(b)
    assert np.abs(ca - cb).max() <= X.BOUNDS["fp32"] and (ca != cb).any()


def test_tradeoff_has_an_interpolants_axis():
    from polyshade.cli import tradeoff as T

    _, runs = T.plan(quick=True, scanline_ok=False)
    block = [cfg for b, cfg in runs if b == "interpolants"]
    assert block and {c["mode"] for c in block} == {"gouraud", "phong"}  # flat interpolates nothing
    assert all(c["interpolants"] == "planes" for c in block)
    assert T.Sweep._settings({**T.CENTRAL, **block[0]})["interpolants"] == "planes"
    assert "interpolants" not in T.Sweep._settings({**T.CENTRAL, "mode": "phong"})
    # the sentence compares the block with the precision block's fp32 point of the same mesh
    rec = {"setup": "between", "level": 2, "facets": 320, "size": 48, "mode": "gouraud",
           "passes_ms": {"shade": 1.0, "payload": 0.25}}
    res = [{**rec, "block": "interpolants", "vs_reference": {"rmse": 2e-8, "max": 1e-7}},
           {**rec, "block": "precision", "precision": "fp32", "passes_ms": {"shade": 2.0},
            "vs_reference": {"rmse": 3e-8, "max": 2e-7}}]
    (sentence,) = T._interpolants_sentence(res)
    assert "320-facet" in sentence and "Gouraud 2.00e-08 against 3.00e-08" in sentence
    assert "1.25 against 2.00 ms" in sentence


def test_memory_estimate_counts_the_planes():
    from polyshade.scene import limits

    # 1000 triangles on 100 pixels: the default payload is made for at most 100 / 32 = 3 of them
    # (192 bytes each); the planes' for all 1000, at most nine float64 rows (288 bytes) each
    weights = limits.check_memory("s", 1000, 0, 100)
    planes = limits.check_memory("s", 1000, 0, 100, planes=True)
    assert planes - weights == 1000 * 9 * 32 - 3 * 192
