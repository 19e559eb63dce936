"""Rounding drift of the scanline path's incremental form, per span length and precision.

    python bench/scanline_drift.py [--widths 64 256 1024 4096 16384] [--rows 16]

A quad (two triangles) with tilted vertex normals fills an orthographic
image W pixels wide and --rows high, so every scanline is one span about
W pixels long (two, split at the diagonal) and every attribute changes
along it. Each configuration is rendered three ways: the scanline path
(raster = "scanline"), the barycentric path (direct evaluation per pixel),
both with interpolation = "screen" at the given precision, and the float64
reference (polyshade.science.reference). The tables give the max and RMS of the
linear colour differences over the covered pixels (all channels), and the
same for a tall image (--tall-width wide, thousands of rows: long edges,
the row-to-row form) and for a perspective view of a tilted quad with
interpolation = "perspective". Writes docs/scanline.md's generated section.
"""

from __future__ import annotations

import argparse
import sys
import tempfile
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))
import report  # noqa: E402

from polyshade import reference  # noqa: E402
from polyshade.render import scanline as scanline_module  # noqa: E402
from polyshade.scene.prepare import prepare  # noqa: E402
from polyshade.render.renderer import Renderer  # noqa: E402
from polyshade.scene.format import Camera, Image, Light, Material, Object, Scene  # noqa: E402

MATERIAL = Material(color=(0.85, 0.55, 0.3), ka=0.1, kd=0.75, ks=0.6, shininess=20.0)
LIGHTS = [Light(type="directional", direction=(-0.3, -0.2, -1.0), intensity=(1.0, 1.0, 1.0))]
# tilted normals: every attribute (Gouraud colour, Phong normal) varies across the quad
NORMALS = [(-0.5, -0.3, 1.0), (0.6, -0.4, 1.0), (0.4, 0.5, 1.0), (-0.3, 0.6, 1.0)]


def quad_obj(folder: Path, half_w: float, half_h: float) -> str:
    lines = [f"v {x * half_w} {y * half_h} 0" for x, y in ((-1, -1), (1, -1), (1, 1), (-1, 1))]
    lines += [f"vn {a} {b} {c}" for a, b, c in NORMALS]
    lines += ["f 1//1 2//2 3//3", "f 1//1 3//3 4//4"]
    path = folder / f"quad_{half_w:g}_{half_h:g}.obj"
    path.write_text("\n".join(lines) + "\n")
    return str(path)


def flat_view(folder: Path, width: int, height: int) -> Scene:
    """The quad covering 98% of an orthographic view, facing the camera."""
    aspect = width / height
    return Scene(
        image=Image(width=width, height=height),
        camera=Camera(type="orthographic", eye=(0.0, 0.0, 3.0), height=2.0),
        lights=LIGHTS,
        objects=[Object(mesh=quad_obj(folder, 0.98 * aspect, 0.98), normals="file", material=MATERIAL)],
    )


def tilted_view(folder: Path, width: int, height: int) -> Scene:
    """The quad leaning back from a perspective camera: depth, and 1/w, change along every span."""
    return Scene(
        image=Image(width=width, height=height),
        camera=Camera(eye=(0.0, 0.0, 2.2), fov_y=40.0),
        lights=LIGHTS,
        objects=[Object(mesh=quad_obj(folder, 3.0, 1.5), normals="file", rotate=(-70.0, 0.0, 0.0),
                        material=MATERIAL)],
    )


def stats(a: np.ndarray, b: np.ndarray, mask: np.ndarray) -> tuple[float, float]:
    d = np.abs(a.astype(np.float64) - b.astype(np.float64))[mask]
    return float(d.max(initial=0.0)), float(np.sqrt(np.mean(d**2))) if d.size else 0.0


