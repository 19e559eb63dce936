"""A batch as a list of jobs (one frame each), and rendering one job to PNG bytes.

``plan(scenes, modes)`` turns scene files (or Scenes) and modes into Jobs
in batch order: scene by scene, mode by mode, frame by frame. A job holds
the still scene of its frame (polyshade.batch.animation), so a worker
needs nothing else. ``render(renderer, job)`` draws it and encodes the
PNG; the same function runs in this process and on every Dask worker,
which is why a batch's files are the same bytes wherever it ran.
"""

from __future__ import annotations

import hashlib
import os
import socket
import time
from dataclasses import dataclass, field
from pathlib import Path

from polyshade.batch import animation
from polyshade.errors import InputError
from polyshade.scene.format import Scene
from polyshade.shading.modes import AUTO, MODE_NAMES

ALL = "all"  # --mode all: every shading mode, cheapest first


@dataclass
class Job:
    index: int  # place in the batch
    scene: Scene  # the still scene of this frame
    fields: dict  # the output template's fields (polyshade.batch.template)
    variant: str  # frames of one variant (scene file, mode, settings) share their pipelines
    settings: str  # sha256 of what determines the image: a recorded frame with other settings is stale
    sequence: str = ""  # the frames of one scene in one --mode: one GIF or MP4
    fps: float = 12.0

    @property
    def mode(self) -> str:
        return self.fields["mode"]


@dataclass
class Result:
    index: int
    png: bytes
    width: int
    height: int
    gpu_ms: float
    timings: dict  # GPU ms per pass
    # host ms: prepare (mesh, normals, world space), compile (buffers, upload, pipelines and the first
    # submit's extra: Frame.compile_ms), render (submit to readback), encode (PNG), other
    host_ms: dict = field(default_factory=dict)
    worker: str = ""
    # written by the worker itself (--write-on-workers): the file's sha256, size and write time; png is empty
    sha256: str = ""
    nbytes: int = 0
    write_ms: float = 0.0


def modes_of(value: str | None) -> list | None:
    """--mode as a list: None (each scene's own), one mode, or every mode for "all"."""
    if value is None:
        return None
    if value == ALL:
        return list(MODE_NAMES)
    return [value]


def plan(scenes: list, modes: list | None = None, overrides: dict | None = None, names: list | None = None) -> list:
    """The jobs of ``scenes`` (paths or Scenes) in ``modes`` (None: each scene's own mode) with ``overrides``."""
    overrides = {k: v for k, v in (overrides or {}).items() if v is not None}
    jobs = []
    for n, item in enumerate(scenes):
        scene = Scene.load(item) if isinstance(item, (str, os.PathLike)) else item
        name = names[n] if names else (Path(item).stem if isinstance(item, (str, os.PathLike)) else
                                       Path(scene.source).stem or f"scene{n}")
        scene = scene.replace(**overrides) if overrides else scene
        count = animation.frames(scene)
        stills = [animation.frame_scene(scene, i) for i in range(count)]
        for mode in modes or [None]:
            for i, still in enumerate(stills):
                if mode is not None:
                    still = still.replace(mode=mode)
                r = still.render
                lighting = r.lighting if ("/" not in r.lighting and not r.lighting.endswith(".glsl")) \
                    else Path(r.lighting).stem
                fields = dict(scene=name, mode=r.mode, frame=i, frames=count, index=len(jobs),
                              precision=r.precision, interpolation=r.interpolation, raster=r.raster,
                              backend=r.backend, lighting=lighting, width=still.image.width,
                              height=still.image.height, samples=r.samples)
                settings = hashlib.sha256(repr(still).encode()).hexdigest()
                variant = f"{name}|{n}|{r.mode}|{r.precision}|{r.interpolation}|{r.raster}|{r.backend}|{r.lighting}"
                jobs.append(Job(index=len(jobs), scene=still, fields=fields, variant=variant, settings=settings,
                                sequence=f"{n}|{mode}", fps=scene.animation.fps if scene.animation else 12.0))
    return jobs


def render(renderer, job: Job) -> Result:
    """Draw ``job`` with ``renderer`` and encode its 8-bit PNG; times on the host and the GPU."""
    from polyshade.render.images import png_bytes
    from polyshade.scene.prepare import prepare
    from polyshade.science import auto

    t0 = time.perf_counter()
    scene = job.scene
    if scene.render.mode == AUTO:
        frame = auto.render(renderer, scene)
        prep_ms = 0.0
    elif scene.render.samples > 1:
        frame = renderer.render(scene)
        prep_ms = 0.0
    else:
        prep = prepare(scene)
        prep_ms = 1e3 * (time.perf_counter() - t0)
        frame = renderer.render(prep)
    t1 = time.perf_counter()
    encoded = png_bytes(frame.image)
    t2 = time.perf_counter()
    compile_ms = frame.compile_ms or 0.0
    total = 1e3 * (t1 - t0)
    host = {"prepare": prep_ms, "compile": compile_ms, "render": frame.wall_ms,
            "other": max(0.0, total - prep_ms - compile_ms - frame.wall_ms), "encode": 1e3 * (t2 - t1)}
    return Result(index=job.index, png=encoded, width=frame.width, height=frame.height,
                  gpu_ms=frame.gpu_ms, timings=dict(frame.timings), host_ms=host,
                  worker=f"{socket.gethostname()}:{os.getpid()}")


def check_scenes(paths: list) -> None:
    """Every scene path exists (one line naming the first that does not)."""
    for p in paths:
        if not Path(p).is_file():
            raise InputError(f"{p}: scene file not found")
