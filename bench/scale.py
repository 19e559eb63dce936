"""Frames a second against Dask workers and lavapipe threads, the scheduler's cost per task, where a
frame's time goes, and a throughput model for N machines -> docs/scale.md (section bench:scale).

    python bench/scale.py [--frames 48] [--size 256] [--write]

Every configuration runs in its own process (LP_NUM_THREADS is read once, when
lavapipe starts), one after the other in one run, so the ratios between them
are comparable; the absolute numbers swing with the machine's load.
Each configuration renders the same animation twice: "cold" includes starting
the workers' Vulkan contexts and compiling the variant, "warm" is the steady
rate of a batch already under way.
"""

from __future__ import annotations

import argparse
import json
import os
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent

SCENE = """
[image]
width = {size}
height = {size}
[[light]]
type = "point"
position = [-2.0, 1.0, 2.5]
[[object]]
primitive = "icosphere"
subdivisions = 4
[object.material]
ks = 0.6
[animation]
frames = {frames}
orbit = 90.0
[[animation.track]]
key = "light[0].position"
keys = [[0, [-2.0, 1.0, 2.5]], [{last}, [2.0, 1.0, 2.5]]]
"""

# (label, workers (0: in this process), lavapipe threads each)
CONFIGS = [("in process", 0, 2), ("in process", 0, 1), ("Dask", 1, 2), ("Dask", 1, 1), ("Dask", 2, 1),
           ("Dask", 2, 2), ("Dask", 3, 1), ("Dask", 3, 2), ("Dask", 4, 1), ("Dask", 4, 2)]


def one(workers: int, threads: int, frames: int, size: int) -> dict:
    """Run in a child process: the batch twice (cold, warm) in this configuration."""
    from polyshade.batch.jobs import plan
    from polyshade.batch.manifest import Manifest
    from polyshade.batch.run import run
    from polyshade.batch.template import expand
    from polyshade.scene.format import Scene

    tmp = Path(tempfile.mkdtemp(prefix="polyshade-scale-"))
    (tmp / "a.toml").write_text(SCENE.format(size=size, frames=frames, last=frames - 1))
    jobs = plan([Scene.load(tmp / "a.toml")], ["phong"], names=["a"])
    out = {"workers": workers, "threads": threads}
    passes = []

    def batch(name, executor=None, renderer=None):
        (tmp / name).mkdir()
        outputs = expand(str(tmp / name / "{frame:04d}.png"), [j.fields for j in jobs])
        t = time.perf_counter()
        s = run(jobs, outputs, Manifest(tmp / name / "manifest.jsonl"), executor=executor, renderer=renderer)
        wall = time.perf_counter() - t
        recs = s.records
        split = {k: sum(r["host_ms"].get(k, 0.0) for r in recs) / len(recs)
                 for k in ("prepare", "compile", "render", "encode", "other")}
        split["write (caller)"] = sum(r["write_ms"] for r in recs) / len(recs)
        split["gpu"] = sum(r["gpu_ms"] for r in recs) / len(recs)
        passes.append({"pass": name, "wall_s": wall, "fps": len(recs) / wall, "per_frame_ms": split,
                       "bytes": statistics.mean(r["bytes"] for r in recs),
                       "workers_used": len({r["worker"] for r in recs})})

    if workers == 0:
        from polyshade.render.renderer import Renderer

        t = time.perf_counter()
        with Renderer() as r:
            out["startup_s"] = time.perf_counter() - t
            batch("cold", renderer=r)
            batch("warm", renderer=r)
    else:
        from polyshade.batch.cluster import connect

        t = time.perf_counter()
        with connect(workers, threads=threads, announce=lambda line: None) as client:
            out["startup_s"] = time.perf_counter() - t
            batch("cold", executor=client)
            batch("warm", executor=client)
            if workers == 2 and threads == 1:
                out["scheduler"] = scheduler_cost(client)
    out["passes"] = passes
    return out


def _noop(x):
    return x


def scheduler_cost(client) -> dict:
    """Seconds a task costs the scheduler: many no-op tasks at once, and one at a time (round trip)."""
    n = 2000
    t = time.perf_counter()
    futures = client.map(_noop, range(n), pure=False)
    client.gather(futures)
    many = (time.perf_counter() - t) / n
    del futures
    trips = []
    for i in range(100):
        t = time.perf_counter()
        client.submit(_noop, i, pure=False).result()
        trips.append(time.perf_counter() - t)
    payload = b"x" * 200_000
    t = time.perf_counter()
    client.gather(client.map(_noop, [payload] * 200, pure=False))
    per_mb = (time.perf_counter() - t) / (200 * 2 * len(payload) / 1e6)  # there and back
    return {"per_task_s": many, "round_trip_s": statistics.median(trips), "transfer_s_per_mb": per_mb}


