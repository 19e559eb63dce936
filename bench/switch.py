"""A host switch of a backend off against on, per pass, alternating in one run.

    python bench/switch.py POLYSHADE_UNIFORM_ROWS [--backend compute|graphics] [--rows ico8@1024 ...]
                           [--modes ...] [--rounds 3] [--frames 3] [--output rgba8] [--srgb]
                           [--json FILE] [--section NAME]

SWITCH is a key of ``Renderer(shader_defines=...)`` that the backend
(``--backend``, default compute) reads as a host switch (1 on, 0 off; e.g.
POLYSHADE_UNIFORM_ROWS, which both backends read, POLYSHADE_EXCLUSIVE_BLOCKS,
POLYSHADE_NO_TEXEL_READS with the sense reversed: ``--on 0 --off 1``), or,
in lower case, a field of the prepared scene with its two values (e.g.
``rasterizer --off atomic --on tiled``: one Renderer draws both). The
passes timed: the compute backend's vertex, facet, raster, payload and
shade; the graphics backend's clear, draw and copy. One Renderer renders
with the switch off, another with it on, frame after frame in turn, on the scenes of
`polyshade bench` at the sizes given as scene@size, since this machine's
speed swings by up to 2x for minutes at a time: compare within one run
only. Per row and setting: the GPU ms of each pass (timestamp spans:
Frame.timings) and of the frame, and the frame's CPU ms (the process's CPU
time a frame, every lavapipe thread: unlike the timestamps it does not
count time other processes held the cores), each the median over rounds of
the round's median of ``--frames`` frames after 2 warm-up frames; the
off / on ratios of frame GPU ms and CPU ms (median and range over the
rounds: above 1 the switch makes it faster); whether the two settings give
the same bits (colour and visibility; with ``--output rgba8``, the 8-bit
image: ``--srgb`` encodes it in sRGB). Prints a Markdown table;
``--json FILE`` writes every figure with the machine; ``--section NAME``
also writes the table into docs/benchmarks.md under that section name.
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import statistics
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT / "bench"))

ROWS = ["ico8@1024", "ico6@1024", "rock@1024", "soup2k@1024", "fullscreen@1024", "fullscreen4@1024"]
PASSES = {"compute": ("vertex", "facet", "raster", "payload", "shade"), "graphics": ("clear", "draw", "copy")}


def measure(args) -> dict:
    """{row/mode: {"off": [round figures], "on": [...]}, "_machine": ...}."""
    import report  # bench/report.py
    from polyshade import Renderer
    from polyshade.cli.bench import bench_scene
    from polyshade.scene.prepare import prepare

    field = args.switch.islower()  # a field of the prepared scene, not a shader define
    if field:
        settings = {"off": {args.switch: args.off}, "on": {args.switch: args.on}}
        one = Renderer()
        renderers = {k: one for k in settings}
    else:
        settings = {"off": {args.switch: int(args.off)}, "on": {args.switch: int(args.on)}}
        renderers = {k: Renderer(shader_defines=v) for k, v in settings.items()}
    passes = PASSES[args.backend]
    out = {}
    try:
        data = Path(args.data)
        data.mkdir(parents=True, exist_ok=True)
        for spec in args.rows:
            name, size = spec.split("@")
            base = prepare(bench_scene(name, data, quick=False))
            for mode in args.modes:
                prep = dataclasses.replace(base, mode=mode, width=int(size), height=int(size))
                if args.srgb:
                    prep = dataclasses.replace(prep, srgb=True)
                kw = {"backend": args.backend, **({"output": args.output} if args.output else {})}
                preps = {k: dataclasses.replace(prep, **v) if field else prep for k, v in settings.items()}
                for k, r in renderers.items():
                    r.render(preps[k], **kw), r.render(preps[k], **kw)
                got = {k: [] for k in settings}
                for _ in range(args.rounds):
                    frames = {k: [] for k in settings}
                    cpus = {k: [] for k in settings}
                    for _ in range(args.frames):
                        for k, r in renderers.items():
                            c0 = report.cpu_seconds()
                            frames[k].append(r.render(preps[k], **kw))
                            cpus[k].append(1e3 * (report.cpu_seconds() - c0))
                    for k, fs in frames.items():
                        med = statistics.median
                        got[k].append({"triangles": len(base.faces), "gpu_ms": med(f.gpu_ms for f in fs),
                                       "frame_cpu_ms": med(cpus[k]), "hash": report.frame_digest(fs[-1]),
                                       **{f"{p}_ms": med(f.timings.get(p, 0.0) for f in fs) for p in passes}})
                out[f"{spec}/{mode}"] = got
                print(f"{spec} {mode} done", file=sys.stderr, flush=True)
        out["_machine"] = report.machine(renderers["on"].ctx.info)
    finally:
        for r in set(renderers.values()):
            r.close()
    return out


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("switch", help="the shader_defines key, e.g. POLYSHADE_UNIFORM_ROWS")
    ap.add_argument("--off", default="0", help="its value for the 'off' renderer (default 0)")
    ap.add_argument("--on", default="1", help="its value for the 'on' renderer (default 1)")
    ap.add_argument("--backend", choices=sorted(PASSES), default="compute", help="the backend timed")
    ap.add_argument("--rows", nargs="+", default=ROWS, help="scene@size, scenes of `polyshade bench`")
    ap.add_argument("--modes", nargs="+", default=["flat", "gouraud", "phong"])
    ap.add_argument("--rounds", type=int, default=3)
    ap.add_argument("--frames", type=int, default=3)
    ap.add_argument("--output", choices=["rgba8"], default=None, help="8-bit output (default: float colour)")
    ap.add_argument("--srgb", action="store_true", help="encode the output in sRGB")
    ap.add_argument("--data", default=str(ROOT / "bench" / "data"))
    ap.add_argument("--json", default=None, help="write every figure, with the machine, to this file")
    ap.add_argument("--section", default=None, help="write the table into docs/benchmarks.md under this name")
    args = ap.parse_args(argv)

    import report  # bench/report.py

    per = measure(args)
    machine = per.pop("_machine")
    med = statistics.median
    passes = PASSES[args.backend]
    header = ["scene", "image", "mode"]
    for k in ("off", "on"):
        header += [f"{k}: {p} ms" for p in passes] + [f"{k}: GPU ms"]
    header += ["GPU off / on (range)", "frame CPU off / on (range)", "same bits"]
    rows, figures = [], {"machine": machine, "backend": args.backend, "switch": args.switch, "off": args.off,
                         "on": args.on, "rounds": args.rounds, "frames": args.frames, "rows": {}}
    for key, got in per.items():
        spec, mode = key.split("/")
        scene, size = spec.split("@")
        row = [scene, f"{size}²", mode]
        fig = {}
        for k in ("off", "on"):
            rs = got[k]
            fig[k] = {q: med(r[q] for r in rs) for q in rs[0] if q.endswith("_ms")}
            fig[k]["hashes"] = sorted({r["hash"] for r in rs})
            fig[k]["per_round"] = rs
            row += [f"{fig[k][f'{p}_ms']:.2f}" for p in passes] + [f"{fig[k]['gpu_ms']:.1f}"]
        for q in ("gpu_ms", "frame_cpu_ms"):
            r = [a[q] / b[q] for a, b in zip(got["off"], got["on"])]
            row.append(f"{med(r):.2f} ({min(r):.2f}-{max(r):.2f})")
            fig[f"{q} off / on"] = r
        same = fig["off"]["hashes"] == fig["on"]["hashes"]
        row.append("yes" if same else "NO")
        fig["same_bits"] = same
        rows.append(row)
        figures["rows"][key] = fig
    table = report.markdown_table(header, rows)
    print(f"Machine: {machine}; backend {args.backend}\n")
    print(table)
    if args.json:
        from polyshade.files import publish

        publish(args.json, json.dumps(figures, indent=1) + "\n", force=True, flag="--json")
    if args.section:
        cmd = " ".join(["python bench/switch.py", args.switch, "--backend", args.backend, "--off", args.off,
                        "--on", args.on, "--rows", *args.rows, "--rounds", str(args.rounds),
                        "--frames", str(args.frames)])
        body = (f"Machine: {machine}. Backend {args.backend}. `{cmd}`: {args.switch}={args.off} (off) and "
                f"{args.switch}={args.on} (on), "
                f"frame by frame in turn; medians over {args.rounds} rounds of {args.frames} frames.\n\n{table}\n")
        report.write_section(ROOT / "docs" / "benchmarks.md", args.section, body)
    return 0


if __name__ == "__main__":
    sys.exit(main())
