"""The Renderer: owns the Vulkan context and renders scenes to Frames.

    with polyshade.Renderer() as r:
        frame = r.render(scene, mode="phong")

A frame is the passes of DESIGN.md, recorded once per scene and resubmitted:

    clear -> vertex -> facet (+ small-triangle raster) -> setup -> raster_large
          -> shade/<mode> -> copy to the readback buffer

Images whose visibility buffer would pass the storage-buffer limit are
rendered in horizontal bands, one recording each.
"""

from __future__ import annotations

import time
from collections import OrderedDict

import numpy as np

from . import layouts as L
from .commands import CommandPool, Recording
from .context import Context
from .errors import DeviceError, InputError
from .frame import Frame
from .memory import INDIRECT, STORAGE, UNIFORM, Buffer, StorageImage
from .pipeline import ComputePass
from .plan import FAN_CAPACITY, make_plan, piece_capacity
from .prepared import Prepared

PRECISION_BITS = {"fp16": 16, "fp32": 32, "fp64": 64}
PREPARED_OVERRIDES = ("mode", "interpolation", "precision", "raster", "backend")
GROUP = 64  # lanes per workgroup of the vertex and facet passes


def _groups_1d(n: int) -> tuple[int, int]:
    """A 2D grid of 64-lane groups covering n lanes within 65,535 per dimension."""
    groups = max(1, -(-n // GROUP))
    gx = min(groups, 65535)
    return gx, -(-groups // gx)


class GpuScene:
    """Buffers, passes and recordings for one prepared scene (one mode, one size)."""

    def __init__(self, ctx, pool, prep: Prepared, max_band_rows: int | None = None, specialize: bool = True,
                 color_target: str = "buffer"):
        self.ctx, self.pool, self.prep = ctx, pool, prep
        self.specialize = specialize
        # "buffer": shade passes write the mapped readback buffer; "image": a
        # storage image, copied to it (the scanline path writes an image)
        self.color_image = color_target == "image" or prep.raster == "scanline"
        self._owned: list = []
        try:
            self._build(max_band_rows)
        except Exception:
            self.destroy()
            raise

    # -- construction ----------------------------------------------------------

    def _buffer(self, size, usage=(STORAGE,), name=""):
        b = Buffer(self.ctx, size, usage, name)
        self._owned.append(b)
        return b

    def _upload(self, array, name, usage=(STORAGE,)):
        array = np.ascontiguousarray(array)
        b = self._buffer(array.nbytes, usage, name)
        b.write(array)
        return b

    def _build(self, max_band_rows):
        ctx, p = self.ctx, self.prep
        if p.precision == "fp64" and not ctx.info.float64:
            raise DeviceError(f"precision fp64: {ctx.info.name} has no shaderFloat64")
        if p.precision == "fp16" and not ctx.info.float16:
            raise DeviceError(f"precision fp16: {ctx.info.name} has no shaderFloat16")
        W, H = p.width, p.height
        self.mode = p.mode
        real = np.float64 if p.precision == "fp64" else np.float32
        nv, nf = len(p.positions), len(p.faces)
        if nf >= 1 << 30:
            raise InputError(f"scene: {nf} triangles; at most {1 << 30} fit the visibility key")
        self.n_vertices, self.n_faces = nv, nf

        # --- bands: no buffer a pass binds may pass maxStorageBufferRange
        limit = ctx.info.max_storage_buffer_range
        # the colour buffer (16 bytes a pixel) and the visibility buffer (8) stay within one storage buffer each
        rows = max(1, min(H, limit // (16 * W)))
        if max_band_rows:
            rows = max(1, min(rows, max_band_rows))
        self.band_rows = rows
        self.plan = make_plan(p, band_rows=rows, specialize=self.specialize, color_image=self.color_image)
        self.bands = [(y0, min(rows, H - y0)) for y0 in range(0, H, rows)]

        # --- scene data, uploaded once (positions relative to the eye: precision
        # is spent near the camera, and moving scene and camera together
        # changes nothing)
        rel = p.positions - p.eye
        pos = np.zeros((max(nv, 1), 4), np.float64)
        pos[:nv, :3] = rel
        pos[:nv, 3] = p.vertex_object
        faces = np.zeros((max(nf, 1), 4), np.uint32)
        if nf:
            faces[:nf, :3] = p.faces
            faces[:nf, 3] = p.face_object.astype(np.uint32) | (p.two_sided[p.face_object].astype(np.uint32) << 31)
        self.face_ids = np.asarray(p.face_ids, np.int64)

        frame = np.zeros(1, L.FRAME)
        R4 = np.eye(4)
        R4[:3, :3] = p.view[:3, :3]
        frame["clip_from_eye_columns"][0] = (p.projection @ R4).T
        frame["view_vector"][0] = [*p.view_vector, 1.0 if p.orthographic else 0.0]
        frame["ambient"][0, :3] = p.ambient
        frame["background"][0, :3] = p.background
        frame["size"][0] = [W, H, nf, nv]
        frame["lights"][0] = [len(p.dir_to_light), len(p.point_position), 0, 0]

        # only the buffers the plan names are made (plan.py decides, for
        # `polyshade plan` to report exactly what a render uploads)
        need = self.plan.buffers
        b = {}
        b["frame"] = self._upload(frame, "frame", (UNIFORM,))
        b["faces"] = self._upload(faces, "faces")
        b["positions"] = self._upload(pos, "positions")
        b["clip"] = self._buffer(max(nv, 1) * 32, name="clip")
        if "shade_positions" in need:
            b["shade_positions"] = self._upload(pos.astype(real), "shade_positions")
        elif self.plan.defines["LIT"]:
            b["shade_positions"] = b["positions"]  # fp64: the float64 positions serve shading as they are
        if "normals" in need:
            nrm = np.zeros((max(nv, 1), 4), real)
            nrm[:nv, :3] = p.normals
            b["normals"] = self._upload(nrm, "normals")
        if "colors" in need:
            b["colors"] = self._buffer(need["colors"], name="colors")
        b["materials"] = self._upload(L.material_rows(p, real), "materials")
        if "lights" in need:
            b["lights"] = self._upload(L.light_rows(p, real), "lights")
        for name in ("tri_shade", "tri_flags", "facet_colors", "visibility", "readback"):
            if name in need:
                b[name] = self._buffer(need[name], name=name)
        b["counters"] = self._buffer(L.COUNTERS.itemsize, (INDIRECT,), name="counters")
        self.clip_capacity = need["clip_list"] // 4
        b["clip_list"] = self._buffer(need["clip_list"], name="clip_list")
        self.readback = b.pop("readback")
        self.image = None
        if self.color_image:
            self.image = StorageImage(ctx, W, rows, "color")
            self._owned.append(self.image)
        self.buffers = b
        self.screen = bool(self.plan.defines["SCREEN_INTERPOLATION"])
        self.piece_capacity = piece_capacity(nf)
        self.fan_capacity = FAN_CAPACITY if self.screen else 0
        self._sized_lists()

        # --- passes
        defines = dict(self.plan.defines, COLOR_IMAGE=int(self.color_image))
        spec = {0: self.plan.spec["N_DIR"], 1: self.plan.spec["N_POINT"]} if self.plan.spec else {}
        self.defines = defines
        B = L.BINDINGS
        vertex_binds = ["frame", "positions", "clip"]
        if p.mode == "gouraud":
            vertex_binds += ["shade_positions", "normals", "colors", "materials", "lights"]
        facet_binds = ["frame", "faces", "clip", "tri_flags", "visibility", "pieces", "counters", "clip_list"]
        if p.mode != "flat":
            facet_binds.append("tri_shade")
        if self.screen:
            facet_binds.append("fan_shade")
        if p.mode == "flat":
            facet_binds += ["shade_positions", "materials", "lights", "facet_colors"]
        shade_binds = ["frame", "tri_flags", "visibility", "color_out"]
        if self.screen:
            shade_binds.append("fan_shade")
        shade_binds += {
            "flat": ["facet_colors"],
            "gouraud": ["tri_shade", "faces", "colors"],
            "phong": ["tri_shade", "faces", "shade_positions", "normals", "materials", "lights"],
        }[p.mode]
        self._pass_binds = {
            "vertex": vertex_binds,
            "facet": facet_binds,
            "clip": facet_binds,
            "setup": ["counters"],
            "raster_large": ["frame", "visibility", "pieces", "counters"],
            "shade": shade_binds,
        }
        shaders = {
            "vertex": "passes/vertex.comp",
            "facet": "passes/facet.comp",
            "clip": "passes/facet.comp",
            "setup": "passes/setup.comp",
            "raster_large": "passes/raster_large.comp",
            "shade": f"shade/{p.mode}.comp",
        }
        push = {"facet": L.PUSH.itemsize, "clip": L.PUSH.itemsize, "raster_large": L.PUSH.itemsize,
                "shade": L.PUSH.itemsize}
        # a variant reads only what its defines let it read
        available = set(self.buffers) | {"color_out", "pieces", "fan_shade"}
        self._pass_binds = {k: [n for n in v if n in available] for k, v in self._pass_binds.items()}
        self.passes = {}
        for name, shader in shaders.items():
            kinds = {B[k]: ("uniform" if k == "frame" else "storage") for k in self._pass_binds[name]}
            if self.color_image and "color_out" in self._pass_binds[name]:
                kinds[B["color_out"]] = "image"
            cp = ComputePass(ctx, shader, bindings=kinds, defines=dict(defines, CLIP_PASS=int(name == "clip")),
                             push_size=push.get(name, 0),
                             spec=spec if name in ("vertex", "facet", "clip", "shade") else None, name=name)
            self.passes[name] = cp
            self._owned.append(cp)
        self._bind_all()
        if p.raster == "scanline":
            from .scanline import ScanlinePath  # the classic incremental span form replaces the shade pass

            self.scanline = ScanlinePath(self)
            self._owned.append(self.scanline)
        self._record()

    def _sized_lists(self):
        """(Re)allocate the piece list and fan table at their current capacities."""
        b = self.buffers
        for key in ("pieces", "fan_shade"):
            old = b.pop(key, None)
            if old is not None:
                self._owned.remove(old)
                old.destroy()
        b["pieces"] = self._buffer(self.piece_capacity * L.PIECE.itemsize, name="pieces")
        if self.screen:
            real4 = 4 * (8 if self.prep.precision == "fp64" else 4)
            b["fan_shade"] = self._buffer(max(self.fan_capacity, 1) * 3 * real4, name="fan_shade")

    def _bind_all(self):
        B = L.BINDINGS
        res = dict(self.buffers, color_out=self.image if self.color_image else self.readback)
        for name, cp in self.passes.items():
            cp.bind({B[k]: res[k] for k in self._pass_binds[name]})

    def _record(self):
        for rec in getattr(self, "recordings", []):
            rec.destroy()
        self.recordings = []
        b, P = self.buffers, self.passes
        for band, (y0, rows) in enumerate(self.bands):
            rec = Recording(self.ctx, self.pool)
            self._owned.append(rec)
            push = np.array([(y0, rows, self.piece_capacity, self.fan_capacity, self.clip_capacity)],
                            L.PUSH).tobytes()
            rec.begin()
            if self.color_image:
                rec.image_for_shaders(self.image)
            rec.mark("start")
            rec.fill(b["visibility"], 0xFFFFFFFF)
            rec.fill(b["counters"], 0)
            rec.barrier()
            rec.mark("clear")
            if band == 0:
                rec.dispatch(P["vertex"], _groups_1d(self.n_vertices))
                rec.barrier()
                rec.mark("vertex")
            rec.dispatch(P["facet"], _groups_1d(self.n_faces), push)
            rec.barrier()
            rec.mark("facet")
            rec.dispatch(P["setup"], (1, 1, 1))
            rec.barrier()
            rec.dispatch_indirect(P["clip"], b["counters"], L.COUNTERS_CLIP_DISPATCH_OFFSET, push)
            rec.barrier()
            rec.dispatch(P["setup"], (1, 1, 1))
            rec.barrier()
            rec.dispatch_indirect(P["raster_large"], b["counters"], L.COUNTERS_DISPATCH_OFFSET, push)
            rec.barrier()
            rec.mark("raster")
            W = self.prep.width
            if self.prep.raster == "scanline":
                self.scanline.record(rec, push, rows)
            else:
                rec.dispatch(P["shade"], (-(-W // 8), -(-rows // 8), 1), push)
            if self.color_image:
                rec.image_for_copy(self.image)
                rec.mark("shade")
                rec.copy_image_to_buffer(self.image, self.readback, rows)
                rec.barrier()
                rec.mark("copy")
            else:
                rec.barrier()
                rec.mark("shade")
            rec.end()
            self.recordings.append(rec)

    # -- running -------------------------------------------------------------

    def run_band(self, band: int, rgba_out=None, keys_out=None):
        """Render one band; returns (y0, color (rows, W, 3) float32 copy, keys (rows, W) uint64 copy, ms).

        With ``rgba_out`` (rows, W, 4) float32 and ``keys_out`` (rows, W) uint64
        the mapped buffers are copied straight into them (one copy, no
        intermediate array) and views of them are returned.
        """
        y0, rows = self.bands[band]
        W = self.prep.width
        for _attempt in range(8):
            rec = self.recordings[band]
            if band > 0:
                # the vertex pass runs in band 0 only; later bands reuse its output
                pass
            rec.submit()
            counters = self.buffers["counters"].array(L.COUNTERS, 1)[0]
            overflow = int(counters["overflow"])
            if not overflow:
                break
            pieces = int(counters["pieces_pairs"]) >> L.PAIR_BITS
            self.piece_capacity = max(self.piece_capacity, int(pieces * 1.25) + 16)
            self.fan_capacity = max(self.fan_capacity, int(counters["fan_count"] * 1.25) + 16)
            if overflow & 4:
                self.clip_capacity = max(self.clip_capacity, int(counters["clip_count"] * 1.25) + 16)
                old = self.buffers.pop("clip_list")
                self._owned.remove(old)
                old.destroy()
                self.buffers["clip_list"] = self._buffer(4 * self.clip_capacity, name="clip_list")
            self._sized_lists()
            self._bind_all()
            self._record()
            if band > 0:
                self.recordings[0].submit()  # the vertex pass output is needed again
        else:
            raise DeviceError("piece list kept overflowing")
        ms = rec.timings()
        # one copy of the mapped buffer; the (rows, W, 3) colours are a view of it
        rgba = self.readback.array(np.float32, rows * W * 4).reshape(rows, W, 4)
        vis = self.buffers["visibility"].array(np.uint64, rows * W).reshape(rows, W)
        if rgba_out is None:
            rgba_out, keys_out = rgba.copy(), vis.copy()
        else:
            np.copyto(rgba_out, rgba)
            np.copyto(keys_out, vis)
        return y0, rgba_out[:, :, :3], keys_out, ms

    def triangle_ids(self, keys: np.ndarray) -> np.ndarray:
        """Global face id per pixel from visibility keys; -1 for background."""
        # the empty key's triangle field (0x3FFFFFFF) is past every real
        # triangle: clipped to one past the last, it finds the -1 appended there
        table = np.append(self.face_ids, -1)
        local = ((keys & np.uint64(0xFFFFFFFF)) >> np.uint64(2)).astype(np.int64)
        np.minimum(local, len(self.face_ids), out=local)
        return table[local]

    def destroy(self):
        for obj in reversed(self._owned):
            obj.destroy()
        self._owned = []


class Renderer:
    """Owns the Vulkan context; renders Scenes (or Prepared scenes) to Frames.

    ``device``: a substring of the Vulkan device name (default lavapipe, or
    ``POLYSHADE_DEVICE``). ``validation``: enable the Khronos validation layer
    and raise its messages at the end of each render (default
    ``POLYSHADE_VALIDATION=1``). Recent scenes keep their buffers, pipelines
    and recorded command buffers, so rendering a scene again costs only the
    submit and the readback.
    """

    def __init__(self, device: str | None = None, validation: bool | None = None, keep_scenes: int = 4):
        self.ctx = Context(device, validation)
        self.pool = CommandPool(self.ctx)
        self._scenes: OrderedDict = OrderedDict()
        self._keep = keep_scenes
        self._closed = False

    @property
    def device_name(self) -> str:
        return self.ctx.info.name

    def _prepared(self, scene, overrides) -> Prepared:
        from .prepare import prepare

        if isinstance(scene, Prepared):
            if overrides:
                import dataclasses

                bad = set(overrides) - set(PREPARED_OVERRIDES)
                if bad:
                    raise InputError(f"{', '.join(sorted(bad))}: cannot override on a Prepared scene")
                scene = dataclasses.replace(scene, **overrides)
            return scene
        if overrides:
            scene = scene.replace(**overrides)
        return prepare(scene)

    def _gpu_scene(self, scene, overrides, max_band_rows=None) -> GpuScene:
        overrides = dict(overrides)
        specialize = overrides.pop("specialize", True)
        color_target = overrides.pop("color_target", "buffer")
        key = (id(scene) if isinstance(scene, Prepared) else repr(scene), tuple(sorted(overrides.items())),
               max_band_rows, specialize, color_target)
        gs = self._scenes.get(key)
        if gs is not None:
            self._scenes.move_to_end(key)
            return gs
        prep = self._prepared(scene, overrides)
        if prep.backend == "graphics":
            from .graphics import GraphicsScene  # lavapipe's own vertex + fragment pipeline

            gs = GraphicsScene(self.ctx, self.pool, prep, max_band_rows)
        else:
            gs = GpuScene(self.ctx, self.pool, prep, max_band_rows, specialize=specialize, color_target=color_target)
        gs._keep_alive = scene  # an id() key must not be reused while cached
        self._scenes[key] = gs
        while len(self._scenes) > self._keep:
            _, old = self._scenes.popitem(last=False)
            old.destroy()
        return gs

    def render_bands(self, scene, *, max_band_rows: int | None = None, **overrides):
        """Yield ``(y0, Frame)`` band by band, top to bottom, without assembling the image.

        Each band's Frame holds only its rows; for images far larger than
        memory should hold at once.
        """
        overrides = {k: v for k, v in overrides.items() if v is not None}
        gs = self._gpu_scene(scene, overrides, max_band_rows)
        for band in range(len(gs.bands)):
            t0 = time.perf_counter()
            y0, color, keys, ms = gs.run_band(band)
            self.ctx.check_validation()
            yield y0, Frame(color=color, visibility=gs.triangle_ids(keys), srgb=gs.prep.srgb, timings=ms,
                            wall_ms=1e3 * (time.perf_counter() - t0))

    def render(self, scene, mode: str | None = None, **overrides) -> Frame:
        """Render ``scene`` (a Scene or Prepared); keyword overrides as on the command line.

        Overrides: mode, interpolation, precision, raster, backend, width,
        height (Scenes only for width and height). ``specialize=False``
        renders with the general pipeline (every term, light counts read per
        frame, every buffer), the baseline the specialized variant is
        measured and checked against. ``color_target="image"`` has the shade
        pass write a storage image that is then copied to the readback
        buffer, instead of writing that buffer directly.
        """
        t0 = time.perf_counter()
        overrides = {k: v for k, v in dict(overrides, mode=mode).items() if v is not None}
        wanted = overrides.get("mode") or (scene.mode if isinstance(scene, Prepared) else scene.render.mode)
        if wanted == "auto":
            if isinstance(scene, Prepared):
                raise InputError("mode auto: needs a Scene (it may change the tessellation), not a Prepared")
            from . import auto

            scene = scene.replace(**overrides)
            choice = auto.choose(self, scene)
            frame = self.render(auto.apply(scene, choice))
            frame.auto = choice
            return frame
        gs = self._gpu_scene(scene, overrides)
        H, W = gs.prep.height, gs.prep.width
        timings: dict = {}
        if len(gs.bands) == 1:
            _, color, keys, timings = gs.run_band(0)
            self.ctx.check_validation()
            return Frame(color=color, keys=keys, to_ids=gs.triangle_ids, srgb=gs.prep.srgb, timings=timings,
                         wall_ms=1e3 * (time.perf_counter() - t0))
        # bands: each copied once, straight into the whole image; the
        # visibility is made from the keys only if asked for
        rgba = np.empty((H, W, 4), np.float32)
        keys = np.empty((H, W), np.uint64)
        for band, (y0, rows) in enumerate(gs.bands):
            if isinstance(gs, GpuScene):
                _, _, _, ms = gs.run_band(band, rgba[y0 : y0 + rows], keys[y0 : y0 + rows])
            else:
                _, c, k, ms = gs.run_band(band)
                rgba[y0 : y0 + rows, :, :3] = c
                keys[y0 : y0 + rows] = k
            for name, t in ms.items():
                timings[name] = timings.get(name, 0.0) + t
        self.ctx.check_validation()
        return Frame(color=rgba[:, :, :3], keys=keys, to_ids=gs.triangle_ids, srgb=gs.prep.srgb, timings=timings,
                     wall_ms=1e3 * (time.perf_counter() - t0), bands=len(gs.bands))

    def close(self):
        if self._closed:
            return
        self._closed = True
        for gs in reversed(list(self._scenes.values())):
            gs.destroy()
        self._scenes.clear()
        self.pool.destroy()
        self.ctx.close()

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()
