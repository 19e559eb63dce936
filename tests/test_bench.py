"""``polyshade bench``: the quick run prints every expected row of every peer (compute, lavapipe's
graphics pipeline, OpenGL on llvmpipe), passes its image check, measures the roofline, and writes
only its own section, through polyshade.files.publish.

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
        elif row[4] == "opengl":
            assert [p.split()[0] for p in row[9].split(", ")] == ["draw", "read"]
        else:
            # the payload pass runs for Gouraud and Phong where the image has 32 or more pixels a
            # triangle (README, "The frame"): 96 x 96 = 9216 pixels, so at most 288 triangles
            payload = row[3] != "flat" and 32 * int(row[1]) <= 96 * 96
            want = ["clear", "vertex", "facet", "raster", *(["payload"] if payload else []), "shade"]
            names = [p.split()[0] for p in row[9].split(", ")]
            # lit Phong and Gouraud may list their shade tiles first (glsl/shade/occupancy.comp): in
            # the frames whose recording holds the list, the first at least
            if row[3] in ("phong", "gouraud") and "occupancy" in names:
                assert names.index("occupancy") == len(names) - 2
                names.remove("occupancy")
            assert names == want
        assert all(float(p.split()[1]) >= 0 for p in row[9].split(", "))
        assert row[12] == "1"  # chunks: every quick scene fits one set of buffers
    # the 8-bit output of every compute row, its host time split into driver, Python and copy
    eight = table_rows(r.stdout.split("## 8-bit output", 1)[1], "scene", 14)
    assert {(row[0], row[3]) for row in eight} == {(s, m) for s in QUICK_SCENES for m in MODES}
    for row in eight:
        # Python and copy are measured inside the wall time, after and around the submit
        python, copy = float(row[11]), float(row[12])
        assert python >= 0 and copy >= 0 and float(row[8]) >= python + copy - 0.02
    header = next(ln for ln in r.stdout.splitlines() if ln.startswith("| scene | triangles | size | mode | compute GPU"))
    columns = [c.strip() for c in header.strip("|").split("|")]
    # every peer has its columns: times and ratios, GPU and wall
    for peer in ("graphics", "OpenGL"):
        for what in ("GPU ms", "wall ms"):
            assert f"{peer} {what}" in columns
        for what in ("GPU", "wall"):
            assert f"{peer} / compute {what}" in columns
    ratios = table_rows(r.stdout, "scene", len(columns))
    assert {(row[0], row[3]) for row in ratios} == {(s, m) for s in QUICK_SCENES for m in MODES}
    col = {name: i for i, name in enumerate(columns)}
    for row in ratios:
        # the ratio is of the unrounded medians; the table prints each time to
        # 0.01 ms, so a ratio recomputed from the printed times can be off by
        # ratio * (0.005/compute + 0.005/peer), plus the ratio's own 0.005
        for peer in ("graphics", "OpenGL"):
            for what in ("GPU", "wall"):
                compute, other = float(row[col[f"compute {what} ms"]]), float(row[col[f"{peer} {what} ms"]])
                ratio = float(row[col[f"{peer} / compute {what}"]])
                slack = ratio * (0.005 / compute + 0.005 / other) + 0.005 + 1e-9
                assert abs(ratio - other / compute) <= slack * 1.01
        # the peers did the same work: OpenGL's image within 1e-3 of polyshade's on the interior pixels
        verdict, interior, _slash, every = row[col["OpenGL image match"]].split()
        assert verdict == "ok" and float(interior) >= 0.999 and float(every) >= 0.98
        assert row[col["reference ms"]] != "-"  # the reference is timed at the quick size
    assert "image check: passed" in r.stdout
    # the roofline: the device's rates, and every compute pass against its floor
    roof = {row[0]: row[1] for row in table_rows(r.stdout.split("## roofline", 1)[1], "measure", 3)}
    assert float(roof["fp32 FMA rate"].split()[0]) > 0 and roof["fp32 FMA rate"].endswith("GFLOP/s")
    for name in ("storage-buffer copy", "storage-buffer read", "storage-buffer write", "memory roof"):
        assert float(roof[name].split()[0]) > 0 and roof[name].endswith("GB/s")
    floors = table_rows(r.stdout.split("## passes against the roofline", 1)[1], "scene", 9)
    assert {(row[0], row[1], row[2]) for row in floors} == {
        (s, m, p) for s in QUICK_SCENES for m in MODES for p in ("clear", "vertex", "facet + raster", "shade", "frame")}
    assert all(float(row[6]) >= 0 for row in floors)
    assert all(float(row[6]) > 0 for row in floors if row[2] == "frame")  # a frame's floor: its pixels at least
    # the quick run writes nothing by default (the committed results stay)
    assert not (tmp_path / "docs").exists()
    assert sorted(p.name for p in (tmp_path / "data").iterdir()) == ["rock_small.ply", "soup200.ply"]


def test_bench_writes_its_section_and_plots(tmp_path, monkeypatch, capsys):
    """In this process, so that every file written can be seen passing through polyshade.files.publish."""
    import polyshade.files
    from polyshade.cli.main import main

    doc = tmp_path / "benchmarks.md"
    doc.write_text("# polyshade benchmarks\n\n<!-- bench:frame -->\nother table\n<!-- /bench:frame -->\n")
    published = []
    real = polyshade.files.publish

    def recording(path, content, **kw):
        published.append(os.path.basename(path))
        return real(path, content, **kw)

    monkeypatch.setattr(polyshade.files, "publish", recording)
    monkeypatch.setenv("POLYSHADE_VALIDATION", "1")
    status = main(["bench", "--quick", "--scenes", "ico4", "fullscreen", "--modes", "phong", "--out", str(doc),
                   "--data", str(tmp_path), "--quiet"])
    assert status == 0, capsys.readouterr().err
    assert sorted(published) == ["benchmarks.json", "benchmarks.md", "benchmarks_pixels.png",
                                 "benchmarks_roofline.png", "benchmarks_triangles.png"]
    import json

    figures = json.loads((tmp_path / "benchmarks.json").read_text())
    assert {(r["scene"], r["backend"]) for r in figures["rows"]} == {
        (s, b) for s in ("ico4", "fullscreen") for b in ("compute", "graphics", "opengl", "compute rgba8")}
    text = doc.read_text()
    assert "OpenGL peer: llvmpipe" in text and "image check: passed" in text and "### The machine's limit" in text
    assert "<!-- bench:frame -->\nother table\n<!-- /bench:frame -->" in text
    assert "<!-- bench:bench -->" in text and "<!-- /bench:bench -->" in text
    assert "Machine:" in text and "Mesa" in text  # machine and driver version
    for name in ("benchmarks_triangles.png", "benchmarks_pixels.png", "benchmarks_roofline.png"):
        assert (tmp_path / name).read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
        assert f"({name})" in text


def test_bad_arguments_are_one_line_errors(tmp_path):
    r = bench("--scenes", "kettle", cwd=tmp_path)
    assert r.returncode == 2 and "kettle" in r.stderr and "Traceback" not in r.stderr


def test_bench_times_a_users_scene_file(tmp_path):
    """A scene file of one's own, in both backends, at its own size (40 x 30), writing nothing unasked.

    Without the roofline (the full run's 8 repeats over 64 MiB buffers took 12 of its 13 s): the quick
    runs above measure it and check its tables."""
    import subprocess
    import sys

    (tmp_path / "mine.toml").write_text('[image]\nwidth = 40\nheight = 30\n[[object]]\nprimitive = "torus"\n')
    proc = subprocess.run([sys.executable, "-m", "polyshade", "bench", "mine.toml", "--frames", "1", "--warmup", "0",
                           "--modes", "gouraud", "--quiet", "--no-roofline"], capture_output=True, text=True,
                          cwd=tmp_path, timeout=600)
    assert proc.returncode == 0, proc.stderr
    assert "(not measured: --no-roofline)" in proc.stdout
    rows = [line for line in proc.stdout.splitlines() if line.startswith("| mine.toml | 1024 | 40x30 | gouraud")]
    assert len(rows) == 5  # the ratio row, one row per backend and peer, and the 8-bit output row
    assert sorted(p.name for p in tmp_path.iterdir()) == ["mine.toml"]
    bad = subprocess.run([sys.executable, "-m", "polyshade", "bench", "missing.toml"], capture_output=True, text=True,
                         cwd=tmp_path, timeout=120)
    assert bad.returncode == 2 and "scene file not found" in bad.stderr
