"""Shade-pass GPU milliseconds at 1024², this checkout against another, side by side in one run.

    python bench/shade_passes.py [--also DIR] [--variant NAME=VALUE ...] [--rounds 3] [--frames 5]
                                 [--size 1024] [--scenes NAME ...] [--modes MODE ...] [--payload] [--no-write]

Scenes: an icosphere of 81,920 triangles, 2,000 separate triangles of about
500 px (the soup of `polyshade bench`), and two triangles covering the screen
under four point lights; every mode. Each checkout renders in a process of
its own (its host/ as the package polyshade), the checkouts alternating
round by round, since this machine's speed swings by up to 2x for minutes
at a time: compare within one run only. ``--variant NAME=VALUE`` adds a
column: this checkout compiled with that shader define (e.g.
POLYSHADE_EARLY_OUT=1, POLYSHADE_NO_TEXEL_READS=1). ``--payload``: the
columns are this checkout with the per-triangle shade payload forced off and
forced on (POLYSHADE_PAYLOAD=0 / 1), the payload pass's own time beside the
shade pass, and the ratio off / on of shade against payload + shade. The
figure is the median over rounds of each round's median shade-pass time
(timestamp queries). Writes the "shade passes" section of docs/benchmarks.md
unless --no-write.
"""

from __future__ import annotations

import argparse
import dataclasses
import resource
import json
import statistics
import sys
import tempfile
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT / "bench"))

SCENES = ("ico6", "soup2k", "fullscreen4")

NOTES = """\
What the shade passes do per pixel, and why, on lavapipe (Mesa 22.3, 8 lanes of 32 bits): a
SIMD group runs both sides of every branch under a lane mask; an `if` never jumps. Only a loop
ends early, when no lane is left in it, and it looks at that after its body: a loop whose exit
test comes first (`for`, `while`) runs its body one more time with every lane masked. Three
changes follow from that, all keeping every bit (the images of every extremes case in every
mode and precision on the compute, graphics and scanline paths, and of the bench scenes,
compared byte for byte against the code before;
the shade, lighting, precision, fp16, payload, chunk and reference tests pass):

- The run of pixels a lane shades (`glsl/shade/run.glsl`). A triangle's load sat under
  `if (key != loaded)`, which lavapipe executed (masked) at every pixel: the weight rows, the
  payload rows and the material, every pixel. Now the load sits in an outer loop and the pixels
  that show that triangle (or the background) in an inner one, both `do`-`while` (end tested
  last): a group whose lanes each see one triangle for the whole run loads once a run, and no
  body runs once more masked. That is for runs of 8 pixels or more (triangles of 1024 px and
  up): in shorter runs (`soup2k`, 4 pixels a lane) a group's lanes change triangle at different
  pixels and the inner loop then runs more iterations than the run has pixels, so there one
  loop tests its end last; one pixel a lane (`ico6`) is straight-line code.
- The lights' rows (`glsl/shade/lights.glsl` `load_lights`): read once a lane into registers
  (with the light counts fixed by specialization), not once a pixel and light; the material and
  its ambient term once a triangle's load (`glsl/shade/phong.comp`).
- A point light's distance and direction (`safe_length_normalize`, `glsl/include/vectors.glsl`):
  safe_length and safe_normalize of the same vector shared dot(v, v) and nothing else, and each
  paid its scaled path (max |v_i|, v / m, |v / m|: the overflow guard), which lavapipe runs at
  every pixel whether a lane takes it or not. Now one function does both, the scaled path once.

The Phong pass under four point lights on `fullscreen4` (1024², two triangles, every pixel),
the goal's ratio (compute shade pass / lavapipe's whole graphics draw of the same scene, both
measured in one `polyshade bench --scenes fullscreen4 --sizes 1024 --modes phong --no-write
--no-roofline`, run for each checkout in turn, three times each, 2026-12-15, same machine):
before 73.24 / 66.50 = 1.10, 55.65 / 42.64 = 1.31, 43.76 / 36.82 = 1.19; after 47.46 / 60.91 =
0.78, 33.77 / 43.30 = 0.78, 46.92 / 66.72 = 0.70. The target (0.5) is still missed, by 1.4 to
1.6x; the roofline floor of the pass is about 12.6 ms.

What did not pay, or was not done: 16 pixels a lane instead of 8 on the full-screen scenes
(`shade_run=16`, alternating frame by frame in one process: 45.1 against 49.5 ms on
`fullscreen4`, 28.8 against 29.5 on `fullscreen`; within this machine's noise, the rule
`shade_run_for` is unchanged). Float64 on the float32 path: the SPIR-V of the fp32 Phong pass
converts two frame constants (the ambient light, a run at a time now, and the background colour)
from the float64 frame block and does no float64 arithmetic per pixel (the general, unspecialized
variant also compares the frame's orthographic flag in float64). Why the fragment shader is
cheaper per pixel for the same `shade_point`: llvmpipe's rasterizer hands it the interpolated
position and normal from plane equations set up once a triangle, and the covered lanes; the
compute pass fetches a 64-bit visibility key, evaluates three plane equations and divides by
their sum (three divisions) per pixel before the lighting starts. What remains is arithmetic
that changes bits if made cheaper: per light the attenuation divide (three divisions), the
overflow guard's scaled path, `pow` as exp2(log2); per pixel the normal's and the weights'
divisions. A faster `pow` or an rsqrt normalization could only be an option with its error
measured against the float64 reference; none is added.

The texel reads: what a lane gathers per triangle and per vertex (faces, flags, weight rows,
positions, normals, vertex and facet colours) and the visibility key are read through uniform
texel buffers (`texelFetch`) where the device allows it (not fp64: there is no 64-bit texel
format). lavapipe turns a texel fetch whose index differs between lanes into one vector gather,
and a storage-buffer read into a loop of scalar loads over the lanes. The images are the same
bit for bit (`tests/test_shade_reads.py`).

The SIMD-group early-outs of the Phong pass (a light whose N.L <= 0 at every active lane of
the group is skipped; `pow` is skipped where every lane's specular gate is closed) are exact
and tested, but lavapipe compiles a branch as both of its sides under a lane mask, so there a
vote can only add work (`POLYSHADE_EARLY_OUT=1` forces them on; 11% slower on the `fullscreen4`
Phong frame when measured). They are compiled in on devices other than CPUs.

Per-triangle data set up once a frame: the payload pass (below, "Per-triangle payload") stores
what the Gouraud and Phong shade passes gathered from a triangle's corners, where triangles are
large enough to pay for it. Plane equations of the interpolants (colour as an affine function of
x, y) change the arithmetic, so they are an option with its error measured (`interpolants =
"planes"`, below: "Plane equations of the interpolants").
"""
MODES = ("flat", "gouraud", "phong")


