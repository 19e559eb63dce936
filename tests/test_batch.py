"""Batches: output templates, the manifest, resume, render_many (polyshade.batch, `polyshade render A B ...`).

The images of a batch are held against the same scenes rendered one by one
with Renderer.render; the manifest's hashes against hashlib over the files.
"""

from __future__ import annotations

import hashlib
import json
import os
import signal
import subprocess
import sys
import textwrap
import time
from pathlib import Path

import numpy as np
import pytest
from PIL import Image

from polyshade.batch.template import expand, fields_of
from polyshade.cli.main import main
from polyshade.errors import InputError
from polyshade.scene.format import Scene

SPHERE = """
[image]
width = 40
height = 32
background = [0.1, 0.2, 0.3]
[[light]]
type = "point"
position = [1.5, 1.0, 2.5]
[[object]]
primitive = "icosphere"
subdivisions = {sub}
[object.material]
ks = 0.6
"""


def scenes(tmp_path, n=2):
    paths = []
    for i in range(n):
        p = tmp_path / f"s{i}.toml"
        p.write_text(textwrap.dedent(SPHERE.format(sub=i + 1)))
        paths.append(p)
    return paths


def cli(*args, monkeypatch=None):
    return main([str(a) for a in args])


@pytest.fixture(autouse=True)
def validation(monkeypatch):
    monkeypatch.setenv("POLYSHADE_VALIDATION", "1")


def png(path) -> np.ndarray:
    return np.asarray(Image.open(path).convert("RGB"))


def records(path) -> list:
    return [json.loads(line) for line in Path(path).read_text().splitlines()]


def test_template_fields_and_collisions():
    assert fields_of("out/{scene}_{mode}_{frame:04d}.png") == {"scene", "mode", "frame"}
    with pytest.raises(InputError, match=r"unknown field \{colour\}"):
        fields_of("{scene}_{colour}.png")
    a = dict(scene="a", mode="flat", frame=0, frames=1)
    b = dict(scene="a", mode="phong", frame=0, frames=1)
    assert [str(p) for p in expand("{scene}/{mode}.png", [a, b])] == ["a/flat.png", "a/phong.png"]
    with pytest.raises(InputError, match="a flat and a phong would both be written to x_a.png"):
        expand("x_{scene}.png", [a, b])
    assert [str(p) for p in expand("{frame:03d}.png", [dict(a, frame=7)])] == ["007.png"]


def test_a_colliding_template_is_refused_before_rendering(tmp_path, capsys):
    paths = scenes(tmp_path)
    out = tmp_path / "out"
    out.mkdir()
    assert cli("render", *paths, "--mode", "all", "-o", out / "{scene}.png") == 2
    assert "would both be written to" in capsys.readouterr().err
    assert list(out.iterdir()) == []


def test_batch_of_scenes_and_modes_matches_single_renders_and_manifest(tmp_path, renderer, capsys):
    paths = scenes(tmp_path)
    out = tmp_path / "out"
    out.mkdir()
    assert cli("render", *paths, "--mode", "all", "-o", out / "{scene}_{mode}.png") == 0
    assert "rendered 6 frame(s)" in capsys.readouterr().out
    recs = records(out / "manifest.jsonl")
    assert [(r["scene"], r["mode"]) for r in recs] == [(s, m) for s in ("s0", "s1")
                                                        for m in ("flat", "gouraud", "phong")]
    for r in recs:
        f = out / r["output"]
        assert r["sha256"] == hashlib.sha256(f.read_bytes()).hexdigest()
        want = renderer.render(Scene.load(tmp_path / f"{r['scene']}.toml"), mode=r["mode"]).image
        assert np.array_equal(png(f), want), r["output"]
        assert r["gpu_ms"] > 0 and r["fields"]["width"] == 40 and r["host_ms"]["render"] > 0
    # the same command again is refused: its outputs and manifest exist
    assert cli("render", *paths, "--mode", "all", "-o", out / "{scene}_{mode}.png") == 2
    assert "exists" in capsys.readouterr().err


