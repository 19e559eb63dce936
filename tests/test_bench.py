"""``polyshade bench``: the quick run prints every expected row and writes only its own section.

No timing is asserted: the machine's speed swings and CI runners differ.
"""

from __future__ import annotations

import os
import re
import subprocess
import sys

from polyshade.cli.bench import BACKENDS, MODES, QUICK_SCENES


def bench(*args, cwd):
    env = dict(os.environ, POLYSHADE_VALIDATION="1")
    return subprocess.run([sys.executable, "-m", "polyshade", "bench", "--quick", *args], cwd=cwd,
                          capture_output=True, text=True, env=env, timeout=300)


def table_rows(text: str, first_header: str, columns: int) -> list[list[str]]:
    """Data rows of the Markdown table whose header starts with ``first_header``."""
    lines = text.splitlines()
    start = next(i for i, ln in enumerate(lines) if ln.startswith(f"| {first_header} |"))
    rows = []
    for ln in lines[start + 2 :]:
        if not ln.startswith("|"):
            break
        cells = [c.strip() for c in ln.strip("|").split("|")]
        assert len(cells) == columns, ln
        rows.append(cells)
    return rows


def test_quick_bench_prints_every_row(tmp_path):
    r = bench("--data", str(tmp_path / "data"), cwd=tmp_path)
    assert r.returncode == 0, r.stderr
    every = table_rows(r.stdout.split("## every row", 1)[1], "scene", 13)
    got = {(row[0], row[2], row[3], row[4]) for row in every}
    want = {(s, "96²", m, b) for s in QUICK_SCENES for m in MODES for b in BACKENDS}
    assert got == want
    for row in every:
        gpu, wall = float(row[5]), float(row[6])
        assert gpu > 0 and wall > 0
        assert re.fullmatch(r"\w+ \d+\.\d\d(, \w+ \d+\.\d\d)*", row[9])  # GPU ms per pass
        if row[4] == "graphics":
            assert [p.split()[0] for p in row[9].split(", ")] == ["clear", "draw", "copy"]
        else:
            assert [p.split()[0] for p in row[9].split(", ")] == ["clear", "vertex", "facet", "raster", "shade"]
        assert all(float(p.split()[1]) >= 0 for p in row[9].split(", "))
        assert row[12] == "1"  # chunks: every quick scene fits one set of buffers
    # the 8-bit output of every compute row, its host time split into driver, Python and copy
    eight = table_rows(r.stdout.split("## 8-bit output", 1)[1], "scene", 14)
    assert {(row[0], row[3]) for row in eight} == {(s, m) for s in QUICK_SCENES for m in MODES}
    for row in eight:
        # Python and copy are measured inside the wall time, after and around the submit
        python, copy = float(row[11]), float(row[12])
        assert python >= 0 and copy >= 0 and float(row[8]) >= python + copy - 0.02
    ratios = table_rows(r.stdout, "scene", 11)
    assert {(row[0], row[3]) for row in ratios} == {(s, m) for s in QUICK_SCENES for m in MODES}
    for row in ratios:
        # the ratio is of the unrounded medians; the table prints each time to
        # 0.01 ms, so a ratio recomputed from the printed times can be off by
        # ratio * (0.005/compute + 0.005/graphics), plus the ratio's own 0.005
        compute, graphics, ratio = float(row[4]), float(row[5]), float(row[6])
        slack = ratio * (0.005 / compute + 0.005 / graphics) + 0.005 + 1e-9
        assert abs(ratio - graphics / compute) <= slack * 1.01
        assert row[10] != "-"  # the reference is timed at the quick size
    # the quick run writes nothing by default (the committed results stay)
    assert not (tmp_path / "docs").exists()
    assert sorted(p.name for p in (tmp_path / "data").iterdir()) == ["rock_small.ply", "soup200.ply"]


def test_bench_writes_its_section_and_plots(tmp_path):
    doc = tmp_path / "benchmarks.md"
    doc.write_text("# polyshade benchmarks\n\n<!-- bench:frame -->\nother table\n<!-- /bench:frame -->\n")
    r = bench("--scenes", "ico4", "fullscreen", "--modes", "phong", "--out", str(doc), "--data", str(tmp_path),
              cwd=tmp_path)
    assert r.returncode == 0, r.stderr
    text = doc.read_text()
    assert "<!-- bench:frame -->\nother table\n<!-- /bench:frame -->" in text
    assert "<!-- bench:bench -->" in text and "<!-- /bench:bench -->" in text
    assert "Machine:" in text and "Mesa" in text  # machine and driver version
    for name in ("benchmarks_triangles.png", "benchmarks_pixels.png"):
        assert (tmp_path / name).read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
        assert f"({name})" in text


def test_bad_arguments_are_one_line_errors(tmp_path):
    r = bench("--scenes", "teapot", cwd=tmp_path)
    assert r.returncode == 2 and "teapot" in r.stderr and "Traceback" not in r.stderr


def test_bench_times_a_users_scene_file(tmp_path):
    """A scene file of one's own, in both backends, at its own size (40 x 30), writing nothing unasked."""
    import subprocess
    import sys

    (tmp_path / "mine.toml").write_text('[image]\nwidth = 40\nheight = 30\n[[object]]\nprimitive = "torus"\n')
    proc = subprocess.run([sys.executable, "-m", "polyshade", "bench", "mine.toml", "--frames", "1", "--warmup", "0",
                           "--modes", "gouraud", "--quiet"], capture_output=True, text=True, cwd=tmp_path, timeout=600)
    assert proc.returncode == 0, proc.stderr
    rows = [line for line in proc.stdout.splitlines() if line.startswith("| mine.toml | 1024 | 40x30 | gouraud")]
    assert len(rows) == 4  # the ratio row, one row per backend, and the 8-bit output row
    assert sorted(p.name for p in tmp_path.iterdir()) == ["mine.toml"]
    bad = subprocess.run([sys.executable, "-m", "polyshade", "bench", "missing.toml"], capture_output=True, text=True,
                         cwd=tmp_path, timeout=120)
    assert bad.returncode == 2 and "scene file not found" in bad.stderr
