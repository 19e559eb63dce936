"""What runs on a Dask worker: one Renderer per worker process, held for the process's life.

The first task a worker runs opens the Vulkan context (``Renderer``) and keeps
it in this module; every later task of that process reuses it, with the
buffers and pipelines of the variants it rendered last. Tasks are groups of
consecutive frames of one variant (polyshade.batch.run), rendered back to
back and returned together; the caller writes them, or with
``--write-on-workers`` the worker writes each frame itself
(``render_group_write``, ``write_frame``) and returns only its
hash and times.
"""

from __future__ import annotations

import atexit

_RENDERERS: dict = {}  # options -> Renderer, one per process


def renderer(options: dict):
    """This process's Renderer for ``options`` (device, validation, shader_defines), made once."""
    from polyshade.render.renderer import Renderer

    key = repr(sorted(options.items()))
    if key not in _RENDERERS:
        if len(_RENDERERS) == 0:
            atexit.register(close)
        _RENDERERS[key] = Renderer(**options)
    return _RENDERERS[key]


def close() -> None:
    for r in _RENDERERS.values():
        r.close()
    _RENDERERS.clear()


def render_group(jobs: list, options: dict) -> list:
    """Render ``jobs`` (one variant's frames, in order) with this process's Renderer; their Results."""
    from polyshade.batch.jobs import render

    r = renderer(options)
    return [render(r, job) for job in jobs]


def write_frame(path, data: bytes, overwrite: bool) -> tuple[str, float]:
    """Write one frame with publish; (its sha256, ms). Without ``overwrite`` an existing file with the
    same bytes is accepted (a frame written before its task was run again), one with others refused."""
    import hashlib
    import time
    from pathlib import Path

    from polyshade.files import OutputError, OutputExists, publish

    digest = hashlib.sha256(data).hexdigest()
    t = time.perf_counter()
    try:
        publish(path, data, force=overwrite, flag="-o")
    except OutputExists:
        try:
            there = Path(path).read_bytes()
        except OSError:
            there = None
        if there is None or hashlib.sha256(there).hexdigest() != digest:
            raise OutputError(f"-o {path}: exists with other bytes than this frame rendered again; refusing to "
                              f"overwrite it (renders should be deterministic: is another batch writing there?)") \
                from None
    return digest, 1e3 * (time.perf_counter() - t)


def render_group_write(jobs: list, paths: list, options: dict, overwrite: bool) -> list:
    """Render ``jobs`` and write each to its path (shared with the caller); their Results without bytes."""
    from polyshade.batch.jobs import render

    r = renderer(options)
    out = []
    for job, path in zip(jobs, paths):
        result = render(r, job)
        result.sha256, result.write_ms = write_frame(path, result.png, overwrite)
        result.nbytes, result.png = len(result.png), b""
        out.append(result)
    return out


def pid() -> int:
    import os

    return os.getpid()
