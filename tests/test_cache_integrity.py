"""A damaged cache is noticed, rebuilt and costs nothing but time.

Each case starts from a copy of a warm cache, damages one kind of file in one
way, renders a scene with the command line in a subprocess (validation layer
on), and requires exit 0, exactly the one warning line the damage deserves
(none for Mesa's own cache, which checks itself silently), no traceback, and
a PNG and a --raw array identical, byte for byte, to a render from a clean
cache. A second render afterwards must be silent: the damage was repaired.
"""

from __future__ import annotations

import hashlib
import json
import os
import shutil
import struct
import subprocess
import sys
import textwrap
from pathlib import Path

import pytest

SCENE = """
[image]
width = 40
height = 32
[camera]
eye = [0.0, 1.5, 3.5]
[[light]]
type = "point"
position = [2.0, 2.0, 3.0]
[[object]]
primitive = "torus"
minor = 0.35
rotate = [30.0, 0.0, 0.0]
[object.material]
ks = 0.6
shininess = 32.0
"""


def render(tmp, cache, name="out", preexec=None, raw=True):
    env = dict(os.environ, POLYSHADE_VALIDATION="1", POLYSHADE_CACHE_DIR=str(cache))
    env.pop("MESA_SHADER_CACHE_DIR", None)  # polyshade points Mesa into its own cache folder
    scene = tmp / "s.toml" if (tmp / "s.toml").exists() else tmp.parent / "s.toml"
    args = [sys.executable, "-m", "polyshade", "render", str(scene), "-o", str(tmp / f"{name}.png"),
            "--quiet", "--force"]
    if raw:
        args += ["--raw", str(tmp / f"{name}.npy")]
    r = subprocess.run(args, capture_output=True, text=True, env=env, timeout=300, preexec_fn=preexec)
    outputs = [(tmp / f"{name}.png").read_bytes() if (tmp / f"{name}.png").exists() else None]
    if raw:
        outputs.append((tmp / f"{name}.npy").read_bytes() if (tmp / f"{name}.npy").exists() else None)
    return r, outputs


def stderr_lines(r):
    # the render's own report ("phong: ...", "wrote ...") is on stdout; stderr holds only warnings
    return [ln for ln in r.stderr.splitlines() if ln.strip()]


@pytest.fixture(scope="module")
def clean(tmp_path_factory):
    """(folder with the scene, warm cache made by a clean render, that render's PNG and npy bytes).

    The cache's keys name its folder (the lighting model's include folder lies in it), so every test
    works in the same folder, ``work/cache``, restored from the warm copy ``template`` before it.
    """
    tmp = tmp_path_factory.mktemp("clean")
    (tmp / "s.toml").write_text(textwrap.dedent(SCENE))
    cache = tmp / "work" / "cache"
    r, outputs = render(tmp, cache)
    assert r.returncode == 0 and stderr_lines(r) == [], r.stderr
    assert sorted(cache.glob("spirv/*.spv")) and sorted(cache.glob("pipelines-*.bin"))
    assert [p for p in (cache / "mesa").rglob("*") if p.is_file()]
    shutil.copytree(cache, tmp / "template")
    return tmp, cache, outputs


@pytest.fixture
def warm(clean):
    tmp, cache, outputs = clean
    shutil.rmtree(cache)
    shutil.copytree(tmp / "template", cache)
    return tmp / "work", cache, outputs


def _spv(cache):
    return sorted(cache.glob("spirv/*.spv"), key=lambda p: (-p.stat().st_size, p.name))