def report(result: dict) -> str:
    """The measured section of docs/scale.md: the tables and the model, from one run's figures."""
    from polyshade.science.report import markdown_table

    rows, speed = [], []
    for r in result["rows"]:
        w = {x["pass"]: x for x in r["passes"]}
        where = "this process" if r["workers"] == 0 else f"{r['workers']} worker(s)"
        if max(1, r["workers"]) * r["threads"] > result.get("cores", 2):
            where += " (oversubscribed)"
        rows.append([r["label"], where, r["threads"], r["startup_s"], w["cold"]["fps"], w["warm"]["fps"],
                     w["warm"]["workers_used"]])
        split = w["warm"]["per_frame_ms"]
        speed.append([f"{r['label']}, {where} x {r['threads']}"] +
                     [split[k] for k in ("prepare", "compile", "render", "gpu", "encode", "other", "write (caller)")])
    base = next(r for r in result["rows"] if r["workers"] == 1 and r["threads"] == 2)
    sched = next(r["scheduler"] for r in result["rows"] if "scheduler" in r)
    best = max(x["fps"] for r in result["rows"] for x in r["passes"] if x["pass"] == "warm")
    wbase = {x["pass"]: x for x in base["passes"]}["warm"]
    frame_bytes = wbase["bytes"]
    worker_ms = sum(wbase["per_frame_ms"][k] for k in ("prepare", "compile", "render", "encode", "other"))
    write_ms = wbase["per_frame_ms"]["write (caller)"]
    group = 8
    f_sched = group / sched["per_task_s"]
    caller_s = write_ms / 1e3 + frame_bytes / 1e6 * sched["transfer_s_per_mb"] / 2
    f_caller = 1.0 / caller_s
    limit = min(f_sched, f_caller)
    n_star = limit / best
    lines = [
        f"Measured {result['machine']}; {result['frames']} frames of an icosphere of 5,120 faces, "
        f"{result['size']}x{result['size']}, Phong, every frame a new scene (an orbit and a moving light); "
        f"each configuration in its own process, one after the other in one run.",
        "",
        "Frames a second (cold: starting the workers' Vulkan contexts and compiling the variant included, "
        "the cluster's own start-up apart; warm: the same batch again on the same workers):",
        "",
        markdown_table(["", "where", "lavapipe threads each", "start-up s", "cold frames/s", "warm frames/s",
                        "workers used"], rows),
        "",
        "Where a frame's time goes (warm pass, milliseconds a frame, on the machine that rendered it; "
        "gpu is part of render; write is the caller's atomic write with fsync):",
        "",
        markdown_table(["", "prepare", "compile", "render", "gpu", "encode PNG", "other", "write (caller)"], speed),
        "",
        "The scheduler (2-worker LocalCluster): "
        f"{1e3 * sched['per_task_s']:.2f} ms a task with 2,000 no-op tasks in flight, "
        f"{1e3 * sched['round_trip_s']:.1f} ms for one task's round trip, "
        f"{1e3 * sched['transfer_s_per_mb']:.1f} ms a MB sent to a worker and back.",
        "",
        "### A model for N machines",
        "",
        f"- One machine renders at most F_m = {best:.1f} frames/s here (the best warm rate above); a frame "
        f"costs a worker {worker_ms:.0f} ms of host time.",
        f"- The scheduler spends c = {1e3 * sched['per_task_s']:.2f} ms a task; with tasks of G = {group} frames "
        f"it can hand out G / c = {f_sched:,.0f} frames/s, whatever the number of workers.",
        f"- The caller receives each frame ({frame_bytes / 1e3:.1f} KB of PNG) and writes it: "
        f"{write_ms:.1f} ms of write and fsync plus {1e3 * frame_bytes / 1e6 * sched['transfer_s_per_mb'] / 2:.2f} "
        f"ms of transfer, so it keeps up with at most {f_caller:,.0f} frames/s.",
        f"- Throughput(N) = min(N x F_m, G / c, caller) = min({best:.1f} N, {f_sched:,.0f}, {f_caller:,.0f}) "
        f"frames/s: linear up to N* = {n_star:.0f} machines like this one, after which the "
        f"{'caller writing to storage' if f_caller < f_sched else 'scheduler'} is the limit. Past that, "
        f"`--write-on-workers` (each worker writes its frames to a shared output path, still through publish, "
        f"and sends back only the hash) takes the writes and the transfer off the caller, leaving it the "
        f"manifest, and larger tasks (G) take load off the scheduler.",
    ]
    return "\n".join(lines)


