"""Facet-pass nanoseconds a triangle and whole-frame ratios, this checkout against another, in one run.

    python bench/facet_pass.py [--also DIR] [--also-label NAME] [--scenes ico6 ico8] [--modes ...]
                               [--rounds 2] [--frames 5] [--size 1024] [--pass facet] [--json FILE]

The scenes of `polyshade bench` (ico6: 81,920 triangles, ico8: 1,310,720)
at 1024². Each checkout renders in a process of its own (its host/ as the
package polyshade, its glsl/ beside it), the checkouts alternating round by
round, since this machine's speed swings by up to 2x for minutes at a time:
compare within one run only. Within a process the compute backend and
lavapipe's graphics pipeline (each in its own Vulkan context, as in `polyshade
bench`) alternate frame by frame. Per row: the facet pass's GPU ms (its
timestamp span: the culling dispatch and, where there is one, its draw
variant) over the triangle count, the compute and graphics frames' GPU ms
and their ratio (graphics / compute: above 1 the compute backend is
faster), and the compute frame's CPU ms (the process's CPU time a frame,
every lavapipe thread; unlike the timestamps it does not count time other
processes held the cores). Figures: median over rounds of each round's
median of ``--frames`` frames after 2 warm-up frames. ``--pass vertex`` (or
any other pass of Frame.timings) times that pass in the facet pass's place. Also checks that the
two checkouts' images are the same bits (colour and visibility hashes).
Prints a Markdown table; ``--json FILE`` writes every figure with the machine.
"""

from __future__ import annotations

import argparse
import json
import statistics
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT / "bench"))


def worker(args) -> None:
    """Run inside a checkout's process: print the figures of every scene and mode as JSON."""
    import report  # bench/report.py: the timing loop shared with exclusive_blocks.py

    rows = [(name, name, args.size) for name in args.scenes]
    print(json.dumps(report.time_pass(rows, args.modes, args.frames, args.data, args.pass_name)))


def main(argv=None) -> int:
    import report  # bench/report.py: the Markdown table

    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    report.add_checkout_options(ap, str(ROOT / "bench" / "data"))
    ap.add_argument("--scenes", nargs="+", default=["ico6", "ico8"])
    ap.add_argument("--modes", nargs="+", default=["flat", "gouraud", "phong"])
    ap.add_argument("--rounds", type=int, default=2)
    ap.add_argument("--frames", type=int, default=5)
    ap.add_argument("--size", type=int, default=1024)
    ap.add_argument("--pass", dest="pass_name", default="facet", help="the pass timed (a key of Frame.timings)")
    args = ap.parse_args(argv)
    if args.worker:
        worker(args)
        return 0

    checkouts = report.checkouts(args.also, args.also_label)
    runs, machine = report.rounds_in_checkouts(__file__, ["--size", args.size, "--frames", args.frames, "--data",
                                                          args.data, "--pass", args.pass_name, "--scenes", *args.scenes,
                                                          "--modes", *args.modes],
                                               checkouts, args.rounds)
    timed = f"{args.pass_name}_ms"  # report.time_pass's key for the pass timed
    per = {n: {key: [res[key] for res in rs] for key in rs[0]} for n, rs in runs.items()}
    names = list(checkouts)
    med = statistics.median
    header = ["scene", "mode"]
    for n in names:
        header += [f"{n}: {args.pass_name} ns a triangle", f"{n}: compute GPU ms", f"{n}: graphics / compute",
                   f"{n}: frame CPU ms"]
    if len(names) == 2:
        header += [f"{args.pass_name} ms, first / second", "same bits"]
    rows, figures = [], {"machine": machine, "checkouts": names, "rows": {}}
    for key in per[names[-1]]:
        scene, mode = key.split("/")
        row = [scene, mode]
        fig = {}
        for n in names:
            rs = per[n][key]
            tri = rs[0]["triangles"]
            facet = med(r[timed] for r in rs)
            gpu = med(r["gpu_ms"] for r in rs)
            ratio = med(r["graphics_ms"] / r["gpu_ms"] for r in rs)
            fcpu = med(r["frame_cpu_ms"] for r in rs)
            row += [f"{1e6 * facet / tri:.1f}", f"{gpu:.1f}", f"{ratio:.2f}", f"{fcpu:.1f}"]
            fig[n] = dict(triangles=tri, **{timed: facet, f"{args.pass_name}_ns": 1e6 * facet / tri}, gpu_ms=gpu,
                          graphics_ms=med(r["graphics_ms"] for r in rs), ratio=ratio, frame_cpu_ms=fcpu,
                          hashes=sorted({r["hash"] for r in rs}))
        if len(names) == 2:
            a, b = per[names[0]][key], per[names[1]][key]
            row.append(f"{med(x[timed] / y[timed] for x, y in zip(a, b)):.2f}")
            row.append("yes" if {r["hash"] for r in a} == {r["hash"] for r in b} else "NO")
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
