"""``polyshade stability``: the catalogue of extreme cases against the float64 reference.

    polyshade stability [--quick] [--size N ...] [--json] [--output docs/stability.md] [--case NAME ...]

Runs every case of ``polyshade.science.extremes`` in every mode and precision it
applies to, prints one row per (case, mode, precision) -- max and 99.9th
percentile colour error against the reference, NaN/Inf pixels, coverage
mismatches, time -- and writes the table with the machine and Mesa version
to docs/stability.md under the current folder (full runs; kept unless ``--force``), or wherever ``--output`` says. ``--json``
prints the rows as JSON instead. Exit status 1 on any NaN, Inf, crash,
coverage mismatch or exceeded bound.
"""

from __future__ import annotations

import json
import sys
from pathlib import Path

from polyshade.cli.output import (add_dask_options, add_define_option, check_output, check_threads, cluster,
                                  on_dask, shader_defines)
from polyshade.files import publish
from polyshade.cli.progress import Progress

DOC = Path("docs") / "stability.md"  # under the current folder, as tradeoff writes docs/tradeoff.md
# --quick: one or two cases of each group, every mode and precision
QUICK = ("zero_area", "subpixel", "huge_3e38", "tiny_1e-20", "near_plane_crossing", "inside_mesh_two_sided",
         "coincident", "cancelling_normals", "light_on_surface", "intensity_1e6", "fp16_squared_distance",
         "shininess_NL+1_RV+1")


def add_parser(subparsers):
    p = subparsers.add_parser("stability", help="run the catalogue of extreme cases against the float64 reference")
    p.add_argument("--quick", action="store_true", help="a few cases per group at 16x16 (for CI)")
    p.add_argument("--size", type=int, action="append",
                   help="image size of each case, repeatable (default 32 and 48, quick 16)")
    p.add_argument("--json", action="store_true", help="print the rows as JSON")
    p.add_argument("--output", help="Markdown file to write (default docs/stability.md under the current folder, "
                                    "on full runs); an existing one is kept unless --force")
    p.add_argument("-f", "--force", action="store_true", help="overwrite an existing --output file")
    p.add_argument("--case", action="append", help="only cases whose name contains this (repeatable)")
    p.add_argument("--device", help="substring of the Vulkan device name (default: lavapipe)")
    p.add_argument("--quiet", action="store_true", help="no progress on stderr")
    add_dask_options(p, "run the cases")
    add_define_option(p)
    return p


def _measure_case(name: str, size: int, options: dict) -> list:
    """On a Dask worker: every mode and precision of the case ``name``, with the worker's Renderer."""
    from polyshade.batch.worker import renderer
    from polyshade.science import extremes as X

    case = next(c for c in X.CASES if c.name == name)
    r, refs = renderer(options), {}
    out = [X.measure(r, case, m, p, size, refs) for m in case.modes for p in case.precisions]
    for row in out:
        row.size = size
    return out


def _on_dask(args, cases, sizes, progress) -> list:
    """The cases' results on Dask, a task a case and size, in the catalogue's order."""
    from distributed import as_completed

    options = {k: v for k, v in (("device", args.device), ("shader_defines", shader_defines(args.define))) if v}
    by_name = {}
    with cluster(args) as client:
        futures = {client.submit(_measure_case, c.name, size, options, pure=False): (size, c.name)
                   for size in sizes for c in cases}
        for future in as_completed(futures):
            by_name[futures[future]] = future.result()
            progress.update(len(by_name[futures[future]]))
    return [r for size in sizes for c in cases for r in by_name[(size, c.name)]]


def _fmt(x: float) -> str:
    return "nan" if x != x else f"{x:.3g}"


def table(results) -> list[str]:
    lines = ["| case | mode | precision | size | max error | 99.9% error | bound | NaN/Inf | coverage | ms | ok |",
             "|---|---|---|---|---|---|---|---|---|---|---|"]
    for r in results:
        ok = "yes" if r.ok else ("**CRASH** " + r.error if r.error else "**NO**")
        lines.append(f"| {r.case} | {r.mode} | {r.precision} | {getattr(r, 'size', '-')} | {_fmt(r.max_error)} | "
                     f"{_fmt(r.p999_error)} | {r.bound:g} | {r.nonfinite} | {r.coverage_mismatches} | {r.ms:.0f} | "
                     f"{ok} |")
    return lines