BREAKEVEN_FRAMES = (64, 128, 256, 512)
BREAKEVEN_REPEATS = 2  # each size twice each way, alternating; the faster of the two (the least disturbed)


def breakeven(size: int, counts=BREAKEVEN_FRAMES, workers: int = 2) -> dict:
    """`polyshade render` end to end (a new process each: Python, imports, cluster or Renderer, batch,
    close) in this process (--workers 0) and on a LocalCluster (--workers N), alternating, for batches of
    ``counts`` frames; and the cluster's start-up as the command announces it."""
    import re

    tmp = Path(tempfile.mkdtemp(prefix="polyshade-breakeven-"))
    env = {k: v for k, v in os.environ.items() if k not in ("POLYSHADE_WORKERS", "POLYSHADE_SCHEDULER")}
    rows = []
    for n in counts:
        scene = tmp / f"a{n}.toml"
        scene.write_text(SCENE.format(size=size, frames=n, last=n - 1))
        row = {"frames": n}
        for rep, w in [(rep, w) for rep in range(BREAKEVEN_REPEATS) for w in (0, workers)]:
            out = tmp / f"{n}_{w}_{rep}"
            out.mkdir()
            t = time.perf_counter()
            proc = subprocess.run([sys.executable, "-m", "polyshade", "render", str(scene), "-o",
                                   str(out / "{frame:04d}.png"), "--workers", str(w)], capture_output=True,
                                  text=True, env=env)
            wall = time.perf_counter() - t
            if proc.returncode != 0:
                sys.exit(proc.stderr)
            row.setdefault(f"walls_{w}", []).append(wall)
            row[f"wall_{w}"] = min(row[f"walls_{w}"])
            started = re.search(r"started in ([0-9.]+) s", proc.stderr)
            if started:
                row["startup_s"] = min(row.get("startup_s", 1e9), float(started.group(1)))
        rows.append(row)
        print(f"breakeven {n} frames: in process {row['wall_0']:.1f} s, {workers} workers "
              f"{row[f'wall_{workers}']:.1f} s (cluster start-up {row.get('startup_s', float('nan')):.1f} s)",
              flush=True)
    return {"size": size, "workers": workers, "rows": rows}


def startup_phases(workers: int = 2) -> dict:
    """Run in a child process: seconds to import distributed, start the LocalCluster and its client, open
    each worker's Renderer (its Vulkan context), and close it all; and a Renderer in this process."""
    t0 = time.perf_counter()
    import distributed  # noqa: F401

    t1 = time.perf_counter()
    from polyshade.batch.cluster import connect
    from polyshade.render.renderer import Renderer

    cm = connect(workers=workers, announce=lambda line: None)
    client = cm.__enter__()
    t2 = time.perf_counter()
    client.run(_open_renderer)
    t3 = time.perf_counter()
    cm.__exit__(None, None, None)
    t4 = time.perf_counter()
    with Renderer():
        pass
    t5 = time.perf_counter()
    return {"import_s": t1 - t0, "cluster_s": t2 - t1, "worker_renderer_s": t3 - t2, "close_s": t4 - t3,
            "renderer_here_s": t5 - t4}


def _open_renderer():
    from polyshade.batch import worker

    worker.renderer({})


def breakeven_report(b: dict, machine: str) -> str:
    from polyshade.science.report import markdown_table

    w = b["workers"]
    rows = [[r["frames"], r["wall_0"], r[f"wall_{w}"], r["wall_0"] / r[f"wall_{w}"], r.get("startup_s", "")]
            for r in b["rows"]]
    faster = [r[f"wall_{w}"] < r["wall_0"] for r in b["rows"]]
    first = next((r["frames"] for i, r in enumerate(b["rows"]) if all(faster[i:])), None)
    pays = (f"the cluster is faster at {first} frames and every larger batch measured in this run"
            if first is not None else "the cluster was not faster at the largest batch measured in this run")
    ph = b["phases"]
    total = ph["import_s"] + ph["cluster_s"] + ph["worker_renderer_s"] + ph["close_s"]
    return "\n".join([
        f"The cluster's start-up, in a process of its own ({w} workers): importing distributed "
        f"{ph['import_s']:.2f} s, starting the LocalCluster and its client {ph['cluster_s']:.2f} s, opening each "
        f"worker's Renderer (Vulkan context, in parallel) {ph['worker_renderer_s']:.2f} s, closing it all "
        f"{ph['close_s']:.2f} s: {total:.1f} s in all, against {ph['renderer_here_s']:.2f} s for a Renderer in "
        f"this process. Each worker then compiles the variant at its first frame, as this process does once.",
        "",
        f"Measured {machine}; `polyshade render` end to end (a new process: Python, imports, the cluster or the "
        f"Renderer, the batch, closing), {b['size']}x{b['size']} Phong frames of the animation above, "
        f"`--workers 0` and `--workers {w}` alternating in one run, each "
        f"{BREAKEVEN_REPEATS} times, the faster of the runs (load average {b.get('load', '?')}):",
        "",
        markdown_table(["frames", "in this process s", f"{w} workers s", "speed-up", "cluster start-up s"], rows),
        "",
        f"The cluster's start-up (scheduler, {w} worker processes, the client) as the command announces it; "
        f"each worker then opens its Vulkan context and compiles the variant in its first task. {pays[0].upper()}"
        f"{pays[1:]}.",
    ])


