"""The Renderer: owns the Vulkan context and renders scenes to Frames.

    with polyshade.Renderer() as r:
        frame = r.render(scene, mode="phong")

A scene is prepared (polyshade.scene.prepare), made ready on its backend
(a Backend: polyshade.render.compute or polyshade.render.graphics) once,
and kept: rendering it again is a submit and a readback.

A Renderer may be shared by threads: one lock (``Renderer.lock``) covers
every use of its device (upload, submit, readback, freeing scenes, close),
so renders from several threads run one after another, each with the image
a single thread gets; ``close()`` waits for the render in progress, and a
render after it is refused. For work in parallel, give each thread its own
Renderer (docs/reliability.md, "Threads").
"""

from __future__ import annotations

import dataclasses
import threading
import time
from collections import OrderedDict

import numpy as np

from polyshade.errors import DeviceError, InputError
from polyshade.gpu.commands import CommandPool
from polyshade.gpu.context import Context
from polyshade.render.backend import Backend
from polyshade.render.compute import ComputeScene
from polyshade.render.frame import Frame
from polyshade.render.graphics import GraphicsScene
from polyshade.scene.format import Scene
from polyshade.scene.prepare import prepare
from polyshade.scene.prepared import Prepared
from polyshade.shading.modes import AUTO

BACKENDS = {"compute": ComputeScene, "graphics": GraphicsScene}
PREPARED_OVERRIDES = ("mode", "interpolation", "precision", "arithmetic", "raster", "rasterizer", "backend", "lighting",
                      "interpolants")
# options of the scene made ready on the device, as opposed to overrides of the scene itself
BACKEND_OPTIONS = ("specialize", "color_target", "max_chunk_faces", "output", "shade_run")