def bounds(results) -> list[str]:
    """Per precision: the bound the tests hold ordinary cases to, and the worst measured at each size."""
    from polyshade.science.extremes import BOUNDS, PRECISIONS

    sizes = sorted({getattr(r, "size", 0) for r in results})
    lines = ["| precision | bound | " + " | ".join(f"measured worst at {s} px" for s in sizes) + " |",
             "|---|---|" + "---|" * len(sizes)]
    for p in PRECISIONS:
        cells = []
        for s in sizes:
            rs = [r for r in results if r.precision == p and getattr(r, "size", 0) == s and not r.error
                  and r.bound == BOUNDS[p]]
            w = max(rs, key=lambda r: r.max_error, default=None)
            cells.append(f"{_fmt(w.max_error)} ({w.case}, {w.mode})" if w else "-")
        lines.append(f"| {p} | {BOUNDS[p]:g} | " + " | ".join(cells) + " |")
    return lines


def worst(results, ordinary=False) -> list[str]:
    """Worst max error per precision and mode; ``ordinary``: only cases held to the ordinary bound."""
    from polyshade.science.extremes import BOUNDS, MODES, PRECISIONS

    lines = ["| precision | " + " | ".join(MODES) + " |", "|---|" + "---|" * len(MODES)]
    for p in PRECISIONS:
        cells = []
        for m in MODES:
            rs = [r for r in results if r.precision == p and r.mode == m and not r.error
                  and (not ordinary or r.bound == BOUNDS[p])]
            w = max(rs, key=lambda r: r.max_error, default=None)
            cells.append(f"{_fmt(w.max_error)} ({w.case})" if w else "-")
        lines.append(f"| {p} | " + " | ".join(cells) + " |")
    return lines


def run(args) -> int:
    import sys as _sys

    from polyshade.science import extremes as X
    from polyshade.render.renderer import Renderer

    check_threads(args)
    out = args.output or (None if args.quick or args.case else str(DOC))
    if out:  # the fast first answer, before the work (publish checks again as the file takes its name)
        check_output(out, "--output", args.force)
    sizes = args.size or ([16] if args.quick else [32, 48])
    cases = [c for c in X.CASES if (not args.quick or c.name in QUICK)
             and (not args.case or any(s in c.name for s in args.case))]
    results, refs = [], {}
    total = sum(len(c.modes) * len(c.precisions) for c in cases) * len(sizes)
    with Renderer(device=args.device, shader_defines=shader_defines(args.define)) as r, \
            Progress(total, "stability", args.quiet or args.json) as progress:
        info = r.ctx.info
        depth = [] if args.quick or args.case else [
            (n, f, *X.depth_separation(r, n, f)) for n, f in ((1e-3, 1e3), (1e-2, 1e4), (0.1, 100.0))]
        if on_dask(args, tasks=len(cases) * len(sizes)):  # a task a case and size
            results = _on_dask(args, cases, sizes, progress)
            if not args.json:
                print("\n".join(table(results)), flush=True)
        for size in sizes if not results else ():
            for c in cases:
                for m in c.modes:
                    for p in c.precisions:
                        results.append(X.measure(r, c, m, p, size, refs))
                        results[-1].size = size
                        progress.update()
                        if not args.json:
                            print(table(results[-1:])[-1], flush=True) if len(results) > 1 else print(
                                "\n".join(table(results)), flush=True)
    if args.json:
        json.dump([dict(r.__dict__, ok=r.ok) for r in results], _sys.stdout, indent=1)
        print()
    bad = [r for r in results if not r.ok]
    if out:  # an existing file, the default one too, is kept unless --force
        publish(out, _document(results, info, sizes, depth), force=args.force, flag="--output")
    if not args.json:
        print(f"{len(results)} runs, {len(bad)} failed" + (f"; wrote {out}" if out else ""), file=sys.stderr)
    return 1 if bad else 0


