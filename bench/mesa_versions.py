"""Pass by pass, this checkout on two Mesa versions (or any two Python interpreters), side by side.

    python bench/mesa_versions.py --python mesa25=DIR/python [--rows ico6@1024 fullscreen4@1024]
                                  [--modes flat gouraud phong] [--define POLYSHADE_EARLY_OUT=1]
                                  [--rounds 3] [--frames 5] [--json FILE]

DIR/python: an interpreter that runs this checkout on another lavapipe, such
as the one `bench/debian13_lavapipe.sh DIR` makes for Debian 13's Mesa 25 on
a Debian 12 machine. This interpreter (label "this") runs beside it. Each
round runs every interpreter in a fresh process of its own, alternating
round by round (the order flipped every other round), since this machine's
speed swings by up to 2x for minutes at a time. A process renders each row
(a scene of `polyshade bench` at a size) in each mode with the compute
backend and with lavapipe's graphics pipeline, frames alternating: two
warm-up frames, then the median of ``--frames``. Per interpreter: GPU ms of
the facet, raster and shade passes, the compute frame's and the graphics
pipeline's GPU ms; then the compute GPU ms of each interpreter over the
first one's, and whether the images are the same bits (they may differ
between Mesa versions: a different LLVM may round a float differently).
A ``--define`` (a shader define or POLYSHADE_ switch, as
``Renderer(shader_defines=...)`` takes it) adds a second compute column
per interpreter with it set, its GPU ms over the plain one's. Prints a
Markdown table; ``--json FILE`` writes every figure with each
interpreter's machine line.
"""

from __future__ import annotations

import argparse
import json
import os
import statistics
import sys
import tempfile
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT / "bench"))

PASSES = ("facet", "raster", "shade")


def parse_define(text: str):
    name, eq, value = text.partition("=")
    if not eq or not name:
        raise SystemExit(f"mesa_versions.py: --define {text!r}: expected NAME=VALUE")
    return name, int(value) if value.lstrip("-").isdigit() else value


