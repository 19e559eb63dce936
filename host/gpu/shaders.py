"""GLSL -> SPIR-V with glslangValidator, cached on disk.

A compiled shader is stored under a key that hashes the compiler's version,
the argument list and the entry file. Of the defines only those some file of
the shader names are passed and hashed: a define whose name appears in none
of the entry file and the files it may include cannot change the binary
(the preprocessor acts on names only), so variants that differ in it share
one compile (a renderer passes each pass the scene's whole set). Next to the
SPIR-V lies the list of every file the compiler read (its ``--depfile``)
with their hashes, and the size and SHA-256 of the binary itself; a cached
binary is used only while all of them are unchanged and the binary matches
its record, so an edited include can never serve a stale binary and a
damaged, truncated or swapped file is compiled again (polyshade.gpu.cache).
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
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path

from polyshade.errors import DeviceError, ModelCompileError, ShaderCompileError
from polyshade.gpu.cache import cache_dir, check_spirv, notice, spirv_record, write_entry

# installed: glsl/ is the package polyshade.glsl; in the repository it sits beside host/
GLSL_DIR = Path(__file__).resolve().parents[1] / "glsl"
if not GLSL_DIR.is_dir():
    GLSL_DIR = Path(__file__).resolve().parents[2] / "glsl"
INCLUDE_DIR = GLSL_DIR / "include"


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


_INCLUDE = re.compile(rb'^[ \t]*#[ \t]*include[ \t]*[<"]([^">\r\n]+)[">]', re.M)
_NAME = re.compile(rb"[A-Za-z_][A-Za-z0-9_]*")
_SCANNED: dict = {}  # sha256 of a file's bytes -> (the names in it, its include targets, whether it pastes tokens)
_NAMES_IN: dict = {}  # (entry, include folders) -> (names, {file: (mtime_ns, size)}, candidates that were missing)


def _scan(path: str) -> tuple:
    with open(path, "rb") as f:
        data = f.read()
    digest = hashlib.sha256(data).digest()
    hit = _SCANNED.get(digest)
    if hit is None:
        hit = _SCANNED[digest] = (frozenset(m.decode() for m in _NAME.findall(data)),
                                  tuple(m.decode(errors="replace") for m in _INCLUDE.findall(data)), b"##" in data)
    return hit


def _stat(path: str):
    try:
        st = os.stat(path)
    except OSError:
        return None
    return (st.st_mtime_ns, st.st_size) if os.path.isfile(path) else None


def _names_in(path: Path, include_dirs: list) -> set | None:
    """Every name in ``path`` and in every file it may include, whatever the ``#if``s around the
    includes (each target looked up beside every file met and in every include folder: a superset
    of what the compiler reads); None where a file pastes tokens (``##`` can make a name no file spells).
    Kept per entry file while no file met changes and no target looked for appears."""
    key = (str(path), tuple(map(str, include_dirs)))
    kept = _NAMES_IN.get(key)
    if kept is not None and all(_stat(f) == sig for f, sig in kept[1].items()) and not any(map(_stat, kept[2])):
        return kept[0]
    names, seen, missing, todo = set(), {}, set(), [os.path.normpath(str(path))]
    while todo:
        f = todo.pop()
        if f in seen:
            continue
        seen[f] = _stat(f)
        words, includes, pastes = _scan(f)
        names |= words
        if pastes:
            names = None
            break
        for target in includes:
            for folder in {*key[1], *(os.path.dirname(s) for s in seen)}:
                candidate = os.path.normpath(os.path.join(folder, target))
                if candidate in seen:
                    continue
                if _stat(candidate) is None:
                    missing.add(candidate)
                else:
                    todo.append(candidate)
    _NAMES_IN[key] = (names, seen, tuple(missing - set(seen)))
    return names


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
    try:
        same = target.is_file() and target.read_bytes() == data
    except OSError:
        same = False
    if not same:
        try:
            folder.mkdir(parents=True, exist_ok=True)
        except OSError as exc:
            raise DeviceError(f"cannot make {folder} in the cache folder: {exc.strerror}") from None
        if not write_entry(target, data):
            raise DeviceError(f"cannot write {target}, which the shader compiler reads")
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
    include_dirs = [INCLUDE_DIR, GLSL_DIR / "shade", model_dir, model_path.parent]
    args = ["-V", "--target-env", "vulkan1.2", "-S", stage, *(f"-I{d}" for d in include_dirs)]
    # only the defines some file of the shader names: the others cannot change the binary
    named = _names_in(path, include_dirs) if defines else None
    for name in sorted(defines or {}):
        if named is not None and name not in named:
            continue
        value = defines[name]
        args.append(f"-D{name}" if value is None else f"-D{name}={value}")
    key = hashlib.sha256(json.dumps([version, args, str(path), _sha(path)]).encode()).hexdigest()[:32]
    store = cache_dir() / "spirv"
    spv_path, deps_path = store / f"{key}.spv", store / f"{key}.deps.json"
    cached = _load_verified(key, spv_path, deps_path)
    if cached is not None:
        return cached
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
    # the binary first, then its index: a reader sees an index only once its binary is in place, and
    # each is written to a temporary file and renamed, so concurrent writers never show half a file
    index = {"key": key, "spirv": spirv_record(spirv), "deps": deps}
    if write_entry(spv_path, spirv):
        write_entry(deps_path, json.dumps(index).encode())
    return spirv


def _load_verified(key: str, spv_path: Path, deps_path: Path) -> bytes | None:
    """The cached SPIR-V for ``key`` if its entry is whole and current; None to compile it (again).

    A missing entry, or one whose sources changed, is an ordinary miss; an
    entry that is damaged (unreadable index, binary of another size or hash,
    not SPIR-V, another key's binary) is a miss with one line on stderr.
    """
    try:
        index_text = deps_path.read_bytes()
    except FileNotFoundError:
        return None
    except OSError as exc:
        notice("damaged", f"SPIR-V cache entry {deps_path} unreadable ({exc.strerror}); compiling it again")
        return None
    try:
        index = json.loads(index_text)
        if isinstance(index, dict) and "key" not in index and all(isinstance(v, str) for v in index.values()):
            return None  # an index of the earlier layout (sources only): compiled again, nothing is wrong
        if not isinstance(index, dict) or index.get("key") != key or not isinstance(index.get("deps"), dict):
            raise ValueError("not this entry's index")
    except ValueError:
        notice("damaged", f"SPIR-V cache entry {deps_path} is damaged (its index); compiling it again")
        return None
    try:
        spirv = spv_path.read_bytes()
    except FileNotFoundError:
        spirv = b""
    except OSError as exc:
        notice("damaged", f"SPIR-V cache entry {spv_path} unreadable ({exc.strerror}); compiling it again")
        return None
    why = check_spirv(spirv, index.get("spirv"))
    if why is not None:
        notice("damaged", f"SPIR-V cache entry {spv_path} is damaged ({why}); compiling it again")
        return None
    try:
        if all(Path(p).is_file() and _sha(Path(p)) == h for p, h in index["deps"].items()):
            return spirv
    except OSError:
        pass
    return None  # a source changed: an ordinary miss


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
