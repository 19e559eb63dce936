"""``polyshade check-model MODEL``: a lighting model's GLSL against its own numpy twin.

Renders the repository's example scenes and the catalogue of extreme cases
of ``polyshade stability`` in every shading mode and precision with the
model's GLSL, renders the same with the float64 reference using the model's
twin, and prints a table: max and RMS error per case, mode and precision
over the pixels both draw with the same triangle, NaN/Inf pixels in the GPU
image, NaN/Inf and negative values the twin itself returned (before the
clamp), and pixels whose visible triangle differs. Exit status 1 if any case
passes the tolerance or shows NaN/Inf or a coverage difference.

With ``--workers N`` / ``--scheduler`` (or POLYSHADE_SCHEDULER), and by default
(``--workers auto``) where there are several cases and cores, the cases run
on Dask, a task per case (scene or extreme case: all its modes and precisions);
each worker loads the model from its files (the same paths) or, for a built-in
or ``module:name`` model, by that name, and the rows come back to the caller,
which prints the table and writes the document as in one process.
"""

from __future__ import annotations

import dataclasses
import json
import sys
from pathlib import Path

import numpy as np

from polyshade.cli.output import add_dask_options, check_output, check_threads, cluster, on_dask
from polyshade.files import publish
from polyshade.cli.progress import Progress
from polyshade.errors import InputError
from polyshade.scene.demo import SCENES_DIR
from polyshade.shading.modes import MODE_NAMES, PRECISIONS

QUICK_CASES = ("zero_area", "huge_3e38", "grazing_n0_r0", "light_on_surface", "high_shininess")
QUICK_SCENES = ("demo", "eight-points")


def add_parser(sub):
    p = sub.add_parser("check-model", help="a lighting model's GLSL against its numpy twin, every mode and precision")
    p.add_argument("model", help="a registered model's name, a .glsl file (its twin the .py beside it) or module:name")
    p.add_argument("--twin", help="the numpy twin of a .glsl model, where it is not the .py beside it")
    p.add_argument("--tolerance", type=float,
                   help="largest linear error allowed in every case (default: each precision's bound, "
                        "fp64 1e-6, fp32 1e-4, fp16 0.08, or the extreme case's own)")
    p.add_argument("--precision", action="append", choices=PRECISIONS, help="only this precision (repeatable)")
    p.add_argument("--mode", action="append", choices=MODE_NAMES, help="only this shading mode (repeatable)")
    p.add_argument("--quick", action="store_true", help="two scenes and five extreme cases at 24x24")
    p.add_argument("--size", type=int, help="image size of every case (default 48; quick 24)")
    p.add_argument("--json", action="store_true", help="print the rows as JSON")
    p.add_argument("-o", "--output", help="also write the table as Markdown to this file")
    p.add_argument("-f", "--force", action="store_true", help="overwrite the output file")
    p.add_argument("--quiet", action="store_true", help="no progress on stderr")
    p.add_argument("--device", help="substring of the Vulkan device name (default: lavapipe)")
    p.add_argument("--case", action="append", help="only cases whose name contains this (repeatable; "
                                                   "the example scenes are named scene:NAME)")
    add_dask_options(p, "run the cases")


class _Watch:
    """A twin seen through: counts the NaN/Inf and negative values it returns, before any clamp."""

    def __init__(self, twin):
        self.twin, self.nonfinite, self.negative = twin, 0, 0

    def _seen(self, out):
        out = np.asarray(out, np.float64)
        self.nonfinite += int((~np.isfinite(out)).any(axis=-1).sum())
        self.negative += int((out < 0).any(axis=-1).sum())
        return out

    def ambient(self, Ia, m):
        return self._seen(self.twin.ambient(Ia, m))

    def light(self, N, L, V, I, m):
        return self._seen(self.twin.light(N, L, V, I, m))


def _scene_cases(names, size):
    """The example scenes as (name, Prepared) at ``size`` pixels on the longer side."""
    from polyshade.scene.format import Scene
    from polyshade.scene.prepare import prepare

    out = []
    for path in sorted(SCENES_DIR.glob("*.toml")):
        if names and path.stem not in names:
            continue
        scene = Scene.load(path)
        w, h = scene.image.width, scene.image.height
        s = size / max(w, h)
        out.append((path.stem, prepare(scene.replace(width=max(1, round(w * s)), height=max(1, round(h * s))))))
    return out


