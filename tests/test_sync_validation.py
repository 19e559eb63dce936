"""Synchronization validation: renders are clean, and a missing barrier is reported.

``POLYSHADE_VALIDATION=sync`` makes Context chain VkValidationFeaturesEXT
with VK_VALIDATION_FEATURE_ENABLE_SYNCHRONIZATION_VALIDATION_EXT into the
instance. Each check runs in a subprocess, so that the layer setting cannot
leak into the session's Renderer.
"""

from __future__ import annotations

import os
import subprocess
import sys
import textwrap

RENDERS = textwrap.dedent("""
    from polyshade.render.renderer import Renderer
    from polyshade.science import extremes as X
    r = Renderer()
    assert r.ctx.validation
    for name in ("near_plane_crossing", "subpixel", "huge_1e5"):
        for mode in ("flat", "gouraud", "phong"):
            for precision in ("fp16", "fp32", "fp64"):
                r.render(X.case(name).make(24), mode=mode, precision=precision)
    # a banded image: several recordings, one after the other
    for _y0, _band in r.render_bands(X.case("subpixel").make(24), max_band_rows=8, mode="phong"):
        pass
    r.close()
    print("clean")
""")

MISSING_BARRIER = textwrap.dedent("""
    from polyshade.gpu.commands import Recording
    from polyshade.gpu.memory import Buffer
    from polyshade.render.renderer import Renderer
    r = Renderer()
    buf = Buffer(r.ctx, 4096, name="scratch")
    rec = Recording(r.ctx, r.pool)
    rec.begin()
    rec.fill(buf, 1)
    rec.fill(buf, 2)  # write after write, no barrier between
    rec.end()
    rec.submit()
    print("MESSAGES", len(r.ctx.messages))
    print("\\n".join(r.ctx.messages))
    rec.destroy(); buf.destroy(); r.close()
""")


def _run(code):
    env = dict(os.environ, POLYSHADE_VALIDATION="sync")
    return subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, env=env, timeout=300)


def test_renders_are_clean_under_sync_validation():
    proc = _run(RENDERS)
    assert proc.returncode == 0, proc.stderr[-3000:]
    assert "clean" in proc.stdout


def test_a_missing_barrier_is_reported():
    proc = _run(MISSING_BARRIER)
    assert proc.returncode == 0, proc.stderr[-3000:]
    assert "SYNC-HAZARD-WRITE-AFTER-WRITE" in proc.stdout, proc.stdout[-3000:]


def test_reference_comparisons_are_clean_under_sync_validation(tmp_path):
    """The suite's own image comparisons (every mode and interpolation on 13
    scenes, with clipping, culling, mirrors, several objects) run again, in a
    pytest of their own, with synchronization validation on: a hazard fails
    a render there, so the inner run would fail."""
    env = dict(os.environ, POLYSHADE_VALIDATION="sync")
    here = os.path.dirname(os.path.abspath(__file__))
    proc = subprocess.run([sys.executable, "-m", "pytest", "-q", "-p", "no:cacheprovider",
                           os.path.join(here, "test_render_vs_reference.py"), os.path.join(here, "test_raster_rules.py")],
                          capture_output=True, text=True, env=env, timeout=900, cwd=tmp_path)
    assert proc.returncode == 0, proc.stdout[-3000:]
    assert " passed" in proc.stdout and "failed" not in proc.stdout.splitlines()[-1]
