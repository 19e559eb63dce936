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
#ifndef SCALE
#define SCALE 1.0
#endif
layout(local_size_x = 1) in;
layout(std430, binding = 0) buffer B { float v[]; };
void main() { v[0] = SCALE * VALUE; }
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
    # the defines some file of the shader names are part of the key (SCALE, in the entry file)
    third = shaders.compile_glsl(entry, {"SCALE": "3.0"})
    assert third != second and len(calls) == 2
    # one no file names is left out of key and command: the binary of the same compile, from the cache
    assert shaders.compile_glsl(entry, {"SCALE": "3.0", "UNUSED": 1}) == third and len(calls) == 2
    assert shaders.compile_glsl(entry, {"UNUSED": 1}) == second and len(calls) == 2
    # nor is a name only an #if skips over missed: mine.glsl reads TWICE in a block the default leaves out
    write(tmp_path / "mine.glsl", "#ifdef TWICE\n#define VALUE 4.0\n#else\n#define VALUE 2.0\n#endif\n")
    assert shaders.compile_glsl(entry, {"SCALE": "3.0", "TWICE": 1}) not in (second, third) and len(calls) == 3


def test_defines_no_file_names_change_no_binary(tmp_path, cache):
    """Against glslangValidator run by hand with every define of a compute scene's passes: the binary
    compile_glsl gives (without the defines no file of the pass names) is the same, byte for byte."""
    exe, _ = shaders._compiler()
    model = shaders._model_include_dir(shaders.DEFAULT_MODEL)
    defines = {"CLIP_PASS": 0, "COLOR_IMAGE": 1, "COUNT_PASS": 1, "DIFFUSE": 1, "DRAW_PASS": 1, "EXCLUSIVE_BLOCKS": 1,
               "LIGHT_AT_FACET": 0, "LIGHT_AT_PIXEL": 1, "LIGHT_AT_VERTEX": 0, "LIT": 1, "NEED_WEIGHTS": 1,
               "ORTHOGRAPHIC": 0, "PLANES": 0, "PRECISION": 32, "SCREEN_INTERPOLATION": 0, "SPECIALIZED": 1,
               "SPECULAR": 1, "TILED": 0, "TWO_SIDED": 1, "UNIFORM_MATERIAL": 1, "UNIFORM_ROWS": 1,
               "UNIFORM_ROWS_MAX": 4096, "COUNT_MIN_BLOCKS": 64, "NOT_A_DEFINE_ANY_SHADER_READS": 7}
    for source in ("passes/raster_large.comp", "passes/setup.comp", "passes/facet.comp", "passes/vertex.comp"):
        out = tmp_path / "by_hand.spv"
        subprocess.run([exe, "-V", "--target-env", "vulkan1.2", "-S", "comp", f"-I{shaders.INCLUDE_DIR}",
                        f"-I{shaders.GLSL_DIR / 'shade'}", f"-I{model}", f"-I{shaders.DEFAULT_MODEL.parent}",
                        *(f"-D{k}={v}" for k, v in sorted(defines.items())), "-o", str(out),
                        str(shaders.GLSL_DIR / source)], check=True, capture_output=True)
        assert shaders.compile_glsl(source, defines) == out.read_bytes(), source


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
