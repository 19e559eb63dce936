"""``polyshade soak``: a short run passes, and a mismatch, memory growth or descriptor growth fails it."""

from __future__ import annotations

import json
import os
import subprocess
import sys

from polyshade.cli import main as cli
from polyshade.cli import soak


def test_short_soak_passes_and_reports(tmp_path):
    out = tmp_path / "soak.json"
    r = subprocess.run([sys.executable, "-m", "polyshade", "soak", "--cases", "6", "--frames", "40",
                        "--validation", "--quiet", "--json", str(out)],
                       capture_output=True, text=True, timeout=600, env=dict(os.environ))
    assert r.returncode == 0, r.stdout + r.stderr
    figures = json.loads(out.read_text())
    assert figures["frames"] >= 40 and figures["rounds"] >= 3 and figures["cases"] == 6
    assert figures["mismatches"] == 0 and figures["errors"] == 0 and figures["problems"] == []
    objects = figures["vulkan_objects"]
    assert objects["made"] == objects["destroyed"] > 0 and objects["alive_at_end"] == 0
    assert figures["fds"]["end"] > 0 and figures["rss_mib"]["end"] > 0
    assert "mismatches 0" in r.stdout
    # the mix rotates: the six cases differ in source, mode and size
    names = [name for name, _, _ in soak.cases()[:6]]
    assert len({n.split()[0] for n in names}) == 6 and len({n.split()[1] for n in names}) == 3
    assert len({n.split()[2] for n in names}) == 3


def test_a_frame_that_differs_fails_the_soak(monkeypatch, capsys):
    calls = []
    real = soak.digest

    def drifting(frame):  # the third render of every case comes out different
        calls.append(1)
        return real(frame) + ("x" if len(calls) % 3 == 0 else "")

    monkeypatch.setattr(soak, "digest", drifting)
    status = cli.main(["soak", "--cases", "2", "--frames", "6", "--validation", "--quiet"])
    out = capsys.readouterr().out
    assert status == 1
    assert "mismatch:" in out and "mismatches 0" not in out


def test_growing_memory_and_descriptors_fail_the_soak(monkeypatch, capsys):
    rss, fds = [100.0], [10]

    def growing_rss():
        rss[0] += 30.0  # MiB a round: past the 64 MiB slack within three rounds after the warm-up
        return rss[0]

    def growing_fds():
        fds[0] += 2
        return fds[0]

    monkeypatch.setattr(soak, "rss_mib", growing_rss)
    monkeypatch.setattr(soak, "open_fds", growing_fds)
    status = cli.main(["soak", "--cases", "1", "--frames", "24", "--validation", "--quiet"])
    out = capsys.readouterr().out
    assert status == 1
    assert "problem: RSS grew" in out and "problem: open file descriptors grew" in out
    assert "mismatches 0, errors 0" in out  # the frames themselves were fine
