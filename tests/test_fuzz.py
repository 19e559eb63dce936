"""Fuzzing the scene format and the mesh readers: an image, or exit 2 with one line, nothing else.

Hypothesis draws scene files from the schema's keys with hostile values
(tests/fuzz_inputs.py) and mesh files mutated from valid ones, and renders
each through ``polyshade.cli.main.main`` in this process (stderr captured,
every Python warning recorded). The only acceptable outcomes are an image
(exit 0, the PNG written, finite --raw colours, stderr only ``polyshade:``
lines) or exit status 2 with exactly one line on stderr starting
``polyshade:``. Derandomized with a fixed number of examples, so a run in
CI tries the same inputs every time; bench/fuzz.py runs thousands.
"""

from __future__ import annotations

import subprocess
import sys

from hypothesis import HealthCheck, given, settings

from fuzz_inputs import mesh_files, run_case, scene_texts

SETTINGS = settings(max_examples=70, deadline=None, derandomize=True, database=None,
                    suppress_health_check=list(HealthCheck))


def _accepted(outcome: str) -> bool:
    return outcome == "image" or outcome.startswith("exit 2: ")


def test_fuzz_scene_files(tmp_path_factory):
    folder = tmp_path_factory.mktemp("fuzz_scene")
    seen = []

    @SETTINGS
    @given(scene_texts())
    def check(text):
        outcome, detail = run_case(folder, text)
        seen.append(outcome)
        assert _accepted(outcome), f"{outcome}: {detail}\n--- scene ---\n{text}"

    check()
    assert "image" in seen and any(o.startswith("exit 2") for o in seen), seen  # both outcomes are reached


def test_fuzz_mesh_files(tmp_path_factory):
    folder = tmp_path_factory.mktemp("fuzz_mesh")
    scene = '[[object]]\nmesh = "m.{ext}"\ncull = "none"\n'
    seen = []

    @SETTINGS
    @given(mesh_files())
    def check(mesh):
        ext, data = mesh
        outcome, detail = run_case(folder, scene.format(ext=ext), mesh, extra=("--width", "24", "--height", "24"))
        seen.append(outcome)
        assert _accepted(outcome), f"{outcome}: {detail}\n--- {ext} ---\n{data[:400]!r}"

    check()
    assert "image" in seen and any(o.startswith("exit 2") for o in seen), seen


def test_fuzz_through_the_real_command(tmp_path):
    """A few hostile inputs through a separate process, as a user runs it: one line, exit 2, no traceback."""
    (tmp_path / "deep.toml").write_text("a = " + "[" * 100000 + "]" * 100000 + "\n")
    (tmp_path / "nan.toml").write_text('[[object]]\nprimitive = "box"\ntranslate = [nan, 0, 0]\n')
    (tmp_path / "huge.toml").write_text('[[object]]\nprimitive = "torus"\nmajor_sections = 65536\n'
                                        'minor_sections = 65536\n')
    for scene in ("deep.toml", "nan.toml", "huge.toml", "/dev/zero", str(tmp_path)):
        proc = subprocess.run([sys.executable, "-W", "error", "-m", "polyshade", "render", scene, "-o",
                               str(tmp_path / "x.png")], capture_output=True, text=True, timeout=120, cwd=tmp_path)
        lines = proc.stderr.splitlines()
        assert proc.returncode == 2 and len(lines) == 1 and lines[0].startswith("polyshade: "), (scene, proc.stderr)
    assert not (tmp_path / "x.png").exists()
