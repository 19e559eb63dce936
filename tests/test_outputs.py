"""Output files: float EXR, 16-bit PNG, per-pixel outputs as EXR, all read back independently.

The EXR files are read with the OpenEXR bindings and the 16-bit PNG with
pypng's reader (not the writers polyshade calls), and held against the
float32 colours `--raw` writes: EXR must be those very floats; the PNG
floor(65535 c + 0.5), by the formula written here.
"""

from __future__ import annotations

import os
import subprocess
import sys

import numpy as np
import OpenEXR
import png

SCENE = ('[image]\nwidth = 24\nheight = 16\n[camera]\neye = [0.0, 0.0, 3.0]\n[[light]]\ntype = "directional"\n'
         '[[object]]\nprimitive = "icosphere"\nsubdivisions = 1\n')


def polyshade(tmp_path, *args):
    env = dict(os.environ, POLYSHADE_VALIDATION="1")
    return subprocess.run([sys.executable, "-m", "polyshade", "render", "s.toml", *args], capture_output=True,
                          text=True, env=env, cwd=tmp_path, timeout=300)


def test_exr_colour_and_outputs(tmp_path):
    (tmp_path / "s.toml").write_text(SCENE)
    proc = polyshade(tmp_path, "-o", "c.exr", "--raw", "c.npy", "--aov", "depth,normal,id", "--aov-format", "exr")
    assert proc.returncode == 0, proc.stderr
    raw = np.load(tmp_path / "c.npy")
    with OpenEXR.File(str(tmp_path / "c.exr")) as f:
        rgb = f.channels()["RGB"].pixels
    assert rgb.dtype == np.float32 and np.array_equal(rgb, raw)
    with OpenEXR.File(str(tmp_path / "c_id.exr")) as f:
        ids = f.channels()["id"].pixels
    with OpenEXR.File(str(tmp_path / "c_depth.exr")) as f:
        depth = f.channels()["Z"].pixels
    with OpenEXR.File(str(tmp_path / "c_normal.exr")) as f:
        normal = f.channels()["RGB"].pixels
    bg = ids == 0xFFFFFFFF
    assert bg.any() and (~bg).any()
    assert np.isinf(depth[bg]).all() and ((depth[~bg] > 0) & (depth[~bg] < 1)).all()
    assert np.isnan(normal[bg]).all() and np.allclose(np.linalg.norm(normal[~bg], axis=-1), 1, atol=1e-6)


def test_png16(tmp_path):
    (tmp_path / "s.toml").write_text(SCENE)
    proc = polyshade(tmp_path, "-o", "c.png", "--png16", "--raw", "c.npy")
    assert proc.returncode == 0, proc.stderr
    w, h, rows, info = png.Reader(filename=str(tmp_path / "c.png")).read()
    assert (w, h, info["bitdepth"], info["planes"]) == (24, 16, 16, 3)
    got = np.array([list(r) for r in rows], np.uint16).reshape(16, 24, 3)
    raw = np.load(tmp_path / "c.npy").astype(np.float64)
    assert np.array_equal(got, np.floor(65535.0 * raw + 0.5).astype(np.uint16))


def test_png16_only_for_png(tmp_path):
    (tmp_path / "s.toml").write_text(SCENE)
    proc = polyshade(tmp_path, "-o", "c.exr", "--png16")
    assert proc.returncode == 2 and "--png16: for a .png output" in proc.stderr
    assert not (tmp_path / "c.exr").exists()