def payload_default(prep) -> bool:
    """Whether the plan's rule (polyshade.render.plan.payload_for) turns the payload on for ``prep``."""
    from polyshade.render.plan import make_plan

    return make_plan(prep).payload


def worker(size: int, frames: int, data: str, defines: dict, scenes, modes=MODES) -> None:
    """Run inside a checkout's process: print {scene/mode: [shade ms of each frame]} as JSON."""
    from polyshade import Renderer
    from polyshade.cli.bench import bench_scene
    from polyshade.scene.prepare import prepare

    out = {}
    # lower-case names are render settings (interpolants=planes, interpolation=screen), the rest shader defines
    settings = {k: v for k, v in defines.items() if k.islower()}
    defines = {k: v for k, v in defines.items() if not k.islower()}
    with Renderer(shader_defines=defines) as r:
        for name in scenes:
            base = prepare(bench_scene(name, Path(data), quick=False))
            for mode in modes:
                prep = dataclasses.replace(base, mode=mode, width=size, height=size, **settings)
                for _ in range(2):
                    r.render(prep)
                t0 = resource.getrusage(resource.RUSAGE_SELF)
                timings = [r.render(prep).timings for _ in range(frames)]
                # the frames' CPU time only: not the plan made below for the default column (on
                # 1.3M triangles it took about 1 s, which used to be counted over the frames)
                t1 = resource.getrusage(resource.RUSAGE_SELF)
                out[f"{name}/{mode}"] = [t.get("shade", 0.0) for t in timings]
                out[f"{name}/{mode}/payload"] = [t.get("payload", 0.0) for t in timings]
                out[f"{name}/{mode}/frame"] = [sum(t.values()) for t in timings]  # every pass's GPU ms
                out[f"{name}/{mode}/default"] = [float(r.upload(prep).plan.payload if not defines else
                                                       payload_default(prep))]
                # CPU time of the whole frame (every pass, every lavapipe thread): unlike the
                # timestamps, it does not count the time other processes held the cores
                out[f"{name}/{mode}/cpu"] = [1e3 * ((t1.ru_utime - t0.ru_utime) + (t1.ru_stime - t0.ru_stime))
                                             / frames]
        out["_machine"] = __import__("polyshade.science.report", fromlist=["machine"]).machine(r.ctx.info)
    print(json.dumps(out))