def _document(results, info, sizes, depth=()) -> str:
    from polyshade.science.report import machine as describe

    machine = describe(info)
    text = [
        "# Numerical stability at the extremes",
        "",
        "Generated by `polyshade stability` (do not edit by hand; rerun it). Every case of",
        "`polyshade/science/extremes.py` is rendered at "
        + " and ".join(f"{s}x{s}" for s in sizes) + " (the shininess cases at twice the width",
        "and half the height) in every mode and precision, and held against the float64 reference",
        "(`polyshade/science/reference.py`):",
        "",
        "- **max error / 99.9% error**: absolute linear-RGB error per pixel (max over channels), over",
        "  the pixels whose visible triangle is the reference's;",
        "- **NaN/Inf**: pixels with a non-finite colour; **coverage**: pixels whose visible triangle",
        "  differs from the reference's exact integer rasterizer. Both must be 0 everywhere;",
        "- **bound**: what `tests/test_extremes.py` enforces for the case and precision.",
        "",
        f"Machine: {machine}.",
        "",
        "## Error bounds per precision",
        "",
        "The bound each precision is held to on ordinary scenes (the demo and test scenes, the",
        "non-extreme cases below; `tests/test_extremes.py`, `tests/test_precision.py`), and the worst",
        "error measured here over the cases held to it, at each image size:",
        "",
        *bounds(results),
        "",
        "fp64: the image is stored as float32 (one float32 ulp of a value <= 1 is 6e-8). fp32: float32",
        "lighting. fp16: an 11-bit significand, and pow(x, n) multiplies the relative error of x by n;",
        "the interpolation (weights, positions, normals, colours) runs in float32 and face normals",
        "come from the float32 corners in float64, so a pixel's fp16 error is that of its lighting,",
        "wherever it sits in the image and however large its triangle (a 1000 x 1000 floor:",
        "`tests/test_fp16_origin.py`). Exceptions, each with its reason:",
        "",
        "- at N.L = 0 (the [N.L > 0] gate) and at R.V = 0 with n -> 0 the lighting model itself jumps by",
        "  ks Cs I; any rounding lands on either side, so the bound there is the jump (0.8) plus the",
        "  precision's bound. fp16 also rounds N.L, R.V = +-2^-12 to either side;",
        "- fp16 cannot represent the case: coordinates beyond 65504 saturate (directions then are",
        "  approximate, `fp16_beyond_65504`, `huge_*`), a 1e-20 object flushes to zero (`tiny_1e-20`),",
        "  and for shininess above ~1e3 (1 - 2^-11)^n underflows, so the highlight survives only",
        "  where R.V rounds to exactly 1 (`fp16_shininess_5000`): bound 1, finite and documented;",
        "- fp32 at 1e5 and 1e7 from the origin: the positions are stored relative to the eye, but",
        "  a float32 ulp of 1e7 is 1, so `offset_*` shading carries ~1e-3 relative error of P.",
        "",
        "## Worst error per mode and precision",
        "",
        "Over the cases held to the ordinary bound:",
        "",
        *worst(results, ordinary=True),
        "",
        "Over every case (the discontinuities and unrepresentable fp16 cases above included):",
        "",
        *worst(results),
        "",
        "## Depth: the smallest separation that orders two parallel surfaces",
        "",
        "Visibility compares float32 depth z/w in [0, 1] (rasterization.md 7), whatever the shading",
        "precision. `extremes.depth_separation` renders 8 pairs of quads parallel to the image",
        "plane at z in [1, 2), the farther one first in file order (a tie shows the farther), and",
        "halves their relative separation until some pixel shows the farther quad. The estimate is",
        "one float32 ulp of depth near 1 (2^-24) over the depth slope n f / ((f - n) z^2), relative",
        "to z, at z = 1; the measurement includes z up to 1.875, so it may be up to ~2x the estimate.",
        "Coincident surfaces (separation 0) always show the lower index (the `coincident` case).",
        "",
        "| near | far | near/far | smallest separation (relative) | estimate at z = 1 |",
        "|---|---|---|---|---|",
        *[f"| {n:g} | {f:g} | {n / f:g} | {s:.3g} | {a:.3g} |" for n, f, s, a in depth],
        "",
        "## All runs",
        "",
        *table(results),
        "",
    ]
    return "\n".join(text)