def _model_spec(model, arg: str, twin: str | None):
    """How a worker finds ``model``: a built-in name, ``module:name``, or its two files' paths."""
    from polyshade.shading import models

    if models.registered().get(model.name) is model and Path(model.glsl).parent == models.GLSL_DIR / "lighting":
        return ("name", model.name)
    if ":" in arg and "/" not in arg and not arg.endswith(".glsl"):
        return ("name", arg)
    twin_file = getattr(model.twin, "__file__", None)
    if twin_file is None:
        raise InputError(f"lighting model {model.name!r}: its twin has no file, so Dask workers cannot load it; "
                         f"run without --workers/--scheduler")
    return ("files", str(model.glsl), str(Path(twin_file).resolve()), model.name)


def _load_model(spec):
    """On a worker: the model ``spec`` (from _model_spec) names."""
    from polyshade.shading.models import from_files, resolve

    if spec[0] == "name":
        return resolve(spec[1])
    _, glsl, twin, name = spec
    return from_files(glsl, twin, name=name)


def _case(name: str, size: int):
    """The case called ``name``: an example scene (scene:NAME) or an extreme case of the catalogue."""
    from polyshade.science import extremes as X

    if name.startswith("scene:"):
        stem = name[len("scene:"):]
        (_, prep), = _scene_cases((stem,), size)
        return X.Case(name, "scene", (lambda n, p=prep: p), f"scenes/{stem}.toml")
    return next(c for c in X.CASES if c.name == name)


def _rows(r, c, modes, precisions, size, refs, model, tolerance, each=None) -> list:
    """The rows of case ``c``: each of its modes and precisions among ``modes`` and ``precisions``."""
    from polyshade.science import extremes as X

    rows = []
    for mode in (m for m in c.modes if m in modes):
        watch = _Watch(model.twin)  # counts over the mode's precisions so far, as each row says
        watched = dataclasses.replace(model, twin=watch)
        for precision in (p for p in c.precisions if p in precisions):
            res = X.measure(r, c, mode, precision, size, refs, lighting=model, reference_lighting=watched)
            bound = tolerance if tolerance is not None else res.bound
            row = {"case": c.name, "mode": mode, "precision": precision, "max_error": res.max_error,
                   "rms_error": res.rms_error, "gpu_nonfinite": res.nonfinite, "twin_nonfinite": watch.nonfinite,
                   "twin_negative": watch.negative, "coverage_mismatches": res.coverage_mismatches,
                   "tolerance": bound, "error": res.error}
            row["ok"] = (not res.error and res.nonfinite == 0 and watch.nonfinite == 0
                         and res.coverage_mismatches == 0 and res.max_error <= bound)
            rows.append(row)
            if each is not None:  # progress row by row in one process
                each(row)
    return rows


def _measure_case(name, modes, precisions, size, spec, tolerance, options) -> list:
    """On a Dask worker: the rows of case ``name`` with the worker's Renderer and the model ``spec``."""
    from polyshade.batch.worker import renderer

    return _rows(renderer(options), _case(name, size), modes, precisions, size, {}, _load_model(spec), tolerance)


def _on_dask(args, names, modes, precisions, size, spec, emit) -> None:
    """The cases on Dask, a task a case; ``emit`` gets each case's rows in the catalogue's order."""
    from distributed import as_completed

    options = {"device": args.device} if args.device else {}
    done, nxt = {}, 0
    with cluster(args) as client:
        futures = {client.submit(_measure_case, n, modes, precisions, size, spec, args.tolerance, options,
                                 pure=False): i for i, n in enumerate(names)}
        for future in as_completed(futures):
            done[futures[future]] = future.result()
            while nxt in done:  # streamed in order: a case's rows as soon as those before it are in
                emit(done.pop(nxt))
                nxt += 1