def main():
    p = argparse.ArgumentParser()
    p.add_argument("--frames", type=int, default=48)
    p.add_argument("--size", type=int, default=256)
    p.add_argument("--write", action="store_true", help="write docs/scale.md's measured section")
    p.add_argument("--one", nargs=2, type=int, help=argparse.SUPPRESS)
    p.add_argument("--report", action="store_true", help="only rewrite the report from bench/scale_SIZE.json")
    p.add_argument("--breakeven", action="store_true", help="only the batch size from which a LocalCluster pays "
                                                            "(docs/scale.md, section bench:breakeven-SIZE)")
    p.add_argument("--phases", action="store_true", help=argparse.SUPPRESS)
    args = p.parse_args()
    if args.phases:
        print(json.dumps(startup_phases()))
        return
    if args.breakeven:
        from polyshade.render.renderer import Renderer
        from polyshade.science.report import machine, write_section

        proc = subprocess.run([sys.executable, __file__, "--phases"], capture_output=True, text=True)
        if proc.returncode != 0:
            sys.exit(proc.stderr)
        phases = json.loads(proc.stdout.strip().splitlines()[-1])
        load0 = os.getloadavg()[0]
        b = breakeven(args.size)
        b["phases"] = phases
        b["load"] = f"{load0:.1f} before, {os.getloadavg()[0]:.1f} after"
        with Renderer() as r:
            b["machine"] = machine(r.ctx.info)
        (ROOT / "bench" / f"breakeven_{args.size}.json").write_text(json.dumps(b, indent=1))
        text = breakeven_report(b, b["machine"])
        print(text)
        if args.write:
            write_section(ROOT / "docs" / "scale.md", f"breakeven-{args.size}", text, title="# Scale\n")
        return
    if args.report:
        from polyshade.science.report import write_section

        text = report(json.loads((ROOT / "bench" / f"scale_{args.size}.json").read_text()))
        print(text)
        if args.write:
            write_section(ROOT / "docs" / "scale.md", f"scale-{args.size}", text, title="# Scale\n")
        return
    if args.one:
        print(json.dumps(one(args.one[0], args.one[1], args.frames, args.size)))
        return
    rows = []
    for label, workers, threads in CONFIGS:
        env = dict(os.environ, LP_NUM_THREADS=str(threads))
        proc = subprocess.run([sys.executable, __file__, "--one", str(workers), str(threads), "--frames",
                               str(args.frames), "--size", str(args.size)], capture_output=True, text=True, env=env)
        if proc.returncode != 0:
            sys.exit(proc.stderr)
        r = json.loads(proc.stdout.strip().splitlines()[-1])
        r["label"] = label
        rows.append(r)
        w = {x["pass"]: x for x in r["passes"]}
        print(f"{label:10s} workers {workers} x {threads} threads: startup {r['startup_s']:.2f} s, "
              f"cold {w['cold']['fps']:.1f} frames/s, warm {w['warm']['fps']:.1f} frames/s", flush=True)
    result = {"frames": args.frames, "size": args.size, "rows": rows, "cores": os.cpu_count()}
    from polyshade.render.renderer import Renderer
    from polyshade.science.report import machine

    with Renderer() as r:
        result["machine"] = machine(r.ctx.info)
    (ROOT / "bench" / f"scale_{args.size}.json").write_text(json.dumps(result, indent=1))
    text = report(result)
    print(text)
    if args.write:
        from polyshade.science.report import write_section

        write_section(ROOT / "docs" / "scale.md", f"scale-{args.size}", text, title="# Scale\n")


if __name__ == "__main__":
    main()
