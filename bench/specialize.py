"""Specialized against general pipelines, on scenes that drop terms.

    python bench/specialize.py [--size 1024] [--frames 7]

For each scene and mode, the specialized variant (terms, camera type and
light counts fixed per scene, only the buffers the plan needs) and the
general one (`specialize=False`: every term, counts read per frame, every
buffer) are rendered alternately, frame by frame, so that the machine's
swings in speed hit both alike; the table gives median GPU milliseconds,
their ratio and the bytes each uploads. Written to docs/benchmarks.md.
"""

from __future__ import annotations

import argparse
import statistics
import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))
import report  # noqa: E402

from polyshade import Renderer, Scene  # noqa: E402

SCENES = {
    "ambient only": "ambient.toml",
    "one directional, no specular": "diffuse-directional.toml",
    "eight point lights, specular": "eight-points.toml",
}


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--size", type=int, default=1024)
    ap.add_argument("--frames", type=int, default=7)
    ap.add_argument("--out", default=str(report.ROOT / "docs" / "benchmarks.md"))
    ap.add_argument("--no-write", action="store_true")
    args = ap.parse_args(argv)
    rows = []
    with Renderer() as r:
        for label, file in SCENES.items():
            scene = Scene.load(report.ROOT / "scenes" / file).replace(width=args.size, height=args.size)
            for mode in ("flat", "gouraud", "phong"):
                for spec in (True, False):
                    for _ in range(2):
                        r.render(scene, mode=mode, specialize=spec)
                times = {True: [], False: []}
                for _ in range(args.frames):
                    for spec in (True, False):
                        times[spec].append(r.render(scene, mode=mode, specialize=spec).gpu_ms)
                plans = {s: r.upload(scene, mode=mode, specialize=s).plan for s in (True, False)}
                s_ms, g_ms = statistics.median(times[True]), statistics.median(times[False])
                row = [label, mode, s_ms, g_ms, g_ms / s_ms, plans[True].upload_bytes, plans[False].upload_bytes]
                rows.append(row)
                print(" | ".join(f"{v:.2f}" if isinstance(v, float) else str(v) for v in row), flush=True)
        machine = report.machine(r.ctx.info)
    header = ["scene", "mode", "specialized ms", "general ms", "general / specialized",
              "specialized bytes uploaded", "general bytes uploaded"]
    table = report.markdown_table(header, rows)
    print(table)
    if not args.no_write:
        body = (f"## Specialized against general pipelines ({args.size}x{args.size}, `bench/specialize.py`)\n\n"
                f"Machine: {machine}. Median GPU time (timestamps, all passes) of {args.frames} frames each, "
                f"the two variants alternating frame by frame after 2 warm-up frames. Bytes uploaded: the "
                f"scene data sent from the host (positions, normals, faces, materials, lights, frame "
                f"constants), not the work buffers.\n\n{table}\n")
        report.write_section(Path(args.out), "specialize", body)
        print(f"wrote {args.out}")


if __name__ == "__main__":
    main()
