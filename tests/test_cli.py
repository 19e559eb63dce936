"""The command line end to end: demo, scene files, overrides, errors, installs.

Every run goes through a subprocess with the validation layer on, so a
validation message makes the command fail with exit status 3.
"""

from __future__ import annotations

import os
import subprocess
import sys
import textwrap
from pathlib import Path

import numpy as np
import pytest
from PIL import Image

ROOT = Path(__file__).resolve().parent.parent


def run(*args, cwd=None, env=None):
    e = dict(os.environ, POLYSHADE_VALIDATION="1")
    e.update(env or {})
    return subprocess.run([sys.executable, "-m", "polyshade", *args], capture_output=True, text=True,
                          cwd=cwd, env=e, timeout=600)


def write_scene(tmp_path, body, name="scene.toml"):
    path = tmp_path / name
    path.write_text(textwrap.dedent(body))
    return path


SPHERE = """
[image]
width = 48
height = 40
background = [0.2, 0.4, 0.6]
[[light]]
type = "directional"
direction = [0.0, 0.0, -1.0]
[[object]]
primitive = "icosphere"
subdivisions = 1
"""


def test_demo_renders_three_modes_side_by_side(tmp_path):
    r = run("render", cwd=tmp_path)
    assert r.returncode == 0, r.stderr
    img = np.asarray(Image.open(tmp_path / "demo.png"))
    assert img.shape == (320, 960, 3)
    thirds = [img[:, i * 320:(i + 1) * 320] for i in range(3)]
    # same silhouette, different shading in each third
    masks = [np.any(t != thirds[0][0, 0], axis=2) for t in thirds]
    assert masks[0].sum() > 10000
    assert (masks[0] != masks[1]).sum() < 50 and (masks[0] != masks[2]).sum() < 50
    assert not np.array_equal(thirds[0], thirds[1]) and not np.array_equal(thirds[1], thirds[2])
    for mode in ("flat", "gouraud", "phong"):
        assert mode in r.stdout


def test_render_scene_with_raw_and_overrides(tmp_path):
    scene = write_scene(tmp_path, SPHERE)
    r = run("render", str(scene), "-o", str(tmp_path / "a.png"), "--raw", str(tmp_path / "a.npy"),
            "--mode", "gouraud", "--width", "32", "--height", "24", "--precision", "fp32",
            "--interpolation", "screen")
    assert r.returncode == 0, r.stderr
    img = np.asarray(Image.open(tmp_path / "a.png"))
    raw = np.load(tmp_path / "a.npy")
    assert img.shape == (24, 32, 3) and raw.shape == (24, 32, 3) and raw.dtype == np.float32
    # the PNG is floor(255 c + 0.5) of the raw colours
    assert np.array_equal(img, np.floor(255.0 * raw.astype(np.float64) + 0.5).astype(np.uint8))
    # corners are background: [0.2, 0.4, 0.6] exactly
    assert np.allclose(raw[0, 0], [0.2, 0.4, 0.6], atol=1e-7)
    assert "gouraud" in r.stdout


def test_existing_output_is_not_overwritten_without_force(tmp_path):
    scene = write_scene(tmp_path, SPHERE)
    out = tmp_path / "keep.png"
    out.write_bytes(b"precious")
    r = run("render", str(scene), "-o", str(out))
    assert r.returncode == 2
    assert "exists" in r.stderr and "--force" in r.stderr
    assert out.read_bytes() == b"precious"
    r = run("render", str(scene), "-o", str(out), "--force")
    assert r.returncode == 0, r.stderr
    assert out.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


def test_output_may_not_be_the_scene_file(tmp_path):
    scene = write_scene(tmp_path, SPHERE)
    before = scene.read_text()
    r = run("render", str(scene), "-o", str(scene), "--force")
    assert r.returncode == 2 and "input file" in r.stderr
    assert scene.read_text() == before


def one_line_error(r, *fragments):
    assert r.returncode == 2, (r.returncode, r.stdout, r.stderr)
    lines = r.stderr.strip().splitlines()
    assert len(lines) == 1, r.stderr
    assert "Traceback" not in r.stderr
    for frag in fragments:
        assert frag in lines[0], (frag, lines[0])