class Renderer:
    """Owns the Vulkan context; renders Scenes (or Prepared scenes) to Frames.

    ``device``: a substring of the Vulkan device name (default lavapipe, or
    ``POLYSHADE_DEVICE``). ``validation``: enable the Khronos validation layer
    and raise its messages at the end of each render (default
    ``POLYSHADE_VALIDATION=1``). ``keep_scenes``: how many scenes keep their
    buffers, pipelines and recorded command buffers. ``warm_up``: a
    scene's first render submits its first band twice and reports the
    second, so that shader compilation (at the first dispatch on lavapipe)
    is counted in ``Frame.compile_ms`` and not as GPU time. ``shader_defines``:
    more ``-D`` flags for every shader, after the plan's (``GUARD_<NAME>=0``
    compiles a guard of glsl/include/guards.glsl out, to show what it
    prevents; the scanline path's ``POISON=1`` starts covered pixels at -1).
    """

    def __init__(self, device: str | None = None, validation: bool | None = None, keep_scenes: int = 4,
                 shader_defines: dict | None = None, warm_up: bool = True):
        self.ctx = Context(device, validation)
        # a scene's first submit also compiles its shaders (lavapipe compiles at the first dispatch):
        # with warm_up that submit is made once more, and only the second one's timings are reported
        self.warm_up = warm_up
        self.pool = CommandPool(self.ctx)
        self.shader_defines = dict(shader_defines or {})
        self._scenes: OrderedDict = OrderedDict()  # key -> (Backend, the scene it was made from)
        self._keep = keep_scenes
        self._closed = False
        # one device, one queue, one command pool: every use of them holds this lock (re-entrant, so
        # render may call upload and render_bands); a scene whose bands are being yielded is pinned, so
        # that another thread's uploads cannot free it between two bands
        self.lock = threading.RLock()
        self._pins: dict = {}  # id(backend) -> bands generators using it
        self._retired: list = []  # backends dropped from the kept scenes while pinned

    def _check_open(self):
        if self._closed:
            raise DeviceError("this Renderer is closed; make a new one")

    def _drop(self, backend):
        if self._pins.get(id(backend)):
            self._retired.append(backend)  # freed when its last bands generator lets go
        else:
            backend.destroy()

    def _unpin(self, backend):
        with self.lock:
            n = self._pins.get(id(backend), 0) - 1
            if n > 0:
                self._pins[id(backend)] = n
                return
            self._pins.pop(id(backend), None)
            if any(b is backend for b in self._retired):
                self._retired = [b for b in self._retired if b is not backend]
                if not self._closed:
                    backend.destroy()

    @property
    def device_name(self) -> str:
        return self.ctx.info.name

    @property
    def device_info(self):
        """What the device supports (name, driver, float64, float16, limits): polyshade.gpu.context.DeviceInfo."""
        return self.ctx.info

    def _prepared(self, scene, overrides) -> Prepared:
        if isinstance(scene, Prepared):
            if overrides:
                bad = set(overrides) - set(PREPARED_OVERRIDES)
                if bad:
                    raise InputError(f"{', '.join(sorted(bad))}: cannot override on a Prepared scene")
                if "lighting" in overrides:
                    from polyshade.shading.models import resolve

                    overrides = dict(overrides, lighting=resolve(overrides["lighting"]))
                scene = dataclasses.replace(scene, **overrides)
            return scene
        if overrides:
            scene = scene.replace(**overrides)
        return prepare(scene)

    def upload(self, scene: Scene | Prepared, *, max_band_rows: int | None = None, **overrides) -> Backend:
        """``scene`` made ready on its backend (kept for the next render of the same scene and settings).

        Overrides as for ``render``; the result is the Backend the render
        runs, with its buffers, plan and byte counts (read only).
        """
        with self.lock:
            self._check_open()
            return self._upload(scene, max_band_rows, overrides)

    def _upload(self, scene, max_band_rows, overrides) -> Backend:
        overrides = {k: v for k, v in overrides.items() if v is not None}
        options = {k: overrides.pop(k) for k in BACKEND_OPTIONS if k in overrides}
        key = (id(scene) if isinstance(scene, Prepared) else repr(scene), tuple(sorted(overrides.items())),
               max_band_rows, tuple(sorted(options.items())))
        if key in self._scenes:
            self._scenes.move_to_end(key)
            return self._scenes[key][0]
        prep = self._prepared(scene, overrides)
        t0 = time.perf_counter()
        backend = BACKENDS[prep.backend](self.ctx, self.pool, prep, max_band_rows,
                                         shader_defines=self.shader_defines, **options)
        # host time to make it: SPIR-V (compiled or from the cache), pipelines, buffers, recordings
        backend.build_ms = 1e3 * (time.perf_counter() - t0)
        backend.compile_ms = None  # measured by its first render
        self._scenes[key] = (backend, scene)  # the scene stays alive while its id() is a key
        while len(self._scenes) > self._keep:
            _, (old, _) = self._scenes.popitem(last=False)
            self._drop(old)
        return backend

    def _warm(self, gs) -> float:
        """Compile ``gs``'s shaders before the render that is timed; the ms that took (0 once warm).

        ``build_ms`` (making the pipelines) plus the first submit's extra GPU
        time over a warm one: what a cold start costs beyond the frame.
        """
        if gs.compile_ms is not None:
            return 0.0
        if not self.warm_up or gs.compiled:
            # (every pipeline already made and run for another scene of the variant: nothing to compile)
            gs.compile_ms = gs.build_ms
            return gs.compile_ms
        cold = sum(gs.run_band(0)[3].values())
        warm = sum(gs.run_band(0)[3].values())
        gs.compile_ms = gs.build_ms + max(0.0, cold - warm)
        return gs.compile_ms

    def forget(self) -> None:
        """Free every kept scene's device objects now (they are made again when next rendered)."""
        with self.lock:
            for backend, _ in reversed(list(self._scenes.values())):
                self._drop(backend)
            self._scenes.clear()

    def render_bands(self, scene, *, max_band_rows: int | None = None, **overrides):
        """Yield ``(y0, Frame)`` band by band, top to bottom, without assembling the image.

        Each band's Frame holds only its rows; for images far larger than
        memory should hold at once.
        """
        with self.lock:
            gs = self.upload(scene, max_band_rows=max_band_rows, **overrides)
            compile_ms = self._warm(gs)
            self._pins[id(gs)] = self._pins.get(id(gs), 0) + 1
        try:
            yield from self._bands(gs, compile_ms)
        finally:
            self._unpin(gs)

    def _bands(self, gs, compile_ms):
        for band in range(len(gs.bands)):
            t0 = time.perf_counter()
            with self.lock:  # one band at a time holds the device; other threads render between bands
                self._check_open()
                y0, color, keys, ms = gs.run_band(band)
                self.ctx.check_validation()
            common = dict(srgb=gs.prep.srgb, timings=ms, wall_ms=1e3 * (time.perf_counter() - t0),
                          compile_ms=compile_ms if band == 0 else 0.0)
            if gs.output == "rgba8":  # the band's 8-bit image only
                yield y0, Frame(color=None, image=color, **common)
            else:
                yield y0, Frame(color=color, keys=keys, to_ids=gs.triangle_ids, **common)

    def render(self, scene, mode: str | None = None, *, on_band=None, **overrides) -> Frame:
        """Render ``scene`` (a Scene or Prepared); keyword overrides as on the command line.

        Overrides: mode, interpolation, precision, raster, backend, lighting,
        width, height (Scenes only for width and height). ``specialize=False``
        renders with the general pipeline (every term, light counts read per
        frame, every buffer), the baseline the specialized variant is
        measured and checked against. ``color_target="image"`` has the shade
        pass write a storage image that is then copied to the readback
        buffer, instead of writing that buffer directly.
        ``max_chunk_faces=N`` splits the scene into chunks of at most N faces
        (a scene too large for one storage buffer is split anyway);
        ``max_band_rows=N`` renders in bands of at most N rows.
        ``output="rgba8"`` has the shade pass write the 8-bit image (the
        codes ``Frame.image`` would give) and reads back only that, 4 bytes a
        pixel: the Frame then has ``image`` but no ``color`` or ``visibility``.
        ``shade_run=N`` (1, 2, 4, 8, 16) overrides the pixels a shade lane
        colours, which the plan chooses from the pixels per triangle.
        ``mode="auto"`` is chosen outside the Renderer: ``polyshade.science.auto.render``.
        ``on_band(done, total)`` is called after each band of an image drawn
        in several (a progress display for long renders).
        """
        with self.lock:
            self._check_open()
            return self._render(scene, mode, on_band, overrides)

    def _render(self, scene, mode, on_band, overrides) -> Frame:
        t0 = time.perf_counter()
        overrides = {k: v for k, v in dict(overrides, mode=mode).items() if v is not None}
        wanted = overrides.get("mode") or (scene.mode if isinstance(scene, Prepared) else scene.render.mode)
        if wanted == AUTO:
            raise InputError("mode auto: choose the mode with polyshade.science.auto.render(renderer, scene)")
        samples = overrides.pop("samples", None) or (1 if isinstance(scene, Prepared) else scene.render.samples)
        if samples > 1:
            return self._supersampled(scene, samples, overrides)
        max_band_rows = overrides.pop("max_band_rows", None)
        gs = self.upload(scene, max_band_rows=max_band_rows, **overrides)
        t_warm = time.perf_counter()
        compile_ms = self._warm(gs)
        warm_s = time.perf_counter() - t_warm
        H, W = gs.prep.height, gs.prep.width
        rgba8 = gs.output == "rgba8"
        timings: dict = {}
        submit_ms = copy_ms = 0.0
        if len(gs.bands) == 1:
            _, color, keys, timings = gs.run_band(0)
            submit_ms, copy_ms = gs.submit_ms, gs.copy_ms
        else:
            # bands: each copied once, straight into the whole image; the
            # visibility is made from the keys only if asked for
            rgba = np.empty((H, W, 4), np.uint8 if rgba8 else np.float32)
            keys = None if rgba8 else np.empty((H, W), np.uint64)
            for band, (y0, rows) in enumerate(gs.bands):
                _, _, _, ms = gs.run_band(band, rgba[y0 : y0 + rows], None if rgba8 else keys[y0 : y0 + rows])
                if on_band is not None:
                    on_band(band + 1, len(gs.bands))
                submit_ms += gs.submit_ms
                copy_ms += gs.copy_ms
                for name, t in ms.items():
                    timings[name] = timings.get(name, 0.0) + t
            color = rgba[:, :, :3]
        self.ctx.check_validation()
        # the wall clock leaves out what compile_ms reports: building the pipelines, the warm-up submits
        wall_ms = 1e3 * (time.perf_counter() - t0 - warm_s) - (gs.build_ms if compile_ms else 0.0)
        common = dict(srgb=gs.prep.srgb, timings=timings, wall_ms=wall_ms, bands=len(gs.bands), chunks=gs.chunks,
                      compile_ms=compile_ms)
        if rgba8:
            frame = Frame(color=None, image=color, **common)
        else:
            frame = Frame(color=color, keys=keys, to_ids=gs.triangle_ids, **common)
        # host time from submit to fence, and copying out of the mapped buffers
        frame.submit_ms, frame.readback_ms = submit_ms, copy_ms
        frame.prep = gs.prep
        return frame

    def render_many(self, scenes, **overrides):
        """Yield one Frame for each item of ``scenes``, in order: a Scene or Prepared, or a
        ``(scene, {overrides})`` pair; ``overrides`` apply to every item (an item's own win).

        Frames of one variant (the same shader defines and light counts) share
        its pipelines (polyshade.gpu.pipeline): a scene that differs from the
        previous one only in its data (an animation's next frame) makes its
        buffers and records its commands, and compiles nothing; the last
        ``keep_scenes`` scenes keep everything.
        """
        for item in scenes:
            scene, own = item if isinstance(item, tuple) else (item, {})
            yield self.render(scene, **{**overrides, **own})

    # samples drawn per band of a supersampled frame: memory stays bounded whatever the size
    SUPERSAMPLE_BAND_SAMPLES = 1 << 22

    def _supersampled(self, scene, k: int, overrides) -> Frame:
        """k x k samples a pixel (the image drawn k times larger), averaged with a box filter, band by band.

        The Frame's colour is the mean of each pixel's k x k samples (in
        float64, then float32), ``coverage`` the share of them that drew,
        and ``visibility`` and ``depth`` those of each pixel's central sample.
        """
        if isinstance(scene, Prepared):
            raise InputError("samples: supersampling needs a Scene (it draws the image larger), not a Prepared")
        t0 = time.perf_counter()
        W, H = (overrides.pop("width", None) or scene.image.width), (overrides.pop("height", None) or scene.image.height)
        big = scene.replace(width=W * k, height=H * k)
        # whole pixels a band: a multiple of k rows, within the device's storage-buffer limit too
        limit_rows = self.ctx.info.max_storage_buffer_range // (16 * W * k)
        rows = k * max(1, min(self.SUPERSAMPLE_BAND_SAMPLES // (W * k * k), limit_rows // k))
        color = np.empty((H, W, 3), np.float32)
        coverage = np.empty((H, W))
        ids = np.empty((H, W), np.int64)
        depth = np.empty((H, W), np.float32)
        timings, compile_ms, prep = {}, 0.0, None
        for y0, band in self.render_bands(big, max_band_rows=rows, **overrides):
            r0, n = y0 // k, band.height // k
            c = band.color.astype(np.float64).reshape(n, k, W, k, 3).mean(axis=(1, 3))
            color[r0:r0 + n] = c.astype(np.float32)
            drawn = band.visibility >= 0
            coverage[r0:r0 + n] = drawn.reshape(n, k, W, k).mean(axis=(1, 3))
            ids[r0:r0 + n] = band.visibility[k // 2::k, k // 2::k]
            depth[r0:r0 + n] = band.depth[k // 2::k, k // 2::k]
            for name, t in band.timings.items():
                timings[name] = timings.get(name, 0.0) + t
            compile_ms += band.compile_ms
        prep = self.upload(big, max_band_rows=rows, **overrides).prep
        frame = Frame(color=color, visibility=ids, srgb=prep.srgb, timings=timings, compile_ms=compile_ms,
                      wall_ms=1e3 * (time.perf_counter() - t0) - compile_ms, depth=depth)
        frame.coverage, frame.samples, frame.prep = coverage, k, prep
        return frame

    def close(self):
        """Free everything; waits for a render in progress in another thread. Idempotent."""
        with self.lock:
            if self._closed:
                return
            self.forget()
            for backend in self._retired:
                backend.destroy()
            self._retired.clear()
            self._closed = True
            self.pool.destroy()
            self.ctx.close()

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()
