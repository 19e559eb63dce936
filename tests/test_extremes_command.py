"""``polyshade stability --quick`` as CI runs it: validation on, exit status 0, a table."""

from __future__ import annotations

import json
import os
import subprocess
import sys


def test_stability_quick_passes_with_validation(tmp_path):
    out = tmp_path / "stability.md"
    env = dict(os.environ, POLYSHADE_VALIDATION="1")
    proc = subprocess.run([sys.executable, "-m", "polyshade", "stability", "--quick", "--output", str(out)],
                          capture_output=True, text=True, env=env, timeout=600)
    assert proc.returncode == 0, proc.stdout[-3000:] + proc.stderr[-2000:]
    text = out.read_text()
    assert "llvmpipe" in text or "Mesa" in text
    assert "| coincident | flat | fp16 |" in text and "**NO**" not in text


def test_stability_json_and_failure_exit(tmp_path):
    env = dict(os.environ, POLYSHADE_VALIDATION="1")
    proc = subprocess.run([sys.executable, "-m", "polyshade", "stability", "--json", "--size", "12",
                           "--case", "coincident"], capture_output=True, text=True, env=env, timeout=600)
    assert proc.returncode == 0, proc.stderr[-2000:]
    rows = json.loads(proc.stdout)
    assert len(rows) == 9 and all(r["ok"] and r["nonfinite"] == 0 for r in rows)
    # a guard switched off makes a case fail: the command must say so with its exit status
    proc = subprocess.run([sys.executable, "-m", "polyshade", "stability", "--json", "--size", "12",
                           "--case", "huge_3e38", "--define", "POLYSHADE_DISABLE_GUARD_CENTROID_DIVIDE_FIRST=1"],
                          capture_output=True, text=True, env=env, timeout=600)
    assert proc.returncode == 1
