"""The measurement checked against what theory says, on real (small) sweeps, and the command itself."""

from __future__ import annotations

import json
import os
import subprocess
import sys

import numpy as np
import pytest

from polyshade.cli import tradeoff as T
from polyshade.scene.format import Camera, Image, Light, Object, Scene

SIZE = 64
LEVELS = range(5)


@pytest.fixture(scope="module")
def sweep(renderer):
    s = T.Sweep(renderer, frames=1, log=lambda *a: None)
    for setup in ("between", "vertex"):
        for level in LEVELS:
            for mode in T.MODES:
                s.measure("tessellation", surface="sphere", setup=setup, level=level, mode=mode, size=SIZE)
    return s


def pick(sweep, **kw):
    found = [r for r in sweep.results if all(r[k] == v for k, v in kw.items())]
    assert len(found) == 1, kw
    return found[0]


@pytest.mark.parametrize("mode", T.MODES)
@pytest.mark.parametrize("setup", ["between", "vertex"])
def test_error_falls_as_tessellation_rises(sweep, mode, setup):
    rmse = [pick(sweep, setup=setup, level=lv, mode=mode)["shading"]["rmse"] for lv in LEVELS]
    sil = [pick(sweep, setup=setup, level=lv, mode=mode)["silhouette"]["pixels"] for lv in LEVELS]
    assert all(b < a for a, b in zip(rmse, rmse[1:])), rmse
    assert all(b <= a for a, b in zip(sil, sil[1:])) and sil[-1] < sil[0] / 4, sil


@pytest.mark.parametrize("level", LEVELS[1:])
def test_phong_highlight_beats_gouraud_at_equal_tessellation(sweep, level):
    # between vertices, Gouraud can only interpolate dim vertex colours: its
    # peak falls short; on a vertex its peak is right, but the highlight is
    # smeared over the vertex's triangles, so the highlight's shape is lost
    g = pick(sweep, setup="between", level=level, mode="gouraud")["highlight"]
    p = pick(sweep, setup="between", level=level, mode="phong")["highlight"]
    assert abs(p["peak_error"]) < abs(g["peak_error"])
    assert p["area_lost"] <= g["area_lost"]
    gv = pick(sweep, setup="vertex", level=level, mode="gouraud")
    pv = pick(sweep, setup="vertex", level=level, mode="phong")
    def misplaced(h):  # the highlight area the render gets wrong, both ways
        return h["area_lost"] + h["area_gained"]

    assert misplaced(pv["highlight"]) <= misplaced(gv["highlight"])
    assert pv["shading"]["rmse"] < gv["shading"]["rmse"]


def test_silhouette_does_not_depend_on_the_mode(sweep):
    for level in LEVELS:
        px = {pick(sweep, setup="between", level=level, mode=m)["silhouette"]["pixels"] for m in T.MODES}
        assert len(px) == 1


@pytest.mark.parametrize("mode", T.MODES)
def test_precision_orders_the_shading_term(renderer, mode):
    s = T.Sweep(renderer, frames=1, log=lambda *a: None)
    e = {}
    for p in ("fp16", "fp32", "fp64"):
        r = s.measure("precision", surface="sphere", setup="between", level=3, mode=mode, size=48, precision=p)
        e[p] = r["vs_reference"]["rmse"]
        assert r["vs_reference"]["pixels"] > 500
    assert e["fp64"] <= e["fp32"] <= e["fp16"], e
    assert e["fp64"] < 1e-6 and e["fp32"] < 1e-5 and e["fp16"] < 1e-2


def test_orthographic_directional_faceted_modes_agree(renderer):
    # N, L and V constant over each facet: every mode evaluates the same colour on it
    scene = Scene(image=Image(width=64, height=64), camera=Camera(type="orthographic", eye=(0.3, 0.4, 3.0), height=2.6),
                  lights=[Light(type="directional", direction=(-0.4, -0.6, -1.0))],
                  objects=[Object(primitive="icosphere", params={"subdivisions": 1}, normals="facet")])
    for precision, tol in (("fp64", 1e-9), ("fp32", 2e-5)):
        # fp32: flat lights the centroid, Gouraud the corners, Phong the pixel: the same
        # value reached by different roundings, a few dozen ulps apart
        frames = {m: renderer.render(scene, mode=m, precision=precision) for m in T.MODES}
        for m in ("gouraud", "phong"):
            assert (frames[m].visibility == frames["flat"].visibility).all()
            np.testing.assert_allclose(frames[m].color, frames["flat"].color, atol=tol, err_msg=f"{m} {precision}")
    assert len(np.unique(frames["flat"].color.reshape(-1, 3), axis=0)) > 10  # many facets, many colours


