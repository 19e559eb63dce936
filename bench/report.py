"""The benchmark scripts' helpers: polyshade.science.report, the repository root, and timing
another checkout beside this one."""

import json
import os
import subprocess
import sys
from pathlib import Path

from polyshade.science.report import machine, markdown_table, write_section  # noqa: F401

ROOT = Path(__file__).resolve().parent.parent


def checkout_label(d: Path) -> str:
    """A checkout's short commit, or its folder's name where it is not a git checkout."""
    rev = subprocess.run(["git", "-C", str(d), "log", "-1", "--format=%h"], capture_output=True, text=True,
                         check=False)
    return rev.stdout.strip() if rev.returncode == 0 and rev.stdout.strip() else Path(d).name


def run_in_checkout(script: str, argv: list, root: Path | None, tmp: str) -> dict:
    """``script --worker argv`` in a process of its own that imports polyshade from checkout ``root``
    (None: this one), with a cache folder of its own in ``tmp`` and validation off; the JSON of the
    last line it prints. A process a checkout, so each compiles its own shaders."""
    env = dict(os.environ)
    env.pop("POLYSHADE_VALIDATION", None)
    tag = abs(hash(str(root or ROOT)))
    if root is not None:
        link = Path(tmp) / f"pp-{tag}"
        link.mkdir(exist_ok=True)
        if not (link / "polyshade").exists():
            (link / "polyshade").symlink_to(Path(root) / "host")
        env["PYTHONPATH"] = str(link)
    env["POLYSHADE_CACHE_DIR"] = os.path.join(tmp, f"cache-{tag}")
    res = subprocess.run([sys.executable, str(script), "--worker", *map(str, argv)], env=env,
                         capture_output=True, text=True, cwd=tmp, check=False)
    if res.returncode != 0:
        raise SystemExit(f"worker failed ({root or ROOT}):\n{res.stderr[-3000:]}")
    return json.loads(res.stdout.strip().splitlines()[-1])


def cpu_seconds() -> float:
    """This process's CPU time (user + system, every lavapipe thread): unlike the GPU timestamps it does
    not count the time other processes held the cores."""
    import resource

    u = resource.getrusage(resource.RUSAGE_SELF)
    return u.ru_utime + u.ru_stime


def frame_digest(frame) -> str:
    """SHA-256 of a Frame's colour (float32) and visibility (int64), or of an 8-bit frame's image (which
    reads back neither): equal digests, the same bits."""
    import hashlib

    import numpy as np

    if frame.color is None:
        return hashlib.sha256(np.ascontiguousarray(frame.image, np.uint8).tobytes()).hexdigest()
    return hashlib.sha256(np.ascontiguousarray(frame.color, np.float32).tobytes()
                          + np.ascontiguousarray(frame.visibility, np.int64).tobytes()).hexdigest()


def time_pass(rows, modes, frames: int, data, pass_name: str) -> dict:
    """Inside a checkout's worker process: for each (label, scene of `polyshade bench`, size) and
    mode, the medians over ``frames`` frames (after two warm-up frames) of ``pass_name``'s
    timestamp span, the compute and graphics GPU ms and the frame's process CPU ms, with the hash
    of the last frame's colour and visibility; keyed "label/mode", plus "_machine"."""
    import dataclasses
    import statistics

    from polyshade import Renderer
    from polyshade.cli.bench import bench_scene
    from polyshade.scene.prepare import prepare

    out = {}
    with Renderer() as rc, Renderer() as rg:
        for label, name, size in rows:
            base = prepare(bench_scene(name, Path(data), quick=False))
            for mode in modes:
                prep = dataclasses.replace(base, mode=mode, width=size, height=size)
                graphics = dataclasses.replace(prep, backend="graphics")
                for _ in range(2):
                    rc.render(prep)
                    rg.render(graphics)
                span, gpu, ggpu, frame_cpu = [], [], [], []
                for _ in range(frames):
                    c0 = cpu_seconds()
                    f = rc.render(prep)
                    frame_cpu.append(1e3 * (cpu_seconds() - c0))
                    span.append(f.timings.get(pass_name, 0.0))
                    gpu.append(f.gpu_ms)
                    ggpu.append(rg.render(graphics).gpu_ms)
                digest = frame_digest(f)
                med = statistics.median
                out[f"{label}/{mode}"] = {"triangles": len(base.faces), f"{pass_name}_ms": med(span),
                                          "gpu_ms": med(gpu), "graphics_ms": med(ggpu),
                                          "frame_cpu_ms": med(frame_cpu), "hash": digest}
        out["_machine"] = machine(rc.ctx.info)
    return out
