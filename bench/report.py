"""The benchmark scripts' helpers: polyshade.science.report, the repository root, and timing
another checkout beside this one."""

import contextlib
import json
import os
import subprocess
import sys
import tempfile
from pathlib import Path

from polyshade.science.report import machine, markdown_table, write_section  # noqa: F401

ROOT = Path(__file__).resolve().parent.parent


def checkout_label(d: Path) -> str:
    """A checkout's short commit, or its folder's name where it is not a git checkout."""
    rev = subprocess.run(["git", "-C", str(d), "log", "-1", "--format=%h"], capture_output=True, text=True,
                         check=False)
    return rev.stdout.strip() if rev.returncode == 0 and rev.stdout.strip() else Path(d).name


def run_in_checkout(script: str, argv: list, root: Path | None, tmp: str, python: str | None = None) -> dict:
    """``script --worker argv`` in a process of its own that imports polyshade from checkout ``root``
    (None: this one), run by ``python`` (None: this interpreter), with a cache folder of its own in
    ``tmp`` and validation off; the JSON of the last line it prints. A process a checkout (and
    interpreter), so each compiles its own shaders."""
    python = python or sys.executable
    env = dict(os.environ)
    env.pop("POLYSHADE_VALIDATION", None)
    tag = abs(hash((str(root or ROOT), python)))
    if root is not None:
        link = Path(tmp) / f"pp-{tag}"
        link.mkdir(exist_ok=True)
        if not (link / "polyshade").exists():
            (link / "polyshade").symlink_to(Path(root) / "host")
        env["PYTHONPATH"] = str(link)
    env["POLYSHADE_CACHE_DIR"] = os.path.join(tmp, f"cache-{tag}")
    res = subprocess.run([python, str(script), "--worker", *map(str, argv)], env=env,
                         capture_output=True, text=True, cwd=tmp, check=False)
    if res.returncode != 0:
        raise SystemExit(f"worker failed ({root or ROOT}, {python}):\n{res.stderr[-3000:]}")
    return json.loads(res.stdout.strip().splitlines()[-1])


def add_checkout_options(ap, data_default: str) -> None:
    """The options of a script that times this checkout beside another: --also, --also-label, --data,
    --json and the hidden --worker (the script run inside one checkout's process)."""
    import argparse

    ap.add_argument("--also", help="another checkout (e.g. the code before a change) to time beside this one")
    ap.add_argument("--also-label", default=None, help="its name in the table (default: its commit or folder)")
    ap.add_argument("--data", default=data_default)
    ap.add_argument("--json", default=None, help="write every figure, with the machine, to this file")
    ap.add_argument("--worker", action="store_true", help=argparse.SUPPRESS)


def checkouts(also: str | None, also_label: str | None) -> dict:
    """{label: checkout root, None for this one}: ``also`` (another checkout, labelled ``also_label``
    or its commit) first where given, then this checkout."""
    out = {}
    if also:
        out[also_label or checkout_label(Path(also))] = Path(also).resolve()
    out[f"{checkout_label(ROOT)} (this)"] = None
    return out


def rounds_in_checkouts(script: str, argv: list, roots: dict, rounds: int, flip: bool = False) -> tuple:
    """Every round, ``script --worker argv`` once in each checkout of ``roots`` (run_in_checkout), the
    order reversed every other round where ``flip``: ({label: [each round's JSON]}, the machine line)."""
    per = {k: [] for k in roots}
    machine_line = ""
    with tempfile.TemporaryDirectory() as tmp:
        for rnd in range(rounds):
            order = list(roots.items())
            if flip and rnd % 2:
                order = order[::-1]
            for name, root in order:
                res = run_in_checkout(script, argv, root, tmp)
                machine_line = res.pop("_machine")
                per[name].append(res)
                print(f"round {rnd + 1}: {name} done", file=sys.stderr, flush=True)
    return per, machine_line


@contextlib.contextmanager
def device_objects():
    """A Context, a CommandPool and a list to put the Vulkan objects made with them in, each destroyed
    (last made first) when the block ends, then the pool and the context: the micro-benchmarks' frame."""
    from polyshade.gpu.commands import CommandPool
    from polyshade.gpu.context import Context

    ctx = Context()
    pool = CommandPool(ctx)
    made = []
    try:
        yield ctx, pool, made
    finally:
        ctx.wait_idle()
        for obj in reversed(made):
            obj.destroy()
        pool.destroy()
        ctx.close()


def print_and_save(machine_line: str, header: list, rows: list, figures: dict, json_path: str | None) -> None:
    """The machine and the Markdown table on stdout; ``figures`` as JSON to ``json_path`` where given."""
    print(f"Machine: {machine_line}\n")
    print(markdown_table(header, rows))
    if json_path:
        from polyshade.files import publish

        publish(json_path, json.dumps(figures, indent=1) + "\n", force=True, flag="--json")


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
