"""Running a batch: jobs rendered here or on Dask, results streamed back, each frame written once.

``run(jobs, outputs, manifest, ...)`` renders every job not already done
(``resume``: recorded in the manifest with the same settings and the same
file hash), writes each frame atomically (polyshade.files.publish) as its
result arrives, records it, and returns a summary. Where the jobs run:

- ``executor=None``: in this process, with ``renderer`` (or a new one);
- ``executor=client`` (a distributed.Client): tasks of up to ``GROUP``
  consecutive frames of one variant, so a worker renders a variant's frames
  back to back with its pipelines warm; a worker that dies has its task run
  again elsewhere (Dask's own retry), and a frame that arrives twice is
  written once;
- ``write_on_workers=True`` (with an executor): each worker writes its own
  frames to their paths (a folder every worker and the caller share) with
  polyshade.batch.worker.write_frame, and sends back only the hash, size
  and times; the caller records them in the manifest and shows the progress. A frame that
  a killed worker had written before its task was run again elsewhere is
  accepted when the new bytes are the same (renders are deterministic) and
  refused (OutputError, exit 2) when they differ.
"""

from __future__ import annotations

import math
import os
import time
from dataclasses import dataclass, field

from polyshade.batch.manifest import Manifest
from polyshade.batch.template import describe
from polyshade.errors import InputError
from polyshade.files import publish

GROUP = 8  # frames a task at most: progress and retries stay fine-grained


@dataclass
class Summary:
    rendered: int = 0
    skipped: int = 0  # done and verified (resume)
    wall_s: float = 0.0
    results: dict = field(default_factory=dict)  # index -> Result (without its bytes)
    records: list = field(default_factory=list)


def groups(jobs: list, workers: int, size: int = GROUP) -> list:
    """Jobs split into tasks: consecutive frames of one variant, at most ``size``, spread over ``workers``."""
    by_variant: dict = {}
    for job in jobs:
        by_variant.setdefault(job.variant, []).append(job)
    out = []
    for frames in by_variant.values():
        n = max(1, min(size, math.ceil(len(frames) / max(1, workers))))
        out += [frames[i:i + n] for i in range(0, len(frames), n)]
    return out


def check_outputs(jobs, outputs, manifest: Manifest, force: bool, resume: bool) -> list:
    """The jobs to render; refuses (before any work) outputs that exist unless --force or --resume."""
    todo = []
    for job, out in zip(jobs, outputs):
        if not out.parent.is_dir():
            raise InputError(f"-o {out}: folder {out.parent} does not exist")
        if resume and manifest.done(out, job.settings):
            continue
        if out.exists() and not (force or resume):
            raise InputError(f"-o {out}: file exists ({describe(job.fields)}); pass --force to overwrite it "
                             f"or --resume to keep the frames already done")
        todo.append(job)
    return todo


def results_here(jobs, renderer=None, renderer_options=None):
    """Render ``jobs`` in this process, in order."""
    from polyshade.batch.jobs import render

    own = renderer is None
    if own:
        from polyshade.render.renderer import Renderer

        renderer = Renderer(**(renderer_options or {}))
    try:
        for job in jobs:
            yield render(renderer, job)
    finally:
        if own:
            renderer.close()


def results_dask(client, jobs, renderer_options=None, size: int = GROUP, paths: dict | None = None,
                 overwrite: bool = False):
    """Render ``jobs`` on ``client``'s workers; Results in the order they arrive. ``paths`` ({index:
    path}): the workers write the frames there themselves (worker.write_frame) and send no PNG bytes."""
    from distributed import as_completed

    from polyshade.batch.worker import render_group, render_group_write

    n = max(1, len(client.scheduler_info().get("workers", {})))
    tasks = groups(jobs, n, size)
    options = dict(renderer_options or {})

    def submit(g):
        key = f"polyshade-{g[0].index}-{len(g)}-{time.monotonic_ns()}"
        if paths is None:
            return client.submit(render_group, g, options, pure=False, key=key)
        return client.submit(render_group_write, g, [os.path.abspath(paths[j.index]) for j in g], options,
                             overwrite, pure=False, key=key)

    futures = [submit(g) for g in tasks]
    try:
        for future in as_completed(futures):
            try:
                results = future.result()
            except Exception as exc:  # a task that failed on every try: its error, in one line
                from polyshade.errors import PolyshadeError

                if isinstance(exc, PolyshadeError):
                    raise
                raise InputError(f"dask: a task failed: {type(exc).__name__}: {exc}") from None
            yield from results
            future.release()
    finally:
        for f in futures:
            f.cancel()


def run(jobs, outputs, manifest: Manifest, *, force=False, resume=False, executor=None, renderer=None,
        renderer_options=None, progress=None, on_result=None, group_size: int = GROUP,
        write_on_workers: bool = False) -> Summary:
    """Render and write ``jobs`` to ``outputs`` (one path each); see the module's description."""
    t0 = time.perf_counter()
    todo = check_outputs(jobs, outputs, manifest, force, resume)
    summary = Summary(skipped=len(jobs) - len(todo))
    path_of = {job.index: out for job, out in zip(jobs, outputs)}
    job_of = {job.index: job for job in jobs}
    if progress is not None and summary.skipped:
        progress.update(summary.skipped)
    overwrite = bool(force or resume)
    on_workers = write_on_workers and executor is not None
    stream = (results_dask(executor, todo, renderer_options, group_size, path_of if on_workers else None,
                           overwrite) if executor is not None
              else results_here(todo, renderer, renderer_options))
    written = set()
    try:
        for result in stream:
            if result.index in written:
                continue  # a retried task's frame that already arrived
            out, job = path_of[result.index], job_of[result.index]
            if on_workers:  # written by its worker: the hash and size came back instead of the bytes
                summary.records.append(manifest.record(out, None, job, result, result.write_ms))
            else:
                tw = time.perf_counter()
                publish(out, result.png, force=overwrite, flag="-o")
                write_ms = 1e3 * (time.perf_counter() - tw)
                summary.records.append(manifest.record(out, result.png, job, result, write_ms))
            written.add(result.index)
            if on_result is not None:
                on_result(job, result)
            result.png = b""
            summary.results[result.index] = result
            summary.rendered += 1
            manifest.save()
            if progress is not None:
                progress.update()
    finally:
        manifest.save(now=True)
    summary.wall_s = time.perf_counter() - t0
    return summary