def test_scanline_agrees_with_barycentric_within_drift(renderer):
    status = T.scanline_status(renderer)
    if status is not None and "raises" in status:
        pytest.skip(f"raster = 'scanline' is {status}")
    assert status is None, status  # the setting must not be silently ignored
    scene = T.build_scene("sphere", 3, "point_near", 64)
    for mode in T.MODES:
        for interp in ("perspective", "screen"):
            a = renderer.render(scene, mode=mode, interpolation=interp, raster="scanline")
            b = renderer.render(scene, mode=mode, interpolation=interp)
            assert (a.visibility == b.visibility).all()
            # an fp32 incremental walk over spans of < 64 px drifts by a few ulps a step
            drift = float(np.abs(a.color - b.color).max())
            assert drift < 1e-4, (mode, interp, drift)


def test_scanline_status_reports_a_raising_renderer():
    class Raises:
        def render(self, scene, **kw):
            if kw.get("raster") == "scanline":
                raise NotImplementedError("no scanline path yet")
            raise AssertionError("not reached")

    assert T.scanline_status(Raises()).startswith("not available: the renderer raises NotImplementedError")

    class Ignores:
        def render(self, scene, **kw):
            from polyshade.render.frame import Frame

            return Frame(color=np.zeros((2, 2, 3), np.float32), visibility=np.zeros((2, 2), np.int64),
                         timings={"shade": 1.0})

    assert "ignored" in T.scanline_status(Ignores())


def test_pareto_front():
    pts = [(1.0, 5.0), (2.0, 3.0), (2.5, 4.0), (3.0, 1.0), (0.5, 9.0)]
    assert sorted(T.pareto_front(pts)) == [0, 1, 3, 4]


def _point(block, mode, level, facets, ms, rmse, setup="between", surface="sphere", **options):
    """A record as Sweep.measure writes it, with only what the plot and its sentences read."""
    return {"block": block, "surface": surface, "setup": setup, "mode": mode, "level": level, "facets": facets,
            "size": 256, "samples": 1, "precision": "fp32", "arithmetic": "exact", "interpolation": "perspective",
            "raster": "barycentric", **options, "gpu_ms": ms, "shading": {"rmse": rmse}}


# hand-made points (GPU ms, RMSE) on the sphere, light between; the front worked out by hand below
T1 = _point("tessellation", "flat", 0, 20, 1.0, 0.10)
F1 = _point("arithmetic", "flat", 1, 80, 1.5, 0.06, arithmetic="fast")  # beats T2 on time, T1 on error: on it
T2 = _point("tessellation", "flat", 1, 80, 2.0, 0.05)
T3 = _point("tessellation", "phong", 0, 20, 3.0, 0.01)
F2 = _point("arithmetic", "phong", 0, 20, 3.5, 0.012, arithmetic="fast")  # slower and worse than T3: off it
T4 = _point("tessellation", "flat", 2, 320, 4.0, 0.02)  # slower and worse than T3: off it
F3 = _point("arithmetic", "phong", 1, 80, 4.5, 0.003, arithmetic="fast")  # the fastest under 1/255 = 0.0039
P1 = _point("interpolants", "phong", 1, 80, 5.0, 0.002, interpolants="planes")
T5 = _point("tessellation", "phong", 1, 80, 6.0, 0.001)
# not on the sphere's panel under the light between: another light, another surface
ELSEWHERE = [_point("arithmetic", "flat", 1, 80, 0.2, 1e-4, setup="point_near", arithmetic="fast"),
             _point("tessellation", "phong", 1, 80, 0.1, 1e-5, surface="torus")]
