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