def test_resume_renders_only_what_is_missing_changed_or_unrecorded(tmp_path, capsys):
    paths = scenes(tmp_path)
    out = tmp_path / "out"
    out.mkdir()
    args = ("render", *paths, "--mode", "all", "-o", out / "{scene}_{mode}.png")
    assert cli(*args) == 0
    before = {p.name: p.read_bytes() for p in out.glob("*.png")}
    (out / "s0_flat.png").unlink()  # missing
    (out / "s1_phong.png").write_bytes(b"not the frame")  # changed
    manifest = out / "manifest.jsonl"
    lines = manifest.read_text().splitlines()
    manifest.write_text("\n".join(line for line in lines if '"s1_flat.png"' not in line) + "\n")  # unrecorded
    capsys.readouterr()
    assert cli(*args, "--resume") == 0
    assert "rendered 3 frame(s), 3 done before and verified" in capsys.readouterr().out
    after = {p.name: p.read_bytes() for p in out.glob("*.png")}
    assert after == before
    assert len(records(manifest)) == 6
    # nothing left to do: a second resume renders nothing
    assert cli(*args, "--resume") == 0
    assert "rendered 0 frame(s), 6 done before" in capsys.readouterr().out
    # a changed setting makes every frame stale
    assert cli(*args, "--resume", "--width", "24") == 0
    assert "rendered 6 frame(s)" in capsys.readouterr().out
    assert png(out / "s0_flat.png").shape == (32, 24, 3)


def test_a_killed_batch_resumed_completes_with_the_same_files(tmp_path):
    (tmp_path / "a.toml").write_text(textwrap.dedent(SPHERE.format(sub=2)) + textwrap.dedent("""
        [animation]
        frames = 40
        orbit = 90.0
        """))
    env = dict(os.environ, POLYSHADE_VALIDATION="0")
    cmd = [sys.executable, "-m", "polyshade", "render", str(tmp_path / "a.toml"), "--quiet",
           "-o", str(tmp_path / "k" / "{frame:03d}.png")]
    (tmp_path / "k").mkdir()
    proc = subprocess.Popen(cmd, env=env, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE)
    deadline = time.monotonic() + 120
    while len(list((tmp_path / "k").glob("*.png"))) < 5 and time.monotonic() < deadline and proc.poll() is None:
        time.sleep(0.02)
    proc.send_signal(signal.SIGKILL)
    proc.wait()
    done = len(list((tmp_path / "k").glob("*.png")))
    assert 5 <= done < 40, done  # killed part way
    r = subprocess.run(cmd + ["--resume"], env=env, capture_output=True, text=True, timeout=300)
    assert r.returncode == 0, r.stderr
    # the frames recorded before the kill are kept (the manifest is rewritten every second, so the last
    # second's frames may be rendered again: they come out the same bytes)
    assert "rendered" in r.stdout
    (tmp_path / "c").mkdir()
    r = subprocess.run(cmd[:-1] + [str(tmp_path / "c" / "{frame:03d}.png")], env=env, capture_output=True, text=True,
                       timeout=300)
    assert r.returncode == 0, r.stderr
    for i in range(40):
        assert (tmp_path / "k" / f"{i:03d}.png").read_bytes() == (tmp_path / "c" / f"{i:03d}.png").read_bytes(), i
    recs = records(tmp_path / "k" / "manifest.jsonl")
    assert sorted(r["frame"] for r in recs) == list(range(40))


def test_render_many_yields_in_order(renderer, tmp_path):
    paths = scenes(tmp_path, 2)
    items = [Scene.load(paths[0]), (Scene.load(paths[1]), {"mode": "flat"}), Scene.load(paths[0])]
    frames = list(renderer.render_many(items, mode="gouraud"))
    assert len(frames) == 3
    assert np.array_equal(frames[0].image, renderer.render(Scene.load(paths[0]), mode="gouraud").image)
    assert np.array_equal(frames[1].image, renderer.render(Scene.load(paths[1]), mode="flat").image)
    assert not np.array_equal(frames[1].image, frames[0].image)
    assert np.array_equal(frames[2].image, frames[0].image)