def measure(r: Renderer, scene: Scene, mode: str, precision: str, interpolation: str) -> dict:
    """Max / RMS differences: scanline vs barycentric, scanline vs float64, barycentric vs float64."""
    kw = dict(mode=mode, precision=precision, interpolation=interpolation)
    scan = r.render(scene, raster="scanline", **kw)
    bary = r.render(scene, raster="barycentric", **kw)
    prep = prepare(scene.replace(**kw))
    ref = reference.render(prep)
    covered = bary.visibility >= 0
    if not np.array_equal(scan.visibility, bary.visibility):
        raise AssertionError("scanline and barycentric coverage differ")
    if (scan.color[covered] < 0).any():
        raise AssertionError("a covered pixel was not written by any span")
    mask = np.broadcast_to(covered[..., None], scan.color.shape)
    out = {}
    out["scan_bary"] = stats(scan.color, bary.color, mask)
    out["scan_ref"] = stats(scan.color, ref.color, mask)
    out["bary_ref"] = stats(bary.color, ref.color, mask)
    out["pixels"] = int(covered.sum())
    out["span_ms"] = scan.timings.get("shade", 0.0)
    out["shade_ms"] = bary.timings.get("shade", 0.0)
    return out


def fmt(x: float) -> str:
    return "0" if x == 0 else f"{x:.1e}"


def table(rows: list) -> str:
    header = ["case", "mode", "precision", "span px", "rows", "scan-bary max", "scan-bary rms",
              "scan-ref max", "scan-ref rms", "bary-ref max", "bary-ref rms"]
    lines = ["| " + " | ".join(header) + " |", "|" + "---|" * len(header)]
    for case, mode, prec, span, nrows, m in rows:
        cells = [case, mode, prec, str(span), str(nrows)]
        for key in ("scan_bary", "scan_ref", "bary_ref"):
            cells += [fmt(m[key][0]), fmt(m[key][1])]
        lines.append("| " + " | ".join(cells) + " |")
    return "\n".join(lines)


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--widths", type=int, nargs="+", default=[64, 256, 1024, 4096, 16384])
    ap.add_argument("--rows", type=int, default=16)
    ap.add_argument("--tall-width", type=int, default=48)
    ap.add_argument("--tall-rows", type=int, default=4096)
    ap.add_argument("--modes", nargs="+", default=["gouraud", "phong"])
    ap.add_argument("--out", default=str(report.ROOT / "docs" / "scanline.md"))
    ap.add_argument("--no-write", action="store_true")
    args = ap.parse_args(argv)

    rows = []
    # POISON: a covered pixel no span wrote stays -1, and measure() fails
    with Renderer(shader_defines={"POISON": 1}) as r, tempfile.TemporaryDirectory() as tmp:
        folder = Path(tmp)
        info = r.ctx.info
        precisions = [p for p, ok in (("fp16", info.float16), ("fp32", True), ("fp64", info.float64)) if ok]
        for prec in precisions:
            for mode in args.modes:
                for w in args.widths:
                    m = measure(r, flat_view(folder, w, args.rows), mode, prec, "screen")
                    rows.append(("wide", mode, prec, w, args.rows, m))
                    print(rows[-1][:5], m, flush=True)
                m = measure(r, flat_view(folder, args.tall_width, args.tall_rows), mode, prec, "screen")
                rows.append(("tall", mode, prec, args.tall_width, args.tall_rows, m))
                print(rows[-1][:5], m, flush=True)
                m = measure(r, tilted_view(folder, 4096, 256), mode, prec, "perspective")
                rows.append(("perspective", mode, prec, 4096, 256, m))
                print(rows[-1][:5], m, flush=True)
        machine = report.machine(info)
    body = "\n".join([
        f"Measured {machine}; lane budget {scanline_module.LANE_BUDGET} loop iterations "
        f"(`python bench/scanline_drift.py`).",
        "",
        "`span px`: the longest span (the quad's two triangles split each row at the "
        "diagonal, so a row holds one or two spans adding up to the image width). "
        "Differences are of linear RGB in [0, 1], over every covered pixel and channel; "
        "1/255 = 3.9e-3.",
        "",
        table(rows),
    ])
    print(body)
    if not args.no_write:
        report.write_section(Path(args.out), "scanline_drift", body, title="# The scanline path\n")


if __name__ == "__main__":
    main()