# the arithmetic block's exact renders repeat T3 and T5 (timed beside the fast ones, not drawn):
# 1.5 / 3.0 and 3.3 / 6.0, median (of two, the upper) 0.55
EXACT = [_point("arithmetic", "phong", 0, 20, 1.5, 0.01), _point("arithmetic", "phong", 1, 80, 3.3, 0.001)]
POINTS = [T4, F2, P1, T1, F3, T5, T2, F1, T3, *ELSEWHERE, *EXACT]


def test_the_pareto_front_takes_fast_arithmetic_too():
    assert T.front_candidates(POINTS, "sphere") == [T4, F2, P1, T1, F3, T5, T2, F1, T3]
    front = T.front_of(POINTS, "sphere")
    assert front == [T1, F1, T2, T3, F3, P1, T5]  # fastest first
    assert F1 in front and F3 in front and F2 not in front
    # the front is one across the modes: on a panel of Phong points alone T3 P1 T5 and F3 are it
    assert T.front_of([T3, F2, F3, P1, T5], "sphere") == [T3, F3, P1, T5]


def test_the_report_names_the_front_it_draws():
    fastest, front, timing = T._front_sentences(POINTS)
    assert "of the 9 the Pareto plot draws, is Phong with fast arithmetic on 80 facets, 4.50 ms (RMSE 0.00300)" in fastest
    names = ["flat on 20 facets, 1.00 ms", "flat with fast arithmetic on 80 facets, 1.50 ms",
             "flat on 80 facets, 2.00 ms", "Phong on 20 facets, 3.00 ms", "Phong with fast arithmetic on 80 facets, 4.50 ms",
             "Phong with plane equations on 80 facets, 5.00 ms", "Phong on 80 facets, 6.00 ms"]
    at = [front.index(n) for n in names]
    assert at == sorted(at), front
    assert "3.50 ms" not in front and "4.00 ms" not in front  # F2 and T4, off the front
    assert "(7 points, 2 with fast arithmetic, 1 with plane equations)" in front
    assert "a median 0.55 times the tessellation block's GPU time for the same 2 configurations" in timing
    # with no fast point under 1/255 the fastest there is the plane-equation point
    assert "is Phong with plane equations on 80 facets, 5.00 ms" in T._front_sentences([p for p in POINTS if p is not F3])[0]


def test_pareto_plot_draws_the_hand_made_points():
    png = T.pareto_plot({"results": POINTS})
    assert png[:8] == b"\x89PNG\r\n\x1a\n" and len(png) > 10000


def test_quick_sweep_command(tmp_path):
    env = dict(os.environ, POLYSHADE_VALIDATION="1")
    cmd = [sys.executable, "-m", "polyshade", "tradeoff", "--quick", "-o", str(tmp_path)]
    proc = subprocess.run(cmd, env=env, capture_output=True, text=True, timeout=300)
    assert proc.returncode == 0, proc.stderr[-2000:]
    data = json.loads((tmp_path / "tradeoff.json").read_text())
    meta, res = data["meta"], data["results"]
    assert meta["quick"] and "Mesa" in meta["driver"] and meta["machine"]
    blocks = {r["block"] for r in res}
    assert {"tessellation", "precision", "interpolation", "supersampling", "resolution", "interpolants"} <= blocks
    assert ("raster" in blocks) == (meta["raster_scanline"] == "available")
    for r in res:
        assert r["shading"]["rmse"] > 0 and r["gpu_ms"] > 0 and r["wall_ms"] > 0
        assert set(r["passes_ms"]) and r["bytes"]["uploaded"] > 0
        assert r["silhouette"]["pixels"] >= 0 and r["highlight"]["truth_peak"] > 0
        assert r["work"]["pixels_covered"] > 0
    for name in ("tradeoff.md", "tradeoff_pareto.png", "compare_sphere.png"):
        assert (tmp_path / name).stat().st_size > 1000
    assert "1/255" in (tmp_path / "tradeoff.md").read_text()
    # a second run refuses to overwrite
    again = subprocess.run(cmd, env=env, capture_output=True, text=True, timeout=120)
    assert again.returncode == 2 and "exists" in again.stderr and again.stderr.count("\n") == 1