def worker(args) -> None:
    """Inside one interpreter's process: every row and mode, as one JSON line."""
    import dataclasses

    import report
    from polyshade import Renderer
    from polyshade.cli.bench import bench_scene
    from polyshade.scene.prepare import prepare
    from polyshade.science.report import machine

    defines = dict(parse_define(d) for d in args.define)
    med = statistics.median
    renderers = {"plain": Renderer()}
    if defines:
        renderers["define"] = Renderer(shader_defines=defines)
    graphics = Renderer()
    out = {"_machine": machine(graphics.ctx.info)}
    try:
        for spec in args.rows:
            name, _, size = spec.partition("@")
            base = prepare(bench_scene(name, Path(args.data), quick=False))
            for mode in args.modes:
                prep = dataclasses.replace(base, mode=mode, width=int(size), height=int(size))
                gprep = dataclasses.replace(prep, backend="graphics")
                for _ in range(2):
                    for r in renderers.values():
                        r.render(prep)
                    graphics.render(gprep)
                frames = {k: [] for k in renderers}
                gms = []
                for _ in range(args.frames):
                    for k, r in renderers.items():
                        frames[k].append(r.render(prep))
                    gms.append(graphics.render(gprep).gpu_ms)
                row = {"graphics_ms": med(gms)}
                for k, fs in frames.items():
                    row[k] = {"gpu_ms": med(f.gpu_ms for f in fs),
                              **{p: med(f.timings.get(p, 0.0) for f in fs) for p in PASSES},
                              "digest": report.frame_digest(fs[-1])}
                out[f"{spec}/{mode}"] = row
    finally:
        for r in renderers.values():
            r.close()
        graphics.close()
    print(json.dumps(out))


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--python", action="append", default=[], metavar="LABEL=PATH",
                    help="another interpreter to run beside this one (repeatable)")
    ap.add_argument("--rows", nargs="+", default=["ico6@1024", "rock@1024", "soup2k@1024", "fullscreen@1024",
                                                    "fullscreen4@1024"])
    ap.add_argument("--modes", nargs="+", default=["flat", "gouraud", "phong"],
                    choices=["flat", "gouraud", "phong"])
    ap.add_argument("--define", action="append", default=[], metavar="NAME=VALUE")
    ap.add_argument("--rounds", type=int, default=3)
    ap.add_argument("--frames", type=int, default=5)
    ap.add_argument("--data", default=str(ROOT / "bench" / "data"))
    ap.add_argument("--json", default=None)
    ap.add_argument("--worker", action="store_true", help=argparse.SUPPRESS)
    args = ap.parse_args(argv)
    if args.worker:
        return worker(args)
    for d in args.define:
        parse_define(d)
    pythons = {"this": sys.executable}
    for item in args.python:
        label, eq, path = item.partition("=")
        if not eq or not label or not path:
            raise SystemExit(f"mesa_versions.py: --python {item!r}: expected LABEL=PATH")
        if not os.access(path, os.X_OK):
            raise SystemExit(f"mesa_versions.py: --python {label}: {path} is not an executable file")
        pythons[label] = path
    wargv = ["--rows", *args.rows, "--modes", *args.modes, "--frames", str(args.frames), "--data", args.data]
    for d in args.define:
        wargv += ["--define", d]
    import report

    per = {k: [] for k in pythons}
    machines = {}
    with tempfile.TemporaryDirectory() as tmp:
        for rnd in range(args.rounds):
            order = list(pythons.items())
            if rnd % 2:
                order = order[::-1]
            for label, py in order:
                res = report.run_in_checkout(__file__, wargv, None, tmp, python=py)
                machines[label] = res.pop("_machine")
                per[label].append(res)
                print(f"round {rnd + 1}: {label} done", file=sys.stderr, flush=True)

    med = statistics.median
    labels = list(pythons)
    first = labels[0]
    header = ["row", "mode"]
    for lb in labels:
        header += [f"{lb}: {p} ms" for p in PASSES] + [f"{lb}: GPU ms", f"{lb}: graphics ms",
                                                        f"{lb}: graphics / compute"]
        if args.define:
            header += [f"{lb}: GPU ms with {' '.join(args.define)}", f"{lb}: plain / with"]
    header += [f"{lb} / {first} GPU ms" for lb in labels[1:]] + ["same bits across"]
    rows, figures = [], {"machines": machines, "rounds": per, "defines": args.define}
    for key in per[first][0]:
        spec, mode = key.split("/")
        line = [spec, mode]
        for lb in labels:
            rs = [r[key] for r in per[lb]]
            gpu = med(r["plain"]["gpu_ms"] for r in rs)
            g = med(r["graphics_ms"] for r in rs)
            line += [f"{med(r['plain'][p] for r in rs):.2f}" for p in PASSES]
            line += [f"{gpu:.2f}", f"{g:.2f}", f"{med(r['graphics_ms'] / r['plain']['gpu_ms'] for r in rs):.2f}"]
            if args.define:
                line += [f"{med(r['define']['gpu_ms'] for r in rs):.2f}",
                         f"{med(r['plain']['gpu_ms'] / r['define']['gpu_ms'] for r in rs):.2f}"]
        for lb in labels[1:]:
            ratios = [b[key]["plain"]["gpu_ms"] / a[key]["plain"]["gpu_ms"] for a, b in zip(per[first], per[lb])]
            line.append(f"{med(ratios):.2f} ({min(ratios):.2f}-{max(ratios):.2f})")
        digests = {r[key]["plain"]["digest"] for lb in labels for r in per[lb]}
        line.append("yes" if len(digests) == 1 else "no")
        rows.append(line)
    machine_line = "; ".join(f"{lb}: {m}" for lb, m in machines.items())
    report.print_and_save(machine_line, header, rows, figures, args.json)


if __name__ == "__main__":
    main()
