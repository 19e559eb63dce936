"""The roofline micro-benchmark and the floors it implies (polyshade.science.roofline).

The figures themselves are the machine's and are not asserted; what is: the
shaders run and did the work (the module checks the copied data), the rates
are positive and finite, and the floor arithmetic matches a hand computation.
"""

from __future__ import annotations

import math

from polyshade.science import roofline
from polyshade.science.roofline import Roof, floor_ms, pass_work


def test_measure_gives_finite_positive_rates(renderer):
    roof = roofline.measure(renderer.ctx, repeats=1)
    for v in (roof.gflops, roof.copy_gbs, roof.read_gbs, roof.write_gbs):
        assert math.isfinite(v) and v > 0
    assert roof.gbs == max(roof.copy_gbs, roof.read_gbs, roof.write_gbs)


def test_floor_is_the_binding_limit():
    roof = Roof(gflops=10.0, copy_gbs=2.0, read_gbs=4.0, write_gbs=1.0)  # memory roof 4 GB/s
    # 1e9 flops at 10 GFLOP/s: 100 ms; 1e8 bytes at 4 GB/s: 25 ms -> 100 ms
    assert math.isclose(floor_ms(1e9, 1e8, roof), 100.0)
    # 1e8 flops: 10 ms; 2e8 bytes: 50 ms -> 50 ms
    assert math.isclose(floor_ms(1e8, 2e8, roof), 50.0)
    assert roof.best(Roof(5.0, 3.0, 1.0, 6.0)) == Roof(10.0, 3.0, 4.0, 6.0)


def test_pass_work_by_hand():
    # 100 x 100 pixels, 60 covered, 10 vertices, 4 faces, one directional and one point light
    w = pass_work("phong", vertices=10, faces=4, pixels=10_000, covered=60, n_dir=1, n_point=1)
    assert w["clear"] == (0.0, 80_000.0)  # 8 bytes a pixel written
    assert w["shade"][1] == 10_000 * (8 + 16)  # key read, float colour written
    light = roofline.LIGHT_FLOPS["directional"] + roofline.LIGHT_FLOPS["point"]
    assert w["shade"][0] == 60 * (roofline.INTERP_FLOPS["phong"] + light)
    assert w["raster"] == (60.0 * roofline.RASTER_FLOPS, 480.0)
    flat = pass_work("flat", vertices=10, faces=4, pixels=10_000, covered=60, n_dir=1, n_point=1)
    assert flat["shade"][0] == 0.0  # flat's colour is the facet's: nothing computed a pixel
    assert flat["facet"][0] == 4 * (roofline.FACET_FLOPS + light)  # lit once a facet
    # 16 bytes of indices and 48 of weights and box a face, a 32-byte clip position a vertex
    assert flat["facet"][1] == 4 * (16 + 48) + 10 * 32 == 576


def test_bench_roofline_prints_the_limits(tmp_path):
    import os
    import subprocess
    import sys

    r = subprocess.run([sys.executable, "-m", "polyshade", "bench", "--roofline", "--quick"], cwd=tmp_path,
                       capture_output=True, text=True, env=dict(os.environ, POLYSHADE_VALIDATION="1"), timeout=300)
    assert r.returncode == 0, r.stderr
    rows = {ln.split("|")[1].strip(): ln.split("|")[2].strip() for ln in r.stdout.splitlines() if ln.startswith("| ")}
    assert float(rows["fp32 FMA rate"].split()[0]) > 0 and float(rows["memory roof"].split()[0]) > 0
    assert list(tmp_path.iterdir()) == []  # nothing written
