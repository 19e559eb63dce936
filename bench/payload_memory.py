"""Bytes of the per-triangle shade payload on a large mesh, against the memory estimate.

    python bench/payload_memory.py [--scene mesh10m] [--size 1024] [--render]

For each mode: the device buffers the plan makes with the payload off and
forced on (polyshade.render.plan, the bytes the renderer allocates), the
payload's own bytes and the chunks of faces; the rule's default. With
``--render``: the peak resident memory of a process rendering the scene's
Phong frame once with the payload off, then on (each in its own process),
beside ``polyshade.scene.limits``' estimate for the scene. Prints a table.
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import os
import resource
import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
PAYLOAD_BUFFERS = ("tri_points", "tri_normals", "tri_colors")


def render_once(scene_name: str, size: int, payload: int) -> None:
    """In a process of its own: render the Phong frame once; print peak RSS (MiB) and the frame's GPU ms."""
    from polyshade import Renderer
    from polyshade.cli.bench import bench_scene
    from polyshade.scene.prepare import prepare

    prep = prepare(bench_scene(scene_name, ROOT / "bench" / "data", quick=False))
    prep = dataclasses.replace(prep, mode="phong", width=size, height=size)
    with Renderer(shader_defines={"POLYSHADE_PAYLOAD": payload}) as r:
        frame = r.render(prep)
        backend = r.upload(prep)
        out = {"rss_mib": resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024,
               "gpu_ms": sum(frame.timings.values()), "payload_ms": frame.timings.get("payload", 0.0),
               "allocated": backend.allocated_bytes, "chunks": frame.chunks}
    print(json.dumps(out))


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--scene", default="mesh10m")
    ap.add_argument("--size", type=int, default=1024)
    ap.add_argument("--render", action="store_true", help="also render the Phong frame, payload off and on")
    ap.add_argument("--worker", type=int, default=None, help=argparse.SUPPRESS)
    args = ap.parse_args(argv)
    if args.worker is not None:
        render_once(args.scene, args.size, args.worker)
        return 0

    from polyshade.cli.bench import bench_scene
    from polyshade.render.plan import make_plan
    from polyshade.scene import limits
    from polyshade.scene.prepare import prepare

    scene = bench_scene(args.scene, ROOT / "bench" / "data", quick=False)
    base = prepare(scene)
    nf = len(base.faces)
    estimate = limits.check_memory(args.scene, nf, 0, args.size * args.size)
    print(f"{args.scene}: {nf:,d} triangles at {args.size}x{args.size}; memory estimate "
          f"(polyshade.scene.limits) {estimate / 2**20:,.0f} MiB")
    print("| mode | buffers MiB, payload off | buffers MiB, payload on | payload MiB | bytes a triangle | "
          "chunks off / on | default |")
    print("|---|---|---|---|---|---|---|")
    for mode in ("flat", "gouraud", "phong"):
        prep = dataclasses.replace(base, mode=mode, width=args.size, height=args.size)
        off, on = make_plan(prep, payload=False), make_plan(prep, payload=True)
        pay = sum(on.buffers.get(k, 0) for k in PAYLOAD_BUFFERS)
        default = "on" if make_plan(prep).payload else "off"
        print(f"| {mode} | {sum(off.buffers.values()) / 2**20:,.1f} | {sum(on.buffers.values()) / 2**20:,.1f} | "
              f"{pay / 2**20:,.1f} | {pay / nf:.0f} | {len(off.chunks)} / {len(on.chunks)} | {default} |")
    if args.render:
        print("\n| phong frame | peak RSS MiB | allocated device MiB | GPU ms | payload pass ms | chunks |")
        print("|---|---|---|---|---|---|")
        for payload in (0, 1):
            cmd = [sys.executable, str(Path(__file__).resolve()), "--scene", args.scene, "--size", str(args.size),
                   "--worker", str(payload)]
            res = subprocess.run(cmd, capture_output=True, text=True, env=dict(os.environ))
            if res.returncode != 0:
                raise SystemExit(res.stderr[-3000:])
            d = json.loads(res.stdout.strip().splitlines()[-1])
            print(f"| payload {'on' if payload else 'off'} | {d['rss_mib']:,.0f} | {d['allocated'] / 2**20:,.0f} | "
                  f"{d['gpu_ms']:.1f} | {d['payload_ms']:.1f} | {d['chunks']} |")
    return 0


if __name__ == "__main__":
    sys.exit(main())