def run(args) -> int:
    from polyshade.render.renderer import Renderer
    from polyshade.science import extremes as X
    from polyshade.science.report import machine as describe
    from polyshade.shading.models import resolve

    model = resolve(args.model, base=Path.cwd(), twin=args.twin)
    out = check_output(args.output, "-o", args.force) if args.output else None
    size = args.size or (24 if args.quick else 48)
    if size < 1 or size > 1024:
        raise InputError(f"--size {size}: between 1 and 1024")
    modes = tuple(args.mode or MODE_NAMES)
    precisions = tuple(args.precision or PRECISIONS)
    check_threads(args)  # before the work starts
    cases = [X.Case(f"scene:{name}", "scene", (lambda n, p=prep: p), f"scenes/{name}.toml")
             for name, prep in _scene_cases(QUICK_SCENES if args.quick else (), size)]
    cases += [c for c in X.CASES if not args.quick or c.name in QUICK_CASES]
    cases = [c for c in cases if not args.case or any(s in c.name for s in args.case)]
    if not cases:
        raise InputError(f"--case {' '.join(args.case)}: no case's name contains it")
    dask = on_dask(args, tasks=len(cases))  # a task a case
    spec = None
    if dask:
        try:
            spec = _model_spec(model, args.model, args.twin)
        except InputError:
            from polyshade.batch.cluster import AUTO, requested_workers

            if requested_workers(args.workers, args.scheduler) != AUTO:  # asked for: refused in one line
                raise
            dask = False  # --workers auto: a model the workers cannot load runs here
    rows, refs = [], {}
    total = sum(len([m for m in c.modes if m in modes]) * len([p for p in c.precisions if p in precisions])
                for c in cases)
    with Renderer(device=args.device) as r, Progress(total, "check-model", args.quiet or args.json) as progress:
        machine = describe(r.device_info)

        def emit(new):
            for row in new:
                rows.append(row)
                progress.update()
                if not args.json:
                    print(_line(row), flush=True) if len(rows) > 1 else print("\n".join(_header() + [_line(row)]),
                                                                              flush=True)

        if dask:
            _on_dask(args, [c.name for c in cases], modes, precisions, size, spec, emit)
        else:
            for c in cases:
                _rows(r, c, modes, precisions, size, refs, model, args.tolerance, each=lambda row: emit([row]))
    bad = [row for row in rows if not row["ok"]]
    if args.json:
        json.dump(rows, sys.stdout, indent=1)
        print()
    else:
        print(f"{model.name} ({model.glsl}): {len(rows)} runs, {len(bad)} over the tolerance or not finite",
              file=sys.stderr)
    if out is not None:
        publish(out, f"# check-model {model.name}\n\nGenerated by `polyshade check-model` at {size}x{size} on "
                       f"{machine}. Tolerance: {_tolerance_words(args.tolerance)}. {len(rows)} runs, {len(bad)} over "
                       f"the tolerance or not finite.\n\n" + "\n".join(_header() + [_line(x) for x in rows]) + "\n",
                force=args.force, flag="-o")
    return 1 if bad else 0


def _tolerance_words(tolerance) -> str:
    if tolerance is not None:
        return f"{tolerance:g} in every case"
    return "each precision's bound (fp64 1e-6, fp32 1e-4, fp16 0.08) or the extreme case's own"


def _header():
    return ["| case | mode | precision | max error | RMS error | NaN/Inf (GPU) | NaN/Inf (twin) | "
            "< 0 (twin) | coverage | tolerance | ok |",
            "|---|---|---|---|---|---|---|---|---|---|---|"]


def _line(row) -> str:
    if row["error"]:
        return f"| {row['case']} | {row['mode']} | {row['precision']} | error: {row['error']} | | | | | | | **NO** |"
    return (f"| {row['case']} | {row['mode']} | {row['precision']} | {row['max_error']:.3g} | {row['rms_error']:.3g} "
            f"| {row['gpu_nonfinite']} | {row['twin_nonfinite']} | {row['twin_negative']} "
            f"| {row['coverage_mismatches']} | {row['tolerance']:.3g} | {'yes' if row['ok'] else '**NO**'} |")
