"""GLSL -> SPIR-V with glslangValidator, cached on disk.

A compiled shader is stored under a key that hashes the compiler's version,
the full argument list (defines included) and the entry file. Next to the
SPIR-V lies the list of every file the compiler read (its ``--depfile``)
with their hashes; a cached binary is used only while all of them are
unchanged, so an edited include can never serve a stale binary.
"""

from __future__ import annotations

import functools
import hashlib
import json
import os
import re
import shutil
import subprocess
import tempfile
import threading
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path

from polyshade.errors import DeviceError, ModelCompileError, ShaderCompileError

# installed: glsl/ is the package polyshade.glsl; in the repository it sits beside host/
GLSL_DIR = Path(__file__).resolve().parents[1] / "glsl"
if not GLSL_DIR.is_dir():
    GLSL_DIR = Path(__file__).resolve().parents[2] / "glsl"
INCLUDE_DIR = GLSL_DIR / "include"


def cache_dir() -> Path:
    """The user cache directory (``POLYSHADE_CACHE_DIR``, else XDG, else ~/.cache)."""
    root = os.environ.get("POLYSHADE_CACHE_DIR")
    if not root:
        root = os.path.join(os.environ.get("XDG_CACHE_HOME") or os.path.expanduser("~/.cache"), "polyshade")
    path = Path(root)
    path.mkdir(parents=True, exist_ok=True)
    return path


@functools.lru_cache(maxsize=1)
def _compiler() -> tuple[str, str]:
    exe = shutil.which("glslangValidator")
    if exe is None:
        raise DeviceError("glslangValidator not found; install the Debian package glslang-tools")
    out = subprocess.run([exe, "--version"], capture_output=True, text=True, check=False).stdout
    return exe, out.strip()


def _sha(path: Path) -> str:
    return hashlib.sha256(path.read_bytes()).hexdigest()


def _parse_depfile(text: str) -> list[str]:
    body = text.split(":", 1)[1] if ":" in text else ""
    body = body.replace("\\\n", " ")
    return [p.replace("\\ ", " ") for p in re.split(r"(?<!\\)\s+", body.strip()) if p]


def _format_errors(output: str, source: Path) -> str:
    lines = [ln.strip() for ln in output.splitlines() if ln.strip().startswith("ERROR:")]
    lines = [ln for ln in lines if not re.match(r"ERROR: \d+ compilation errors", ln)]
    if lines:
        return "; ".join(lines[:5])
    tail = output.strip().splitlines()
    return tail[-1] if tail else f"{source}: glslangValidator failed with no message"


DEFAULT_MODEL = GLSL_DIR / "lighting" / "phong.glsl"
MODEL_INCLUDE = "lighting_model.glsl"  # the name glsl/include/lighting.glsl includes


def _model_include_dir(model: Path) -> Path:
    """A directory holding a copy of ``model`` as lighting_model.glsl, named by its content's hash.

    The include directive cannot take a path from a define, so each model is
    reached through an include directory of its own; naming it by content
    makes an edited model a new directory, hence a new cache key.
    """
    data = model.read_bytes()
    folder = cache_dir() / "models" / hashlib.sha256(data).hexdigest()[:24]
    target = folder / MODEL_INCLUDE
    if not target.is_file() or target.read_bytes() != data:
        folder.mkdir(parents=True, exist_ok=True)
        tmp_path = target.with_suffix(f".{os.getpid()}.{threading.get_ident()}")
        tmp_path.write_bytes(data)
        os.replace(tmp_path, target)
    return folder


def compile_glsl(source: str | Path, defines: dict | None = None, stage: str = "comp",
                 model: str | Path | None = None) -> bytes:
    """SPIR-V words (bytes) of a shader; ``source`` is relative to glsl/.

    ``defines`` become ``-DNAME=VALUE`` (``None`` values give ``-DNAME``);
    ``stage`` is glslangValidator's ``-S`` stage: comp, vert or frag;
    ``model`` the lighting model's GLSL file (default: Phong), which the
    shader reaches as ``lighting_model.glsl``. An error in the model's file
    is reported with the model's own path and line.
    """
    exe, version = _compiler()
    path = (GLSL_DIR / source).resolve()
    if not path.is_file():
        raise DeviceError(f"shader source {path} is missing from the installation")
    model_path = Path(model).resolve() if model is not None else DEFAULT_MODEL
    model_dir = _model_include_dir(model_path)
    args = ["-V", "--target-env", "vulkan1.2", "-S", stage, f"-I{INCLUDE_DIR}", f"-I{GLSL_DIR / 'shade'}",
            f"-I{model_dir}", f"-I{model_path.parent}"]
    for name in sorted(defines or {}):
        value = defines[name]
        args.append(f"-D{name}" if value is None else f"-D{name}={value}")
    key = hashlib.sha256(json.dumps([version, args, str(path), _sha(path)]).encode()).hexdigest()[:32]
    store = cache_dir() / "spirv"
    store.mkdir(exist_ok=True)
    spv_path, deps_path = store / f"{key}.spv", store / f"{key}.deps.json"
    if spv_path.exists() and deps_path.exists():
        try:
            deps = json.loads(deps_path.read_text())
            if all(Path(p).is_file() and _sha(Path(p)) == h for p, h in deps.items()):
                return spv_path.read_bytes()
        except (OSError, ValueError):
            pass  # a damaged cache entry is rebuilt below
    with tempfile.TemporaryDirectory() as tmp:
        out, dep = Path(tmp) / "out.spv", Path(tmp) / "out.d"
        proc = subprocess.run(
            [exe, *args, "-o", str(out), "--depfile", str(dep), str(path)],
            capture_output=True,
            text=True,
            check=False,
        )
        if proc.returncode != 0 or not out.exists():
            message = _format_errors(proc.stdout + proc.stderr, path).replace(str(model_dir / MODEL_INCLUDE),
                                                                              str(model_path))
            if GLSL_DIR not in model_path.parents and str(model_path) in message:
                raise ModelCompileError(f"lighting model does not compile: {message}")
            raise ShaderCompileError(f"shader compile failed: {message}")
        spirv = out.read_bytes()
        files = _parse_depfile(dep.read_text()) if dep.exists() else []
    deps = {str(Path(p).resolve()): _sha(Path(p)) for p in files + [str(path)] if Path(p).is_file()}
    deps[str(model_path)] = _sha(model_path)  # its copy is keyed by content, but the cache is checked against it
    # write-then-rename so a concurrent reader never sees half a file
    for target, data in ((spv_path, spirv), (deps_path, json.dumps(deps).encode())):
        tmp_path = target.with_suffix(target.suffix + f".{os.getpid()}.{threading.get_ident()}")
        tmp_path.write_bytes(data)
        os.replace(tmp_path, target)
    return spirv


def compile_many(jobs: list, model: str | Path | None = None) -> list[bytes]:
    """SPIR-V of several ``(source, defines, stage)`` jobs, compiled side by side (one thread a core).

    Each is a glslangValidator subprocess, so threads run them in parallel;
    what the cache already holds returns at once. Errors are raised as
    compile_glsl raises them, the first job's first.
    """
    if len(jobs) <= 1:
        return [compile_glsl(src, d, stage, model=model) for src, d, stage in jobs]
    with ThreadPoolExecutor(max_workers=min(len(jobs), os.cpu_count() or 1)) as pool:
        futures = [pool.submit(compile_glsl, src, d, stage, model) for src, d, stage in jobs]
        return [f.result() for f in futures]