def run_in_checkout(report, root, args, tmp: str, defines: dict) -> dict:
    """This script's worker (``defines`` compiled in) in checkout ``root`` (None: this one)."""
    return report.run_in_checkout(__file__, ["--size", args.size, "--frames", args.frames, "--data",
                                             ROOT / "bench" / "data", "--defines", json.dumps(defines),
                                             "--modes", *args.modes, "--scenes", *args.scenes], root, tmp)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--also", help="another checkout (e.g. the code before a change) to time beside this one")
    ap.add_argument("--also-label", default=None, help="its name in the table (default: its commit or folder)")
    ap.add_argument("--rounds", type=int, default=3)
    ap.add_argument("--frames", type=int, default=5)
    ap.add_argument("--size", type=int, default=1024)
    ap.add_argument("--no-write", action="store_true")
    ap.add_argument("--json", help="also write the figures (every round's medians, the table, the machine) "
                                   "to this file, e.g. bench/data/planes.json")
    ap.add_argument("--worker", action="store_true", help=argparse.SUPPRESS)
    ap.add_argument("--data", default=None, help=argparse.SUPPRESS)
    ap.add_argument("--defines", default="{}", help=argparse.SUPPRESS)
    ap.add_argument("--variant", action="append", default=[],
                    help="NAME=VALUE: a column of this checkout with that define (upper case) or render setting "
                         "(lower case: interpolants=planes)")
    ap.add_argument("--define", action="append", default=[],
                    help="NAME=VALUE: a shader define (or lower-case render setting) of every column, e.g. "
                         "POLYSHADE_PAYLOAD=1 to time the payload pass of two checkouts")
    ap.add_argument("--scenes", nargs="+", default=list(SCENES), help=f"bench scenes (default: {' '.join(SCENES)})")
    ap.add_argument("--modes", nargs="+", default=list(MODES), choices=MODES, help="shading modes (default: all)")
    ap.add_argument("--payload", action="store_true",
                    help="columns: the per-triangle shade payload forced off, then on (with the payload pass's ms)")
    args = ap.parse_args(argv)
    if args.worker:
        worker(args.size, args.frames, args.data, json.loads(args.defines), args.scenes, args.modes)
        return 0
    if args.payload:
        return payload_main(args)

    import report  # bench/report.py: the machine line and the Markdown section

    checkouts = {}
    common = dict(v.partition("=")[::2] for v in args.define)
    if args.also:
        checkouts[args.also_label or report.checkout_label(Path(args.also))] = (Path(args.also).resolve(), dict(common))
    checkouts[f"{report.checkout_label(ROOT)} (this)"] = (None, dict(common))
    for v in args.variant:
        k, _, value = v.partition("=")
        checkouts[f"{report.checkout_label(ROOT)} {k}={value}"] = (None, {**common, k: value})
    per = {k: {} for k in checkouts}
    machine = ""
    with tempfile.TemporaryDirectory() as tmp:
        for rnd in range(args.rounds):
            for name, (root, defines) in checkouts.items():
                res = run_in_checkout(report, root, args, tmp, defines)
                machine = res.pop("_machine")
                for key, times in res.items():
                    per[name].setdefault(key, []).append(statistics.median(times))
                print(f"round {rnd + 1}: {name} done", file=sys.stderr, flush=True)
    names = list(checkouts)
    header = ["scene", "mode"] + [f"{n}: shade ms" for n in names]
    if len(names) >= 2:
        header.append("first / second (median of rounds)")
    # the payload pass's ms, where a column has one
    with_payload = any(t for n in names for k, v in per[n].items() if k.endswith("/payload") for t in v)
    if with_payload:
        header += [f"{n}: payload ms" for n in names]
    header += [f"{n}: frame CPU ms" for n in names]
    if len(names) >= 2:
        header.append("first / second")
    rows = []
    for scene in args.scenes:
        for mode in args.modes:
            key = f"{scene}/{mode}"
            ms = [statistics.median(per[n][key]) for n in names]
            cpu = [statistics.median(per[n][key + "/cpu"]) for n in names]
            row = [scene, mode] + [f"{m:.2f}" for m in ms]
            if len(names) >= 2:
                # each round's ratio first: the rounds share the machine's state of the moment
                row.append(f"{statistics.median(a / b for a, b in zip(per[names[0]][key], per[names[1]][key])):.2f}")
            if with_payload:
                row += [f"{statistics.median(per[n][key + '/payload']):.2f}" for n in names]
            row += [f"{c:.1f}" for c in cpu]
            if len(names) >= 2:
                # each round's ratio first, as for the shade pass
                row.append(f"{statistics.median(a / b for a, b in zip(per[names[0]][key + '/cpu'], per[names[1]][key + '/cpu'])):.2f}")
            rows.append(row)
    table = report.markdown_table(header, rows)
    print(f"Machine: {machine}\n\n{table}")
    if args.json:
        from polyshade.files import publish

        figures = {"machine": machine, "argv": sys.argv[1:], "columns": {n: checkouts[n][1] for n in names},
                   "rounds": per, "header": header, "rows": rows}
        publish(Path(args.json), json.dumps(figures, indent=1) + "\n", force=True, flag="--json")
    if not args.no_write:
        body = (f"## Shade passes\n\n"
                f"`python bench/shade_passes.py --also OTHER_CHECKOUT` at {args.size}x{args.size}. "
                f"Machine: {machine}. GPU milliseconds of the shade pass alone (timestamp queries): "
                f"median over {args.rounds} rounds of each round's median of {args.frames} frames after 2 "
                f"warm-up frames, the checkouts alternating round by round in one run; the ratio is the median of "
                f"the rounds' ratios. Frame CPU ms: the process's CPU time per frame (every pass, every "
                f"lavapipe thread), which unlike the timestamps does not count the time other processes held "
                f"the cores; only the shade pass differs between the columns, so the difference is the shade "
                f"pass's. Ratios: first column over second. `ico6` is an icosphere "
                f"of 81,920 triangles, `soup2k` 2,000 separate triangles of about 500 px, `fullscreen4` two "
                f"triangles covering the screen (orthographic) under four point lights, `fullscreen` the same "
                f"two under a directional and a point light.\n\n{table}\n\n{NOTES}\n")
        out = ROOT / "docs" / "benchmarks.md"
        report.write_section(out, "shade-passes", body)
        print(f"wrote {out}")
    return 0


