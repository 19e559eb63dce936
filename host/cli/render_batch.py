"""``polyshade render A.toml B.toml ... --mode all -o 'out/{scene}_{mode}.png'``: batches and animations.

What the output template can name is in polyshade.batch.template; -o
ending in .gif or .mp4 makes one movie per scene and mode instead of
numbered PNGs (``--movie`` makes both). By default (``--workers auto``) a
batch of enough frames renders on an embedded Dask LocalCluster, one worker
process per core (polyshade.batch.cluster.workers_for), a short batch in
this process; ``--workers 0`` renders in this process, ``--workers N`` on N
workers, ``--scheduler ADDRESS`` (or POLYSHADE_SCHEDULER) on a running
cluster. ``--write-on-workers`` has the workers write the frames
themselves. Every frame written is recorded in the manifest (JSON lines,
docs/batch.md); ``--resume`` skips frames done and verified.
"""

from __future__ import annotations

import os
from pathlib import Path

from polyshade.batch.cluster import AUTO_MIN_FRAMES
from polyshade.cli.output import add_dask_options
from polyshade.errors import InputError

MOVIE_SUFFIXES = (".gif", ".mp4")


def add_options(r) -> None:
    g = r.add_argument_group("batches and animations (docs/batch.md)")
    add_dask_options(g, "render", auto=f"a LocalCluster of one worker per core for a batch of {AUTO_MIN_FRAMES} "
                                       f"frames or more on more than one core (a single frame: always here)")
    g.add_argument("--write-on-workers", action="store_true",
                   help="on Dask: each worker writes its own frames to the output paths (a folder the workers and "
                        "this machine share) and sends back only their hashes; not for -o .gif/.mp4")
    g.add_argument("--manifest", help="JSON-lines record of the frames written (default: manifest.jsonl in the "
                                      "outputs' common folder)")
    g.add_argument("--resume", action="store_true", help="skip frames the manifest records whose files still "
                                                         "have their hash; render the rest")
    g.add_argument("--movie", help="also assemble each scene's frames into this .gif or .mp4 (a template without "
                                   "{frame})")


def wanted(args) -> bool:
    """Whether this render is a batch (several scenes or modes, an animation, a template, Dask, a movie)."""
    from polyshade.batch.template import fields_of
    from polyshade.scene.format import Scene

    scenes = args.scene or []
    counted = isinstance(args.workers, int) and args.workers > 0  # --workers auto or 0: a single frame stays one
    if len(scenes) > 1 or args.mode == "all" or counted or args.scheduler or args.resume or args.manifest \
            or args.movie or args.write_on_workers:
        return True
    if args.output and (fields_of(args.output) or Path(args.output).suffix.lower() in MOVIE_SUFFIXES):
        return True
    return bool(scenes) and Scene.load(scenes[0]).animation is not None


