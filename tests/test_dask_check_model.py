"""check-model on Dask: two workers load a user's lighting model from its files and give the rows of one process."""

from __future__ import annotations

import json
import os
import shutil
import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
CEL = ROOT / "examples" / "cel" / "cel.glsl"
CASES = ("--case", "scene:demo", "--case", "zero_area", "--case", "light_on_surface")


def _check_model(*args, cwd):
    env = dict(os.environ, POLYSHADE_VALIDATION="1")
    env.pop("POLYSHADE_SCHEDULER", None)
    return subprocess.run([sys.executable, "-m", "polyshade", "check-model", *args], capture_output=True, text=True,
                          env=env, cwd=cwd, timeout=300)


def test_two_workers_give_the_single_process_rows(tmp_path):
    # the model under another name, in a folder of its own: the workers can only find it by its paths
    shutil.copy(CEL, tmp_path / "toon.glsl")
    shutil.copy(CEL.with_suffix(".py"), tmp_path / "toon.py")
    common = ("toon.glsl", "--quick", *CASES, "--size", "16")
    one = _check_model(*common, "--json", cwd=tmp_path)
    two = _check_model(*common, "--json", "--workers", "2", cwd=tmp_path)
    assert one.returncode == 0, one.stderr[-2000:]
    assert two.returncode == 0, two.stderr[-2000:]
    assert "LocalCluster of 2 worker" in two.stderr
    a, b = json.loads(one.stdout), json.loads(two.stdout)
    # 3 cases x 3 modes (flat, gouraud, phong) x 3 precisions (fp64, fp32, fp16), in the same order
    assert len(a) == 27
    assert [(r["case"], r["mode"], r["precision"]) for r in b] == [(r["case"], r["mode"], r["precision"]) for r in a]
    keys = ("max_error", "rms_error", "gpu_nonfinite", "twin_nonfinite", "twin_negative", "coverage_mismatches", "ok")
    assert [[r[k] for k in keys] for r in b] == [[r[k] for k in keys] for r in a]
    assert all(r["ok"] for r in b) and any(r["max_error"] > 0 for r in b)


def test_a_wrong_twin_fails_on_the_workers_too_and_the_caller_writes_the_table(tmp_path):
    # the dark band 0.35 instead of 0.3 in the twin only: the workers must use this twin to see it
    shutil.copy(CEL, tmp_path / "toon.glsl")
    (tmp_path / "toon.py").write_text(CEL.with_suffix(".py").read_text().replace("band = 0.3 * lit", "band = 0.35 * lit"))
    proc = _check_model("toon.glsl", "--quick", "--case", "scene:demo", "--size", "16", "--mode", "phong",
                        "--precision", "fp64", "--workers", "2", "-o", "table.md", cwd=tmp_path)
    assert proc.returncode == 1, proc.stderr[-2000:]
    table = (tmp_path / "table.md").read_text()
    assert "| scene:demo | phong | fp64 |" in table and "**NO**" in table and "1 runs, 1 over" in table
