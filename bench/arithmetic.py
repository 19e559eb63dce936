"""``[render] arithmetic``: exact against fast, shade-pass GPU ms at 1024², alternating in one run.

    python bench/arithmetic.py [--rounds 5] [--frames 3] [--size 1024] [--scenes NAME ...]
                               [--modes MODE ...] [--candidates] [--no-write]

Every bench scene and mode (default: `ico6`, `soup2k`, `fullscreen4`, every
mode) is rendered exact and fast by one Renderer, the two alternating round by
round, each round the median of ``--frames`` frames after two warm-up frames:
the table gives the medians over rounds and the median of the rounds' ratios
exact / fast (above 1: fast is faster). For `fullscreen4` under Phong the
graphics backend's draw (lavapipe's own fragment shader, which takes the same
variant) is timed too, for the goal's ratio shade / draw.

``--candidates``: the Phong pass on `fullscreen4` with each candidate part
of the fast path alone (the shader defines FAST_POW = 1..5, FAST_NORMALIZE,
FAST_DIVIDE, FAST_RV: glsl/include/real.glsl, lighting.glsl), and the fast
path without each of its parts in turn (a part's share is the difference),
so that only what measurably saves time is in the fast path.

Writes the "fast-arithmetic" section of docs/benchmarks.md and
bench/arithmetic.json (the figures and the machine) unless --no-write.
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import resource
import statistics
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT / "bench"))

SCENES = ("ico6", "soup2k", "fullscreen4")
MODES = ("flat", "gouraud", "phong")
# one part of the fast path at a time, each against exact (the defines of glsl/include/real.glsl)
CANDIDATES = {
    "pow: degree-3 polynomials (FAST_POW=1, in fast)": {"FAST_POW": 1},
    "pow: exp2(n log2 x) (FAST_POW=2)": {"FAST_POW": 2},
    "pow: Schlick x / (n - n x + x) (FAST_POW=3)": {"FAST_POW": 3},
    "pow: repeated squaring, integer n (FAST_POW=4)": {"FAST_POW": 4},
    "pow: degree-5 polynomials (FAST_POW=5)": {"FAST_POW": 5},
    "normalize: scaled reciprocal + inversesqrt (FAST_NORMALIZE=1, in fast)": {"FAST_NORMALIZE": 1},
    "divide: one reciprocal (FAST_DIVIDE=1, in fast)": {"FAST_DIVIDE": 1},
    "R.V = 2 (N.L)(N.V) - L.V (FAST_RV=1, in fast)": {"FAST_RV": 1},
    "all of fast (FAST_ARITHMETIC=1)": {"FAST_ARITHMETIC": 1},
    # and each part's share: fast without it
    "fast without the power": {"FAST_ARITHMETIC": 1, "FAST_POW": 0},
    "fast without the normalization": {"FAST_ARITHMETIC": 1, "FAST_NORMALIZE": 0},
    "fast without the reciprocals": {"FAST_ARITHMETIC": 1, "FAST_DIVIDE": 0},
    "fast without R.V": {"FAST_ARITHMETIC": 1, "FAST_RV": 0},
}


def _prep(name, mode, size):
    from polyshade.cli.bench import bench_scene
    from polyshade.scene.prepare import prepare

    (ROOT / "bench" / "data").mkdir(parents=True, exist_ok=True)
    base = prepare(bench_scene(name, ROOT / "bench" / "data", quick=False))
    return dataclasses.replace(base, mode=mode, width=size, height=size)


def _shade_ms(r, prep, frames, passname="shade", cpu=None):
    """The median GPU ms of pass ``passname`` over ``frames`` frames; the process's CPU ms a frame appended
    to ``cpu`` (every pass, every lavapipe thread: unlike the timestamps it does not count the time other
    processes held the cores)."""
    t0 = resource.getrusage(resource.RUSAGE_SELF)
    ms = statistics.median(r.render(prep).timings.get(passname, 0.0) for _ in range(frames))
    t1 = resource.getrusage(resource.RUSAGE_SELF)
    if cpu is not None:
        cpu.append(1e3 * (t1.ru_utime - t0.ru_utime + t1.ru_stime - t0.ru_stime) / frames)
    return ms


def modes_table(args, r, g):
    """{scene/mode: {"exact": [ms per round], "fast": [...]}} and the fullscreen4 draw rows (Renderer ``g``:
    after a graphics render a compute frame of the same Renderer reports its shade time as the payload
    pass's, so the two backends are kept apart)."""
    per = {}
    rows = [(name, mode, "fp32") for name in args.scenes for mode in args.modes]
    if "fullscreen4" in args.scenes and "phong" in args.modes:
        rows.append(("fullscreen4", "phong", "fp64"))  # fp64's exact power is a float64 series
    for name, mode, precision in rows:
        base = dataclasses.replace(_prep(name, mode, args.size), precision=precision)
        preps = {"exact": base, "fast": dataclasses.replace(base, arithmetic="fast")}
        if name == "fullscreen4" and mode == "phong" and precision == "fp32":
            preps["draw exact"] = dataclasses.replace(base, backend="graphics")
            preps["draw fast"] = dataclasses.replace(base, backend="graphics", arithmetic="fast")
        on = {k: g if k.startswith("draw") else r for k in preps}
        for k, p in preps.items():
            on[k].render(p), on[k].render(p)
        got = {k: [] for k in preps}
        got.update({f"{k} cpu": [] for k in preps})
        for _ in range(args.rounds):
            for k, p in preps.items():
                got[k].append(_shade_ms(on[k], p, args.frames, "draw" if k.startswith("draw") else "shade",
                                        got[f"{k} cpu"]))
        per[f"{name}/{mode}/{precision}"] = got
        print(f"{name} {mode} {precision} done", file=sys.stderr, flush=True)
    return per


def candidates_table(args):
    """{candidate: [ratio exact / candidate of each round]} on fullscreen4 Phong, alternating."""
    from polyshade import Renderer

    prep = _prep("fullscreen4", "phong", args.size)
    renderers = {"exact": Renderer(), **{k: Renderer(shader_defines=v) for k, v in CANDIDATES.items()}}
    try:
        for r in renderers.values():
            r.render(prep), r.render(prep)
        ms = {k: [] for k in renderers}
        ms.update({f"{k} cpu": [] for k in renderers})
        for _ in range(args.rounds):
            for k, r in renderers.items():
                ms[k].append(_shade_ms(r, prep, args.frames, cpu=ms[f"{k} cpu"]))
        return ms
    finally:
        for r in renderers.values():
            r.close()


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--rounds", type=int, default=5)
    ap.add_argument("--frames", type=int, default=3)
    ap.add_argument("--size", type=int, default=1024)
    ap.add_argument("--scenes", nargs="+", default=list(SCENES))
    ap.add_argument("--modes", nargs="+", default=list(MODES), choices=MODES)
    ap.add_argument("--candidates", action="store_true", help="also time each part of the fast path alone")
    ap.add_argument("--no-write", action="store_true")
    args = ap.parse_args(argv)

    import report  # bench/report.py
    from polyshade import Renderer

    med = statistics.median
    with Renderer() as r, Renderer() as g:
        machine = report.machine(r.ctx.info)
        per = modes_table(args, r, g)
    rows, data = [], {"machine": machine, "size": args.size, "rounds": args.rounds, "frames": args.frames, "rows": []}
    for key, got in per.items():
        scene, mode, precision = key.split("/")
        ratio = med(a / b for a, b in zip(got["exact"], got["fast"]))
        cpu_ratio = med(a / b for a, b in zip(got["exact cpu"], got["fast cpu"]))
        row = [scene, mode, precision, f"{med(got['exact']):.2f}", f"{med(got['fast']):.2f}", f"{ratio:.2f}",
               f"{med(got['exact cpu']):.1f}", f"{med(got['fast cpu']):.1f}", f"{cpu_ratio:.2f}"]
        rec = {"scene": scene, "mode": mode, "precision": precision, "exact_ms": got["exact"], "fast_ms": got["fast"], "ratio": ratio,
               "exact_cpu_ms": got["exact cpu"], "fast_cpu_ms": got["fast cpu"], "cpu_ratio": cpu_ratio}
        if "draw exact" in got:
            de, df = med(got["draw exact"]), med(got["draw fast"])
            goal_e = med(a / b for a, b in zip(got["exact"], got["draw exact"]))
            goal_f = med(a / b for a, b in zip(got["fast"], got["draw exact"]))
            row.append(f"draw {de:.2f} exact, {df:.2f} fast; shade / draw (exact): exact {goal_e:.2f}, "
                       f"fast {goal_f:.2f}")
            rec.update(draw_exact_ms=got["draw exact"], draw_fast_ms=got["draw fast"], goal_exact=goal_e,
                       goal_fast=goal_f)
        else:
            row.append("-")
        rows.append(row)
        data["rows"].append(rec)
    table = report.markdown_table(["scene", "mode", "precision", "exact: shade ms", "fast: shade ms", "exact / fast",
                                   "exact: frame CPU ms", "fast: frame CPU ms", "CPU exact / fast",
                                   "lavapipe's draw (graphics backend)"], rows)
    print(f"Machine: {machine}\n\n{table}")
    cand = ""
    if args.candidates:
        ms = candidates_table(args)
        crow = []
        for k in CANDIDATES:
            ratio = med(a / b for a, b in zip(ms["exact"], ms[k]))
            cpu = med(a / b for a, b in zip(ms["exact cpu"], ms[f"{k} cpu"]))
            crow.append([k, f"{med(ms[k]):.2f}", f"{ratio:.2f}", f"{med(ms[k + ' cpu']):.1f}", f"{cpu:.2f}"])
        data["candidates"] = ms
        cand = report.markdown_table(["candidate, alone", "shade ms", "exact / candidate", "frame CPU ms",
                                      "CPU exact / candidate"], crow)
        cand = f"Exact: {med(ms['exact']):.2f} ms, frame CPU {med(ms['exact cpu']):.1f} ms.\n\n{cand}"
        print(f"\nfullscreen4 Phong:\n\n{cand}")
    if not args.no_write:
        body = (f"## Fast arithmetic\n\n"
                f"`python bench/arithmetic.py{' --candidates' if args.candidates else ''}` at {args.size}x{args.size}. "
                f"Machine: {machine}. `[render] arithmetic = \"exact\"` against `\"fast\"` (docs/lighting-models.md, "
                f"\"Fast arithmetic\"), one Renderer, the two alternating round by round: GPU ms of the shade pass "
                f"(timestamp queries), median over {args.rounds} rounds of each round's median of {args.frames} "
                f"frames after 2 warm-up frames; the ratio is the median of the rounds' ratios, exact over fast "
                f"(above 1: fast is faster). Frame CPU ms: the process's CPU time a frame (every pass, every "
                f"lavapipe thread), which unlike the timestamps does not count the time other processes held the "
                f"cores; only the lighting differs between the columns. On `fullscreen4` (two triangles over every pixel, four point lights) "
                f"the Phong row also times lavapipe's own draw of the same scene (the graphics backend, whose "
                f"fragment shader takes the same variant) and gives the goal's ratio, compute shade pass over "
                f"the exact draw (goal: at most 0.5).\n\n{table}\n")
        if cand:
            body += (f"\nEach candidate part of the fast path alone, then the fast path without each of its "
                     f"parts, Phong on `fullscreen4` (one Renderer a candidate, alternating round by round; exact "
                     f"over the candidate, above 1: faster; a part's share is \"all of fast\" less \"fast without "
                     f"it\"). Only the parts marked \"in fast\" are in `arithmetic = \"fast\"`.\n\n{cand}\n")
        body += NOTES
        report.write_section(ROOT / "docs" / "benchmarks.md", "fast-arithmetic", body)
        from polyshade.files import publish

        publish(ROOT / "bench" / "arithmetic.json", json.dumps(data, indent=1) + "\n", force=True)
        print("wrote docs/benchmarks.md, bench/arithmetic.json")
    return 0


NOTES = """
What each part does, and why these: lavapipe's `pow` is exp2(log2 x) with its own polynomials and
a division; the fast power (degree-3 fits, float32, no division, glsl/include/lighting.glsl) errs
by less than 2.1e-4 on (0, 1) for any exponent, since its log2 has a small *relative* error however
close the base is to 1. In fp64 the exact power is a float64 series (GLSL has no double pow): the
fast path's float32 power is where it saves most (the fp64 row). The scaled normalization keeps
the exact path's guard (no overflow or underflow of |v|^2 for any finite v) with one reciprocal
where the exact path's scaled branch, which lavapipe runs at every pixel whatever the lanes take,
pays six divisions and two square roots. Of the power's candidates, Schlick's rational form is the
cheapest but errs by up to 0.2 of the specular term at n = 32 (a different highlight, not an
approximation of this one): timed only. Repeated squaring is slower (a loop over the exponent's
bits, integer n only); GLSL's exp2(n log2 x) and the degree-5 fits are within the noise of `pow`.
In fp32 each part alone, and the fast path less any one part, is within this machine's noise of
exact (a few percent either way); the parts together gained 1.03-1.15 on the Phong pass of
`fullscreen4` over five runs of this table on 2026-12-15, and fp64 2.5-2.9 (its power).
The flat and Gouraud rows change little: their lighting runs once a facet or a vertex, and only
the weights' reciprocal is per pixel; the flat shade pass runs the same code in both columns, so
its spread is the noise. These runs shared the machine's 2 cores with other work (load average 2
to 5): single ratios swing by 10-20%; the frame CPU ratios, which do not count the time others held
the cores, are the steadier figures.
"""


if __name__ == "__main__":
    sys.exit(main())