PAYLOAD_NOTES = """\
What the payload is: `glsl/passes/payload.comp`, after the facet, clip and raster passes,
an indirect dispatch over the facet pass's draw list and then the clip list (one lane per
listed triangle, not per face: on a fine mesh most faces are culled), stores for every
triangle the facet pass drew (tri_flags bit 0: every draw-list entry and the clip-list
entries the clip pass kept) what the shade pass would otherwise gather from its corners
through `faces`: for Gouraud C0, C1 - C0 and
C2 - C0 (`tri_colors`, three rows a triangle); for Phong p0, the halved differences h1, h2, n0,
the normal differences m1, m2, the stored face normal of the short-normal fallback, the object
and the back flag (`tri_points` and `tri_normals`, three rows each). A shade lane's triangle
load is then the three weight rows the facet pass wrote and these rows, all fetched by the
triangle's index: no faces -> vertex indirection, and the face normal (float64 for fp16) is no
longer evaluated for every pixel. The shade pass without the payload and the payload pass compute
the values with the same functions (`glsl/shade/gather.glsl`), and the rows hold them in the
type they are computed in, so the images are the same bytes (`tests/test_shade_payload.py`:
every precision, both interpolations with near-clipped fans, chunks and bands, both
rasterizers, spot and teapot). Flat shading has no payload: its shade pass already reads one
colour a triangle, written by the facet pass; unlit Phong reads only the object index.

The rule (`polyshade.render.plan.payload_for`): on for Gouraud and lit Phong where the image has
at least 32 pixels a triangle (`PAYLOAD_MIN_PIXELS`, the bound from which a shade lane also takes
runs of pixels), off below it and on the scanline path; `shader_defines={"POLYSHADE_PAYLOAD": 1}`
(or 0) forces it. Read the frame CPU ratios. Over the runs of this table made on 2026-12-15
(load average 1-4; four runs, three with `soup2k` and `fullscreen4`, two with `ico8`), off / on:
two full-screen triangles 1.10-1.18 (Gouraud) and 1.05-1.21 (Phong), under four point lights
1.14-1.23 and 1.05-1.12; `soup2k` 0.99-1.09 and 1.07-1.12; `ico4` 0.98-1.07 and 1.06-1.09: on by
the rule. Below 32 pixels a triangle the shade pass gains nothing that stands out of the noise,
while the payload pass costs 1-3 ms on `ico6` and the rock (11-28 ns a triangle): `ico6`
0.96-1.03 (Gouraud) and 0.99-1.04 (Phong), the rock 0.95-1.02 and 0.95-1.01. On `ico8`'s 1.3M
triangles the payload pass takes 14-30 ms, more than the shade pass saves (payload + shade
against shade alone, GPU ms: 0.75-0.92 over the two runs; the frame CPU ratios there are as
noisy as the flat row's 0.92-1.13): off by the rule.

Over the draw list instead of every face (2026-12-15, same machine, load average 2-4): the
payload pass used to run one lane per face and return unless tri_flags bit 0 was set, and
lavapipe ran the gathers of a SIMD group whatever its lanes' masks, so on `ico8` (1.3M faces,
70% culled) it paid for every face. Now an indirect dispatch (`glsl/passes/setup.comp`) runs it
over the draw list and the clip list, exactly the triangles bit 0 names (tested:
`tests/test_shade_payload.py` fills the rows with a NaN pattern and finds written the rows of
exactly those triangles, near-clipped ones included; the images are the same bytes as without
the payload, as before). `python bench/shade_passes.py --also MAIN --define POLYSHADE_PAYLOAD=1
--scenes ico8 ico6 --modes gouraud phong --rounds 5 --frames 4` (figures in
`bench/data/payload_draw_list.json`), before / after, the median of the rounds' ratios: the
payload pass 1.75x faster on `ico8` Gouraud (21.1 -> 10.2 ms), 1.34x on `ico8` Phong (33.0 ->
23.2 ms), 1.54x and 1.70x on `ico6` (1.5 -> 0.6 ms, 2.0 -> 1.1 ms); frame CPU 1.03 and 1.02 on
`ico8`, where the pass is a tenth of the frame. An earlier run of 3 rounds: `ico8` 9.5 -> 8.4 ms
(Gouraud) and 15.8 -> 8.5 ms (Phong). The crossover, measured again after the change (`--payload
--scenes ico6 ico8 rock --modes gouraud phong --rounds 4 --frames 4`), frame CPU off / on:
`ico8` 1.01 (Gouraud) and 0.95 (Phong), frame GPU 1.09 and 0.96; `ico6` 0.87 and 0.96; the rock
1.07 and 1.14, frame GPU 1.04 and 0.96. The payload still does not pay below 32 pixels a
triangle beyond the noise, so `PAYLOAD_MIN_PIXELS` stays 32. Frame CPU in this script's
columns with a shader define used to include the plan made for the "default" column (about 1 s
of host work on `ico8`, divided over the frames, in both columns: the table above has it, and
its `ico8` CPU ratios lean towards 1); the worker now stops the clock before it.

Memory: the payload exists only where the plan turns it on: 48 bytes a triangle for Gouraud
(fp64: 96), 96 for Phong (fp64: 192), in buffers of 48 (96) bytes a triangle each, the size of
the weight rows, so it never changes how a mesh is split into chunks. On the 10-million-triangle
mesh (`mesh10m` at 1024², `python bench/payload_memory.py --render`) the rule leaves it off;
forced on, it adds 458 MiB of device buffers to Gouraud's 1,209 MiB and 916 MiB to Phong's
1,133 MiB (4 chunks either way), its pass takes 166 ms (16.6 ns a triangle) of a 948 ms Phong
frame, and the process's peak resident memory was 3,612 MiB with and without it (the peak is
the mesh's preparation), under the estimate of 4,697 MiB. The estimate (`polyshade.scene.limits`)
adds 192 bytes for each of at most pixels / 32 triangles: the most the default can make.
"""
PAYLOAD_COLUMNS = {"payload off": {"POLYSHADE_PAYLOAD": 0}, "payload on": {"POLYSHADE_PAYLOAD": 1}}