@pytest.mark.parametrize(
    "body, fragments",
    [
        ('[image]\nwidth = 0\n', ["image.width"]),
        ('[image]\nwidth = 16385\n', ["image.width"]),
        ('[image]\nbackground = [-0.1, 0.0, 0.0]\n', ["image.background"]),
        ('[image]\ncolour = 3\n', ["colour"]),
        ('[camera]\nnear = 0.0\n', ["camera.near"]),
        ('[camera]\nnear = 5.0\nfar = 1.0\n', ["camera"]),
        ('[[light]]\ntype = "directional"\nposition = [1.0, 1.0, 1.0]\n', ["light[0]", "position"]),
        ('[[light]]\ntype = "point"\nattenuation = [0.0, 0.0, 0.0]\n', ["light[0].attenuation"]),
        ('[[light]]\ntype = "point"\nintensity = [1.0, -1.0, 1.0]\n', ["light[0].intensity"]),
        ('[[light]]\ndirection = [1.0, 1.0, 1.0]\n', ["light[0]", "type"]),
        ('[[object]]\nprimitive = "icosphere"\nscale = 0.0\n', ["object[0].scale"]),
        ('[[object]]\nprimitive = "icosphere"\n[object.material]\nks = -0.5\n', ["object[0].material.ks"]),
        ('[[object]]\nprimitive = "icosphere"\n[object.material]\nshininess = -1.0\n', ["shininess"]),
        ('[[object]]\nmesh = "nope.obj"\n', ["object[0]", "nope.obj"]),
        ('[[object]]\nprimitive = "teapot"\n', ["object[0].primitive"]),
        ('[render]\nmode = "toon"\n', ["render.mode"]),
        ('[image\nwidth = 3\n', ["TOML"]),
    ],
)
def test_bad_scene_is_one_line_exit_2(tmp_path, body, fragments):
    scene = write_scene(tmp_path, body)
    one_line_error(run("render", str(scene), "-o", str(tmp_path / "x.png")), *fragments)
    assert not (tmp_path / "x.png").exists()


def test_missing_scene_file(tmp_path):
    one_line_error(run("render", str(tmp_path / "absent.toml"), "-o", str(tmp_path / "x.png")), "absent.toml")


def test_corrupt_and_empty_mesh_files(tmp_path):
    (tmp_path / "bad.ply").write_bytes(b"ply\nformat binary_little_endian 1.0\nelement vertex 99\n\x00\x01garbage")
    (tmp_path / "empty.obj").write_text("# nothing here\n")
    for mesh in ("bad.ply", "empty.obj"):
        scene = write_scene(tmp_path, f'[[object]]\nmesh = "{mesh}"\n', name=f"{mesh}.toml")
        one_line_error(run("render", str(scene), "-o", str(tmp_path / "x.png")), mesh)


def test_nan_in_mesh_names_object_and_vertex(tmp_path):
    (tmp_path / "nan.obj").write_text("v 0 0 0\nv 1 0 0\nv nan 1 0\nf 1 2 3\n")
    scene = write_scene(tmp_path, '[[object]]\nmesh = "nan.obj"\n')
    one_line_error(run("render", str(scene), "-o", str(tmp_path / "x.png")), "object[0]", "vertex 2")


def test_bad_option_values(tmp_path):
    one_line_error(run("render", "--mode", "toon", "-o", str(tmp_path / "x.png")), "--mode")
    one_line_error(run("render", "--width", "abc", "-o", str(tmp_path / "x.png")), "--width")
    one_line_error(run("render", "--precision", "fp8", "-o", str(tmp_path / "x.png")), "--precision")
    one_line_error(run("frobnicate"), "frobnicate")


def test_unknown_device_is_exit_3(tmp_path):
    r = run("render", "--device", "no-such-gpu", "-o", str(tmp_path / "x.png"))
    assert r.returncode == 3, r.stderr
    assert len(r.stderr.strip().splitlines()) == 1 and "no-such-gpu" in r.stderr


def test_devices_and_version():
    r = run("devices")
    assert r.returncode == 0 and "llvmpipe" in r.stdout
    r = run("--version")
    assert r.returncode == 0 and r.stdout.startswith("polyshade ")


def test_non_editable_install_renders_from_another_directory(tmp_path):
    """`pip install .` (not editable) carries the shaders: render from elsewhere."""
    target = tmp_path / "site"
    r = subprocess.run([sys.executable, "-m", "pip", "install", "-q", "--no-deps", "--no-build-isolation",
                        "--target", str(target), str(ROOT)], capture_output=True, text=True, timeout=600)
    assert r.returncode == 0, r.stderr
    assert (target / "polyshade" / "glsl" / "shade" / "phong.comp").is_file()
    elsewhere = tmp_path / "elsewhere"
    elsewhere.mkdir()
    env = {"PYTHONPATH": str(target), "POLYSHADE_CACHE_DIR": str(tmp_path / "cache")}
    check = subprocess.run([sys.executable, "-c", "import polyshade; print(polyshade.__file__)"],
                           capture_output=True, text=True, cwd=elsewhere, env=dict(os.environ, **env))
    assert check.stdout.strip().startswith(str(target)), check.stdout + check.stderr
    r = run("render", "-o", "d.png", cwd=elsewhere, env=env)
    assert r.returncode == 0, r.stderr
    assert np.asarray(Image.open(elsewhere / "d.png")).shape == (320, 960, 3)
