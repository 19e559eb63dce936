"""Shader compilation: errors with file and line, a cache that is never stale,
and one-line errors naming the Debian package when a tool or driver is missing."""

from __future__ import annotations

import os
import subprocess
import sys

import numpy as np
import pytest

from polyshade.gpu import shaders
from polyshade.errors import DeviceError, ShaderCompileError


@pytest.fixture
def cache(tmp_path, monkeypatch):
    monkeypatch.setenv("POLYSHADE_CACHE_DIR", str(tmp_path / "cache"))
    return tmp_path / "cache"


def write(path, text):
    path.write_text(text)
    return path


ENTRY = """#version 460
#extension GL_GOOGLE_include_directive : require
#include "mine.glsl"
layout(local_size_x = 1) in;
layout(std430, binding = 0) buffer B { float v[]; };
void main() { v[0] = VALUE; }
"""


def test_compile_error_names_file_and_line(tmp_path, cache):
    src = write(tmp_path / "bad.comp", "#version 460\nlayout(local_size_x = 1) in;\nvoid main() {\n  undefined_thing = 1;\n}\n")
    with pytest.raises(ShaderCompileError) as e:
        shaders.compile_glsl(src)
    msg = str(e.value)
    assert "bad.comp:4" in msg and "undefined_thing" in msg and "\n" not in msg


def test_cache_serves_unchanged_and_never_stale(tmp_path, cache, monkeypatch):
    write(tmp_path / "mine.glsl", "#define VALUE 1.0\n")
    entry = write(tmp_path / "entry.comp", ENTRY)
    first = shaders.compile_glsl(entry)
    calls = []
    real_run = subprocess.run
    monkeypatch.setattr(shaders.subprocess, "run", lambda *a, **k: calls.append(a) or real_run(*a, **k))
    assert shaders.compile_glsl(entry) == first and calls == []  # from the cache, no compiler run
    # an edited include (the entry file untouched) must not serve the old binary
    write(tmp_path / "mine.glsl", "#define VALUE 2.0\n")
    second = shaders.compile_glsl(entry)
    assert second != first and len(calls) == 1
    # defines are part of the key
    assert shaders.compile_glsl(entry, {"UNUSED": 1}) != b"" and len(calls) == 2


def test_missing_compiler_names_the_package(monkeypatch, cache, tmp_path):
    shaders._compiler.cache_clear()
    monkeypatch.setattr(shaders.shutil, "which", lambda name: None)
    try:
        with pytest.raises(DeviceError, match="glslang-tools"):
            shaders.compile_glsl(write(tmp_path / "x.comp", "#version 460\nvoid main(){}\n"))
    finally:
        shaders._compiler.cache_clear()


def test_missing_vulkan_driver_is_one_line_exit_3(tmp_path):
    # no ICD: the loader finds no driver, as on a machine without mesa-vulkan-drivers
    env = dict(os.environ, VK_ICD_FILENAMES=str(tmp_path / "none.json"), VK_DRIVER_FILES=str(tmp_path / "none.json"))
    env.pop("POLYSHADE_VALIDATION", None)
    r = subprocess.run([sys.executable, "-m", "polyshade", "render", "-o", str(tmp_path / "d.png")],
                       capture_output=True, text=True, env=env, timeout=300)
    assert r.returncode == 3, r.stderr
    lines = r.stderr.strip().splitlines()
    assert len(lines) == 1 and "mesa-vulkan-drivers" in lines[0]


def test_pipeline_cache_is_saved_and_reloaded(tmp_path):
    # in a subprocess: the cache directory is read when the Context opens
    code = (
        "import polyshade\n"
        "from polyshade.scene.demo import demo_scene\n"
        "with polyshade.Renderer() as r:\n"
        "    r.render(demo_scene(), width=32, height=32)\n"
    )
    env = dict(os.environ, POLYSHADE_CACHE_DIR=str(tmp_path / "cache"))
    for _ in range(2):
        r = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, env=env, timeout=300)
        assert r.returncode == 0, r.stderr
    saved = list((tmp_path / "cache").glob("pipelines-*.bin"))
    assert len(saved) == 1
    # VkPipelineCacheHeaderVersionOne: header size 32, version 1, vendor, device, UUID
    # (lavapipe keeps no pipelines in it: its compiled code lives in Mesa's own
    # shader cache, which polyshade also points into its cache directory)
    header = np.frombuffer(saved[0].read_bytes()[:8], dtype="<u4")
    assert saved[0].stat().st_size >= 32 and list(header) == [32, 1]
    assert any((tmp_path / "cache" / "spirv").glob("*.spv"))