def run(args) -> int:
    from polyshade.batch import jobs as J
    from polyshade.batch import media
    from polyshade.batch.manifest import Manifest
    from polyshade.batch.cluster import cores
    from polyshade.batch.run import check_outputs, groups, results_dask, results_here, run as run_batch
    from polyshade.batch.template import expand, fields_of
    from polyshade.cli.output import check_threads, cluster, number_or_text, on_dask, shader_defines, where
    from polyshade.cli.progress import Progress

    scenes = args.scene or []
    if not scenes:
        raise InputError("a batch needs scene files: polyshade render A.toml B.toml ... -o 'out/{scene}_{mode}.png'")
    for flag, value in (("--raw", args.raw), ("--aov", args.aov), ("--png16", args.png16 or None),
                        ("--strict", args.strict or None)):
        if value:
            raise InputError(f"{flag}: for one image; a batch writes 8-bit PNGs, GIFs or MP4s")
    J.check_scenes(scenes)
    overrides = dict(width=args.width, height=args.height, precision=args.precision, interpolation=args.interpolation,
                     raster=args.raster, tolerance=number_or_text(args.tolerance), backend=args.backend,
                     lighting=args.lighting, lighting_twin=args.lighting_twin, fit=True if args.fit else None,
                     samples=args.samples)
    jobs = J.plan(scenes, J.modes_of(args.mode), overrides)
    several_modes = len({j.mode for j in jobs}) > 1
    animated = any(j.fields["frames"] > 1 for j in jobs)
    template = args.output or ("{scene}" + ("_{mode}" if several_modes else "") +
                               ("_{frame:04d}" if animated else "") + ".png")
    suffix = Path(template).suffix.lower()
    movie_only = suffix in MOVIE_SUFFIXES
    movie_template = template if movie_only else args.movie
    if not movie_only and suffix != ".png":
        raise InputError(f"-o {template}: a batch writes .png frames, or a .gif or .mp4 movie")
    if movie_only and args.write_on_workers:
        raise InputError(f"--write-on-workers: -o {template} is one movie made from every frame in this process; "
                         f"write the frames with -o 'frames/{{frame:04d}}.png' --movie {Path(template).name}")
    if movie_template is not None and Path(movie_template).suffix.lower() not in MOVIE_SUFFIXES:
        raise InputError(f"--movie {movie_template}: name a .gif or .mp4")
    inputs = {os.path.abspath(p) for p in scenes}

    # every path decided, and checked, before any rendering
    movies = {}
    if movie_template is not None:
        flag = "-o" if movie_only else "--movie"
        if {"frame", "index"} & fields_of(movie_template, flag):
            raise InputError(f"{flag} {movie_template}: a movie holds every frame; {{frame}} and {{index}} "
                             f"cannot name it")
        firsts = {}
        for j in jobs:
            firsts.setdefault(j.sequence, j)
        paths = expand(movie_template, [j.fields for j in firsts.values()], flag)
        for (seq, j), p in zip(firsts.items(), paths):
            _check(p, flag, args.force, inputs)
            movies[seq] = (p, j.fps, {})
    outputs = [] if movie_only else expand(template, [j.fields for j in jobs], "-o")
    for p in outputs:
        if os.path.abspath(p) in inputs:
            raise InputError(f"-o {p}: that is an input file; refusing to overwrite it")
    manifest = None
    if not movie_only:
        mpath = Path(args.manifest) if args.manifest else Path(os.path.commonpath(
            [os.path.abspath(p.parent) for p in outputs])) / "manifest.jsonl"
        if mpath.exists() and not (args.resume or args.force):
            raise InputError(f"--manifest {mpath}: exists (an earlier batch); pass --resume to go on with it or "
                             f"--force to start again")
        manifest = Manifest(mpath)
        if args.resume:
            manifest.load()

        todo = check_outputs(jobs, outputs, manifest, args.force, args.resume)  # before any rendering
    else:
        todo = jobs

    options = {"device": args.device, "shader_defines": shader_defines(args.define)}
    options = {k: v for k, v in options.items() if v}
    check_threads(args)
    # the frames left to render, in the tasks they would make on one worker per core
    per_worker = max(1, cores() // max(1, args.threads or 1))
    dask = on_dask(args, tasks=len(groups(todo, per_worker)), frames=len(todo))

    def keep_frame(job, result):
        if job.sequence in movies and result.png:  # (a frame a worker wrote is read back at the end)
            movies[job.sequence][2][job.fields["frame"]] = media.decode_png(result.png)

    def go(executor):
        with Progress(len(jobs), "render", args.quiet, unit="frame") as progress:
            if movie_only:
                stream = results_dask(executor, jobs, options) if executor else results_here(jobs, None, options)
                for result in stream:
                    keep_frame(jobs[result.index], result)
                    progress.update()
                return None
            return run_batch(jobs, outputs, manifest, force=args.force, resume=args.resume, executor=executor,
                             renderer_options=options, progress=progress, on_result=keep_frame,
                             write_on_workers=args.write_on_workers)

    if dask:
        with cluster(args) as client:
            summary = go(client)
    else:
        summary = go(None)
    place = where(args) + (", frames written by the workers" if dask and args.write_on_workers else "")

    for seq, (path, fps, frames) in movies.items():
        # frames skipped by --resume, or written by the workers (--write-on-workers): read back
        if len(frames) < sum(1 for j in jobs if j.sequence == seq):
            for j, out in zip(jobs, outputs):
                if j.sequence == seq and j.fields["frame"] not in frames:
                    frames[j.fields["frame"]] = media.decode_png(Path(out).read_bytes())
        from polyshade.files import publish

        data = media.encode(path.suffix.lower(), [frames[i] for i in sorted(frames)], fps)
        publish(path, data, force=args.force, flag="-o" if movie_only else "--movie")
        print(f"wrote {path} ({len(frames)} frames at {fps:g} fps, {len(data) / 1024:.0f} KiB)")
    if summary is not None:
        fps = summary.rendered / summary.wall_s if summary.wall_s > 0 else 0.0
        skipped = f", {summary.skipped} done before and verified" if summary.skipped else ""
        print(f"rendered {summary.rendered} frame(s){skipped} in {summary.wall_s:.1f} s ({fps:.2f} frames/s) "
              f"{place}; manifest {manifest.path}")
    return 0


def _check(path: Path, flag: str, force: bool, inputs) -> None:
    if os.path.abspath(path) in inputs:
        raise InputError(f"{flag} {path}: that is an input file; refusing to overwrite it")
    if path.exists() and not force:
        raise InputError(f"{flag} {path}: file exists; pass --force to overwrite it")
    if not path.parent.is_dir():
        raise InputError(f"{flag} {path}: folder {path.parent} does not exist")
