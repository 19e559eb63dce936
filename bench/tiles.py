"""The visibility passes, atomic against tiled rasterizer, side by side in one run.

    python bench/tiles.py [--sizes 1024 4096] [--scenes ico4 ico6 ico8 soup2k fullscreen rock]
                          [--frames 7] [--no-write]

Per scene and image size, both rasterizers render the same prepared scene
(flat, the cheapest shade pass: visibility does not depend on the mode),
warmed up first, then frame after frame alternately, so a swing of the
machine's speed hits both alike. The figure is the GPU time of the passes
that make the visibility buffer: clear + facet + raster (the facet pass
draws the atomic rasterizer's small triangles; the tiled one's bin, scan
and raster passes are its "raster"), median over the frames. Every pair of
frames must give the same visibility and depth, or the run stops. Writes
the table, with the machine, to docs/rasterization.md ("Tile-binned
rasterizer").
"""

from __future__ import annotations

import argparse
import statistics
import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))
import report  # noqa: E402

from polyshade import Renderer  # noqa: E402
from polyshade.cli.bench import bench_scene  # noqa: E402  (the scenes of polyshade bench, read only)
from polyshade.scene.prepare import prepare  # noqa: E402

VISIBILITY = ("clear", "facet", "raster")
LABELS = {"ico4": "icosphere 5k", "ico6": "icosphere 82k", "ico8": "icosphere 1.3M",
          "soup2k": "2k triangles of ~500 px", "fullscreen": "two full-screen triangles", "rock": "rock 113k"}


def visibility_ms(frame) -> float:
    return sum(frame.timings.get(k, 0.0) for k in VISIBILITY)


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--sizes", type=int, nargs="+", default=[1024, 4096])
    ap.add_argument("--scenes", nargs="+", default=list(LABELS))
    ap.add_argument("--frames", type=int, default=7)
    ap.add_argument("--data", default=str(report.ROOT / "bench" / "data"))
    ap.add_argument("--out", default=str(report.ROOT / "docs" / "rasterization.md"))
    ap.add_argument("--no-write", action="store_true")
    args = ap.parse_args(argv)

    rows = []
    with Renderer() as r:
        for name in args.scenes:
            for size in args.sizes:
                prep = prepare(bench_scene(name, Path(args.data), False).replace(width=size, height=size))
                ms = {"atomic": [], "tiled": []}
                for rz in ms:  # warm: pipelines, lists grown to size
                    r.render(prep, mode="flat", rasterizer=rz)
                    r.render(prep, mode="flat", rasterizer=rz)
                for _ in range(args.frames):
                    frames = {rz: r.render(prep, mode="flat", rasterizer=rz) for rz in ms}
                    a, t = frames["atomic"], frames["tiled"]
                    if not (a.visibility == t.visibility).all() or not (a.depth == t.depth).all():
                        raise SystemExit(f"{name} {size}: the rasterizers' visibility differs")
                    for rz, f in frames.items():
                        ms[rz].append(visibility_ms(f))
                    del frames, a, t
                med = {rz: statistics.median(v) for rz, v in ms.items()}
                row = [LABELS.get(name, name), f"{size}²", len(prep.faces), med["atomic"], med["tiled"],
                       med["atomic"] / med["tiled"]]
                print(" | ".join(f"{v:.2f}" if isinstance(v, float) else str(v) for v in row), flush=True)
                rows.append(row)
                r.forget()
        machine = report.machine(r.device_info)
    header = ["scene", "image", "triangles", "atomic ms", "tiled ms", "atomic / tiled"]
    table = report.markdown_table(header, rows)
    print(table)
    if not args.no_write:
        body = (f"Measured {machine} with `python bench/tiles.py` (GPU ms of clear + facet + raster, median of "
                f"{args.frames} frames, the two rasterizers alternating in one run; above 1 the tiled one is "
                f"faster).\n\n{table}\n")
        report.write_section(Path(args.out), "tiles", body)
    return 0


if __name__ == "__main__":
    sys.exit(main())
