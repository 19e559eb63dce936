"""Milliseconds per pass and per frame: icospheres at 1024x1024, each mode.

    python bench/frame.py [--size 1024] [--subdivisions 4 6 8] [--frames 7]

Every configuration is warmed up (shaders compiled, buffers uploaded,
command buffers recorded) before its frames are timed; the table gives
medians of GPU time per pass (timestamp queries) and of wall time per
frame. Writes the table, with the machine, to docs/benchmarks.md.
"""

from __future__ import annotations

import argparse
import statistics
import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))
import report  # noqa: E402

from polyshade import Camera, Image, Light, Material, Object, Renderer, Scene  # noqa: E402
from polyshade.scene.prepare import prepare  # noqa: E402

PASSES = ["clear", "vertex", "facet", "raster", "shade"]  # raster includes the clip pass


def sphere_scene(subdivisions: int, size: int) -> Scene:
    return Scene(
        image=Image(width=size, height=size),
        camera=Camera(eye=(0.0, 0.0, 2.6), fov_y=45.0),
        lights=[Light(type="directional", direction=(-1.0, -1.0, -1.0)),
                Light(type="point", position=(2.0, 2.0, 2.0))],
        objects=[Object(primitive="icosphere", params={"subdivisions": subdivisions},
                        material=Material(ks=0.5, shininess=32.0))],
    )


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--size", type=int, default=1024)
    ap.add_argument("--subdivisions", type=int, nargs="+", default=[4, 6, 8])
    ap.add_argument("--frames", type=int, default=7)
    ap.add_argument("--out", default=str(report.ROOT / "docs" / "benchmarks.md"))
    ap.add_argument("--no-write", action="store_true")
    args = ap.parse_args(argv)

    rows = []
    with Renderer() as r:
        for sub in args.subdivisions:
            prep = prepare(sphere_scene(sub, args.size))
            tris = len(prep.faces)
            for mode in ("flat", "gouraud", "phong"):
                p = prep.__class__(**{**prep.__dict__, "mode": mode})
                for _ in range(2):
                    r.render(p)
                frames = [r.render(p) for _ in range(args.frames)]
                med = {k: statistics.median(f.timings.get(k, 0.0) for f in frames) for k in PASSES}
                gpu = statistics.median(f.gpu_ms for f in frames)
                wall = statistics.median(f.wall_ms for f in frames)
                row = [sub, tris, mode] + [med[k] for k in PASSES] + [gpu, wall]
                rows.append(row)
                print(" ".join(f"{v:>9.2f}" if isinstance(v, float) else f"{v!s:>9}" for v in row), flush=True)
        machine = report.machine(r.ctx.info)
    header = ["subdiv", "triangles", "mode"] + [f"{k} ms" for k in PASSES] + ["GPU ms", "wall ms"]
    table = report.markdown_table(header, rows)
    print(table)
    if not args.no_write:
        body = (f"## Frame time per pass ({args.size}x{args.size}, icosphere, `bench/frame.py`)\n\n"
                f"Machine: {machine}. Medians of {args.frames} frames after 2 warm-up frames; "
                f"GPU times from timestamp queries, wall time of `Renderer.render` (submit, wait, readback, "
                f"conversion to numpy).\n\n{table}\n")
        report.write_section(Path(args.out), "frame", body)
        print(f"wrote {args.out}")


if __name__ == "__main__":
    main()
