"""Large triangles and full-screen frames, this checkout against another, in one run.

    python bench/exclusive_blocks.py [--also DIR] [--also-label NAME] [--rows fullscreen@1024 ...]
                                     [--modes ...] [--rounds 3] [--frames 5] [--json FILE]

The scenes of `polyshade bench` where raster_large.comp does most of the
rasterizing (two full-screen triangles, under two lights and under four;
2k triangles of ~500 px; two full-screen triangles at 4096²) and the dense
icospheres (ico6: 82k triangles, ico8: 1.3M), where it has next to nothing
to do, at the sizes given as scene@size. Each checkout renders in a process
of its own (its host/ as the package polyshade, its glsl/ beside it), the
checkouts alternating round by round, since this machine's speed swings by
up to 2x for minutes at a time: compare within one run only. Within a
process the compute backend and lavapipe's graphics pipeline (each in its
own Vulkan context, as in `polyshade bench`) alternate frame by frame. Per
row and checkout: the raster span's GPU ms (the clip pass, the count pass
and raster_large: Frame.timings["raster"]), the compute frame's GPU ms, the
graphics / compute ratio (above 1 the compute backend is faster) and the
compute frame's CPU ms (the process's CPU time a frame, every lavapipe
thread; unlike the timestamps it does not count time other processes held
the cores); each the median over rounds of the round's median of
``--frames`` frames after 2 warm-up frames. With two checkouts, the
first / second ratio of GPU ms and of frame CPU ms, median and range over
the rounds, and whether the images are the same bits (colour and
visibility hashes). Prints a Markdown table; ``--json FILE`` writes every
figure with the machine.
"""

from __future__ import annotations

import argparse
import json
import statistics
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT / "bench"))

ROWS = ["fullscreen@1024", "fullscreen4@1024", "soup2k@1024", "ico6@1024", "ico8@1024", "fullscreen@4096"]


def worker(args) -> None:
    """Run inside a checkout's process: print the figures of every row and mode as JSON."""
    import report  # bench/report.py: the timing loop shared with facet_pass.py

    rows = [(spec, spec.split("@")[0], int(spec.split("@")[1])) for spec in args.rows]
    print(json.dumps(report.time_pass(rows, args.modes, args.frames, args.data, "raster")))


def main(argv=None) -> int:
    import report  # bench/report.py: running a checkout's worker, the Markdown table

    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    report.add_checkout_options(ap, str(ROOT / "bench" / "data"))
    ap.add_argument("--rows", nargs="+", default=ROWS, help="scene@size, scenes of `polyshade bench`")
    ap.add_argument("--modes", nargs="+", default=["flat", "gouraud", "phong"])
    ap.add_argument("--rounds", type=int, default=3)
    ap.add_argument("--frames", type=int, default=5)
    args = ap.parse_args(argv)
    if args.worker:
        worker(args)
        return 0

    checkouts = report.checkouts(args.also, args.also_label)
    # the order flips every round, so neither checkout always runs first
    runs, machine = report.rounds_in_checkouts(__file__, ["--frames", args.frames, "--data", args.data,
                                                          "--rows", *args.rows, "--modes", *args.modes],
                                               checkouts, args.rounds, flip=True)
    per = {n: {key: [res[key] for res in rs] for key in rs[0]} for n, rs in runs.items()}
    names = list(checkouts)
    med = statistics.median
    header = ["scene", "image", "mode"]
    for n in names:
        header += [f"{n}: raster ms", f"{n}: GPU ms", f"{n}: graphics / compute", f"{n}: frame CPU ms"]
    if len(names) == 2:
        header += ["GPU ms first / second (range)", "frame CPU first / second (range)", "same bits"]
    rows, figures = [], {"machine": machine, "checkouts": names, "rounds": args.rounds, "frames": args.frames,
                         "rows": {}}
    for key in per[names[-1]]:
        spec, mode = key.split("/")
        scene, size = spec.split("@")
        row = [scene, f"{size}²", mode]
        fig = {}
        for n in names:
            rs = per[n][key]
            fig[n] = dict(triangles=rs[0]["triangles"], raster_ms=med(r["raster_ms"] for r in rs),
                          gpu_ms=med(r["gpu_ms"] for r in rs), graphics_ms=med(r["graphics_ms"] for r in rs),
                          ratio=med(r["graphics_ms"] / r["gpu_ms"] for r in rs),
                          frame_cpu_ms=med(r["frame_cpu_ms"] for r in rs), hashes=sorted({r["hash"] for r in rs}),
                          per_round=rs)
            f = fig[n]
            row += [f"{f['raster_ms']:.2f}", f"{f['gpu_ms']:.1f}", f"{f['ratio']:.2f}", f"{f['frame_cpu_ms']:.1f}"]
        if len(names) == 2:
            a, b = per[names[0]][key], per[names[1]][key]
            for q in ("gpu_ms", "frame_cpu_ms"):
                r = [x[q] / y[q] for x, y in zip(a, b)]
                row.append(f"{med(r):.2f} ({min(r):.2f}-{max(r):.2f})")
                fig[f"{q} first / second"] = r
            same = {r["hash"] for r in a} == {r["hash"] for r in b}
            row.append("yes" if same else "NO")
            fig["same_bits"] = same
        rows.append(row)
        figures["rows"][key] = fig
    print(f"Machine: {machine}\n")
    print(report.markdown_table(header, rows))
    if args.json:
        from polyshade.files import publish

        publish(args.json, json.dumps(figures, indent=1) + "\n", force=True, flag="--json")
    return 0


if __name__ == "__main__":
    sys.exit(main())