def truncate(p):
    p.write_bytes(p.read_bytes()[: max(1, p.stat().st_size // 3)])


def empty(p):
    p.write_bytes(b"")


def randomize(p):
    p.write_bytes(os.urandom(max(64, p.stat().st_size)))


def flip(p):
    data = bytearray(p.read_bytes())
    data[len(data) // 2] ^= 0x40
    p.write_bytes(bytes(data))


DAMAGE = {"truncated": truncate, "emptied": empty, "random bytes": randomize, "one bit flipped": flip}


@pytest.mark.parametrize("how", list(DAMAGE))
def test_damaged_spirv_is_rebuilt(warm, how):
    tmp, cache, clean_outputs = warm
    target = _spv(cache)[0]
    DAMAGE[how](target)
    r, outputs = render(tmp, cache)
    assert r.returncode == 0, r.stderr
    lines = stderr_lines(r)
    assert len(lines) == 1 and "SPIR-V cache entry" in lines[0] and target.name in lines[0], r.stderr
    assert outputs == clean_outputs
    # repaired: the entry is whole again and the next run is silent
    record = json.loads(target.with_name(target.stem + ".deps.json").read_text())["spirv"]
    assert hashlib.sha256(target.read_bytes()).hexdigest() == record["sha256"]
    if how == "truncated":  # (one case is enough to show the next run finds nothing wrong)
        r, outputs = render(tmp, cache, "again")
        assert r.returncode == 0 and stderr_lines(r) == [] and outputs == clean_outputs, r.stderr


def test_two_swapped_spirv_files_are_both_rebuilt(warm):
    tmp, cache, clean_outputs = warm
    a, b = _spv(cache)[:2]
    da, db = a.read_bytes(), b.read_bytes()
    a.write_bytes(db)
    b.write_bytes(da)
    r, outputs = render(tmp, cache)
    assert r.returncode == 0, r.stderr
    lines = stderr_lines(r)
    assert len(lines) == 1 and "SPIR-V cache entry" in lines[0], r.stderr  # one line for the whole run
    assert outputs == clean_outputs
    assert a.read_bytes() == da and b.read_bytes() == db


@pytest.mark.parametrize("how", ["emptied", "random bytes"])
def test_damaged_spirv_index_is_rebuilt(warm, how):
    tmp, cache, clean_outputs = warm
    index = sorted(cache.glob("spirv/*.deps.json"))[0]
    DAMAGE[how](index)
    r, outputs = render(tmp, cache)
    assert r.returncode == 0, r.stderr
    lines = stderr_lines(r)
    assert len(lines) == 1 and index.name in lines[0], r.stderr
    assert outputs == clean_outputs
    assert json.loads(index.read_text())["key"] == index.name.split(".")[0]


@pytest.mark.parametrize("how", ["truncated", "random bytes", "one bit flipped", "another device"])
def test_damaged_pipeline_cache_is_discarded(warm, how):
    tmp, cache, clean_outputs = warm
    (target,) = cache.glob("pipelines-*.bin")
    if how == "another device":
        # a whole file (right checksum) whose Vulkan header names another vendor: refused by the header check
        blob = target.read_bytes()
        data = bytearray(blob[:-48])
        struct.pack_into("<I", data, 8, struct.unpack_from("<I", data, 8)[0] ^ 0xFFFF)
        data = bytes(data)
        target.write_bytes(data + b"PSPCv1\0\0" + struct.pack("<Q", len(data)) + hashlib.sha256(data).digest())
    else:
        DAMAGE[how](target)
    r, outputs = render(tmp, cache)
    assert r.returncode == 0, r.stderr
    lines = stderr_lines(r)
    assert len(lines) == 1 and "pipeline cache" in lines[0], r.stderr
    assert outputs == clean_outputs
    # saved whole again at the end of the run: Vulkan's header first (32 bytes, version 1)
    assert struct.unpack_from("<II", target.read_bytes()) == (32, 1)
    if how == "truncated":
        r, _ = render(tmp, cache, "again")
        assert r.returncode == 0 and stderr_lines(r) == [], r.stderr


@pytest.mark.parametrize("how", ["emptied", "random bytes"])
def test_damaged_mesa_cache_is_checked_by_mesa(warm, how):
    # Mesa's disk cache keeps a CRC32 of each entry and its driver's build id: a damaged entry is a miss
    # (the shader is compiled again), silently; polyshade adds nothing, and the image must not change
    tmp, cache, clean_outputs = warm
    files = [p for p in (cache / "mesa").rglob("*") if p.is_file()]
    assert files
    for p in files:
        DAMAGE[how](p)
    r, outputs = render(tmp, cache)
    assert r.returncode == 0 and stderr_lines(r) == [], r.stderr
    assert outputs == clean_outputs


def _one_fallback_line(r, cache):
    lines = stderr_lines(r)
    assert r.returncode == 0, r.stderr
    assert "Traceback" not in r.stderr
    assert len(lines) == 1 and f"cache folder {cache} is unusable" in lines[0], r.stderr
    return lines[0]


def test_cache_path_that_is_a_file(clean, tmp_path):
    tmp, _, clean_outputs = clean
    shutil.copy(tmp / "s.toml", tmp_path / "s.toml")
    cache = tmp_path / "cache"
    cache.write_text("not a folder\n")
    r, outputs = render(tmp_path, cache)
    assert "a file is in the way" in _one_fallback_line(r, cache)
    assert outputs == clean_outputs
    assert cache.read_text() == "not a folder\n"


def _mount_tmpfs(folder: Path, options: str) -> bool:
    folder.mkdir()
    try:
        r = subprocess.run(["mount", "-t", "tmpfs", "-o", options, "tmpfs", str(folder)], capture_output=True,
                           timeout=30)
    except (OSError, subprocess.TimeoutExpired):
        return False
    return r.returncode == 0


@pytest.fixture
def mounted(tmp_path):
    made = []

    def mount(name, options):
        folder = tmp_path / name
        if not _mount_tmpfs(folder, options):
            pytest.skip("mounting a tmpfs needs root (root ignores file permissions, so a mount is the test)")
        made.append(folder)
        return folder

    yield mount
    for folder in made:
        subprocess.run(["umount", str(folder)], capture_output=True, timeout=30)


def test_read_only_cache_folder(clean, tmp_path, mounted):
    tmp, _, clean_outputs = clean
    shutil.copy(tmp / "s.toml", tmp_path / "s.toml")
    cache = mounted("ro", "ro,size=1m") / "cache"
    r, outputs = render(tmp_path, cache)
    assert "Read-only file system" in _one_fallback_line(r, cache)
    assert outputs == clean_outputs


def test_full_cache_folder(clean, tmp_path, mounted):
    tmp, _, clean_outputs = clean
    shutil.copy(tmp / "s.toml", tmp_path / "s.toml")
    disk = mounted("full", "size=256k")
    filler = disk / "filler"
    try:
        with open(filler, "wb") as f:
            while True:
                f.write(b"\0" * 4096)
                f.flush()
    except OSError:
        pass  # full
    cache = disk / "cache"
    r, outputs = render(tmp_path, cache)
    assert "No space left on device" in _one_fallback_line(r, cache)
    assert outputs == clean_outputs


def test_cache_that_fills_up_while_writing(tmp_path, monkeypatch, capsys):
    # the folder passed its probe, then a write fails (disk full meanwhile): the shader is compiled and
    # used all the same, nothing half-written is left, and one line says the entry was not saved
    from polyshade.files import OutputError
    from polyshade.gpu import cache as cache_module
    from polyshade.gpu import shaders

    monkeypatch.setenv("POLYSHADE_CACHE_DIR", str(tmp_path / "cache"))
    monkeypatch.setattr(cache_module, "_said", set())
    shaders.compile_glsl("passes/vertex.comp")  # the model's include folder and the probe are written
    real = cache_module.publish

    def full(path, content, **kw):
        if str(path).endswith(".spv"):
            raise OutputError(f"{path}: cannot write: No space left on device")
        return real(path, content, **kw)

    monkeypatch.setattr(cache_module, "publish", full)
    spirv = shaders.compile_glsl("passes/facet.comp")
    assert struct.unpack_from("<I", spirv)[0] == 0x07230203
    err = [ln for ln in capsys.readouterr().err.splitlines() if ln.strip()]
    assert len(err) == 1 and "cache entry not saved" in err[0] and "No space left" in err[0]
    # no index without its binary: the next compile is a plain miss, silent, and then cached
    monkeypatch.setattr(cache_module, "publish", real)
    monkeypatch.setattr(cache_module, "_said", set())
    assert shaders.compile_glsl("passes/facet.comp") == spirv
    assert capsys.readouterr().err.strip() == ""
    assert not list((tmp_path / "cache").rglob("*.part"))


def test_concurrent_cold_renders_share_one_cache(clean, tmp_path):
    tmp, _, clean_outputs = clean
    shutil.copy(tmp / "s.toml", tmp_path / "s.toml")
    cache = tmp_path / "cache"
    env = dict(os.environ, POLYSHADE_VALIDATION="1", POLYSHADE_CACHE_DIR=str(cache))
    env.pop("MESA_SHADER_CACHE_DIR", None)
    procs = [subprocess.Popen([sys.executable, "-m", "polyshade", "render", str(tmp_path / "s.toml"),
                               "-o", str(tmp_path / f"c{i}.png"), "--raw", str(tmp_path / f"c{i}.npy"), "--quiet"],
                              stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, env=env)
             for i in range(3)]
    for i, p in enumerate(procs):
        _, err = p.communicate(timeout=300)
        assert p.returncode == 0 and err.strip() == "", err
        assert [(tmp_path / f"c{i}.png").read_bytes(), (tmp_path / f"c{i}.npy").read_bytes()] == clean_outputs
    for index in cache.glob("spirv/*.deps.json"):
        record = json.loads(index.read_text())["spirv"]
        spv = index.with_name(index.name.replace(".deps.json", ".spv"))
        assert hashlib.sha256(spv.read_bytes()).hexdigest() == record["sha256"]
    assert not list(cache.rglob("*.part"))
    r, outputs = render(tmp_path, cache, "after")
    assert r.returncode == 0 and stderr_lines(r) == [] and outputs == clean_outputs, r.stderr
