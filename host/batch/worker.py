"""What runs on a Dask worker: one Renderer per worker process, held for the process's life.

The first task a worker runs opens the Vulkan context (``Renderer``) and keeps
it in this module; every later task of that process reuses it, with the
buffers and pipelines of the variants it rendered last. Tasks are groups of
consecutive frames of one variant (polyshade.batch.run), rendered back to
back and returned together; the caller writes them, or with
``--write-on-workers`` the worker writes each frame itself
(``render_group_write``: polyshade.batch.run.write_frame) and returns only its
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


def render_group_write(jobs: list, paths: list, options: dict, overwrite: bool) -> list:
    """Render ``jobs`` and write each to its path (shared with the caller); their Results without bytes."""
    from polyshade.batch.jobs import render
    from polyshade.batch.run import write_frame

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