def payload_main(args) -> int:
    """This checkout with the payload forced off and on, alternating round by round: a table with ratios."""
    import report

    per = {k: {} for k in PAYLOAD_COLUMNS}
    machine = ""
    (ROOT / "bench" / "data").mkdir(parents=True, exist_ok=True)
    with tempfile.TemporaryDirectory() as tmp:
        for rnd in range(args.rounds):
            for name, defines in PAYLOAD_COLUMNS.items():
                res = run_in_checkout(report, None, args, tmp, defines)
                machine = res.pop("_machine")
                for key, times in res.items():
                    per[name].setdefault(key, []).append(statistics.median(times))
                print(f"round {rnd + 1}: {name} done", file=sys.stderr, flush=True)
    off, on = per["payload off"], per["payload on"]
    header = ["scene", "mode", "off: shade ms", "on: payload ms", "on: shade ms", "shade off / on",
              "off / on (shade against payload + shade)", "frame GPU ms off / on", "off: frame CPU ms",
              "on: frame CPU ms", "CPU off / on", "default"]
    rows = []
    for scene in args.scenes:
        for mode in args.modes:
            key = f"{scene}/{mode}"
            med = statistics.median
            # each round's ratio first: the rounds share the machine's state of the moment
            shade_ratio = med(a / b for a, b in zip(off[key], on[key]))
            whole = med(a / (b + c) for a, b, c in zip(off[key], on[key], on[key + "/payload"]))
            frame = med(a / b for a, b in zip(off[key + "/frame"], on[key + "/frame"]))
            default = "on" if on[key + "/default"][0] else "off"
            rows.append([scene, mode, f"{med(off[key]):.2f}", f"{med(on[key + '/payload']):.2f}", f"{med(on[key]):.2f}",
                         f"{shade_ratio:.2f}", f"{whole:.2f}",
                         f"{med(off[key + '/frame']):.1f} / {med(on[key + '/frame']):.1f} = {frame:.2f}",
                         f"{med(off[key + '/cpu']):.1f}", f"{med(on[key + '/cpu']):.1f}",
                         f"{med(off[key + '/cpu']) / med(on[key + '/cpu']):.2f}", default])
    table = report.markdown_table(header, rows)
    print(f"Machine: {machine}\n\n{table}")
    if not args.no_write:
        body = (f"### Per-triangle payload\n\n"
                f"`python bench/shade_passes.py --payload --scenes {' '.join(args.scenes)}` at "
                f"{args.size}x{args.size}. Machine: {machine}. This checkout with the payload forced off "
                f"(POLYSHADE_PAYLOAD=0) and forced on (=1), alternating round by round in one run: median over "
                f"{args.rounds} rounds of each round's median of {args.frames} frames after 2 warm-up frames; "
                f"every ratio is the median of the rounds' ratios, off over on (above 1: the payload is faster). "
                f"Shade and payload ms: GPU milliseconds of those passes (timestamp queries); frame GPU ms: "
                f"every pass; frame CPU ms: the process's CPU time a frame (every pass, every lavapipe "
                f"thread), which does not count the time other processes held the cores. The flat rows run "
                f"the same code in both columns: their spread is the noise. Default: what the rule "
                f"(`polyshade.render.plan.payload_for`) picks for the scene.\n\n{table}\n\n{PAYLOAD_NOTES}\n")
        out = ROOT / "docs" / "benchmarks.md"
        report.write_section(out, "shade-payload", body)
        print(f"wrote {out}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
