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

from polyshade.gpu import layouts as L
from polyshade.render.chunks import split
from polyshade.gpu.commands import CommandPool, Recording
from polyshade.gpu.context import Context
from polyshade.errors import DeviceError, InputError
from polyshade.render.frame import Frame, quantize_thresholds
from polyshade.gpu.memory import INDIRECT, STORAGE, UNIFORM, Buffer, StorageImage
from polyshade.gpu.pipeline import ComputePass
from polyshade.render.plan import FAN_CAPACITY, make_plan, piece_capacity
from polyshade.scene.prepared import Prepared

PRECISION_BITS = {"fp16": 16, "fp32": 32, "fp64": 64}
PREPARED_OVERRIDES = ("mode", "interpolation", "precision", "raster", "backend")
GROUP = 64  # lanes per workgroup of the vertex and facet passes
SHADE_GROUP = (8, 8)  # lanes per workgroup of the shade passes (x, y)


def _groups_1d(n: int) -> tuple[int, int]:
    """A 2D grid of 64-lane groups covering n lanes within 65,535 per dimension."""
    groups = max(1, -(-n // GROUP))
    gx = min(groups, 65535)
    return gx, -(-groups // gx)


class _Chunk:
    """One run of the scene's faces with its own buffers (polyshade.render.chunks)."""

    def __init__(self, first: int, n_faces: int, n_vertices: int):
        self.first, self.n_faces, self.n_vertices = first, n_faces, n_vertices
        self.buffers: dict = {}
        self.piece_capacity = self.fan_capacity = self.clip_capacity = 0

    def name(self, buffer: str) -> str:
        """A buffer's debug name: the first chunk's plain, the others' with their first face."""
        return f"{buffer}[{self.first}]" if self.first else buffer


class GpuScene:
    """Buffers, passes and recordings for one prepared scene (one mode, one size)."""

    def __init__(self, ctx, pool, prep: Prepared, max_band_rows: int | None = None, specialize: bool = True,
                 color_target: str = "buffer", max_chunk_faces: int | None = None, output: str = "float",
                 shade_run: int | None = None):
        self.ctx, self.pool, self.prep = ctx, pool, prep
        self.specialize = specialize
        if output not in ("float", "rgba8"):
            raise InputError(f"output {output!r}: one of float, rgba8")
        # "rgba8": the shade pass writes the 8-bit image, packed, and only it is read back
        self.rgba8 = output == "rgba8"
        # "buffer": shade passes write the mapped readback buffer; "image": a
        # storage image, copied to it (the scanline path writes an image)
        self.color_image = color_target == "image" or prep.raster == "scanline"
        if self.rgba8 and self.color_image:
            raise InputError("output rgba8: the shade pass packs the 8-bit image itself; not with color_target "
                             "image or raster scanline")
        self._owned: list = []
        try:
            self._build(max_band_rows, max_chunk_faces, shade_run)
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

    def _build(self, max_band_rows, max_chunk_faces, shade_run):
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
        # ... and chunks of faces, for the same reason (polyshade.render.chunks)
        # 8-bit output: linear codes are computed in float64 where the device has it; the sRGB
        # curve (and linear codes without float64) needs the table of thresholds
        self.quantize_table = self.rgba8 and (bool(p.srgb) or not ctx.info.float64)
        parts = split(p, limit, max_chunk_faces)
        self.plan = make_plan(p, band_rows=rows, specialize=self.specialize, color_image=self.color_image,
                              rgba8=self.rgba8, quantize_table=self.quantize_table, parts=parts)
        self.bands = [(y0, min(rows, H - y0)) for y0 in range(0, H, rows)]
        if shade_run is not None:
            if shade_run not in (1, 2, 4, 8, 16):
                raise InputError(f"shade_run {shade_run!r}: one of 1, 2, 4, 8, 16")
            self.plan.shade_run = shade_run
        if len(self.plan.chunks) > 1 and p.raster == "scanline":
            raise InputError(f"raster scanline: {nf} triangles need {len(self.plan.chunks)} chunks of buffers; "
                             f"the scanline path draws at most {self.plan.chunks[0]['faces']} (use raster "
                             f"barycentric)")
        self.face_ids = np.asarray(p.face_ids, np.int64)

        # --- shared by every chunk: materials, lights, visibility, colour out
        need = self.plan.buffers
        shared = {}
        shared["materials"] = self._upload(L.material_rows(p, real), "materials")
        if "lights" in need:
            shared["lights"] = self._upload(L.light_rows(p, real), "lights")
        shared["visibility"] = self._buffer(need["visibility"], name="visibility")
        if self.quantize_table:
            shared["quantize"] = self._upload(quantize_thresholds(p.srgb), "quantize")
        self.readback = self._buffer(need["readback"], name="readback")
        self.image = None
        if self.color_image:
            self.image = StorageImage(ctx, W, rows, "color")
            self._owned.append(self.image)
        self.shared = shared
        self.screen = bool(self.plan.defines["SCREEN_INTERPOLATION"])

        # --- per chunk: its faces, vertices and work buffers, uploaded once
        # (positions relative to the eye: precision is spent near the camera,
        # and moving scene and camera together changes nothing)
        self.chunks = []
        for i, ((first, sub), info) in enumerate(zip(parts, self.plan.chunks)):
            self.chunks.append(self._make_chunk(sub, first, info["buffers"], background=i == 0))
        # the buffers of a one-chunk scene by name (the scanline path and tests read them)
        self.buffers = dict(shared, **self.chunks[0].buffers)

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
        shade_binds = ["frame", "tri_flags", "visibility", "color_out", "quantize"]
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
        available = set(self.buffers) | {"color_out"}
        self._pass_binds = {k: [n for n in v if n in available] for k, v in self._pass_binds.items()}
        self.passes = {}
        for name, shader in shaders.items():
            kinds = {B[k]: ("uniform" if k == "frame" else "storage") for k in self._pass_binds[name]}
            if self.color_image and "color_out" in self._pass_binds[name]:
                kinds[B["color_out"]] = "image"
            variant = dict(defines, CLIP_PASS=int(name == "clip"))
            if name == "shade":
                variant.update(COLOR_RGBA8=int(self.rgba8), SRGB_OUTPUT=int(self.rgba8 and bool(p.srgb)),
                               QUANTIZE_TABLE=int(self.quantize_table),
                               SHADE_GROUP_X=SHADE_GROUP[0], SHADE_GROUP_Y=SHADE_GROUP[1], SHADE_RUN=self.plan.shade_run)
            cp = ComputePass(ctx, shader, bindings=kinds, defines=variant,
                             push_size=push.get(name, 0),
                             spec=spec if name in ("vertex", "facet", "clip", "shade") else None, name=name,
                             sets=len(self.chunks))
            self.passes[name] = cp
            self._owned.append(cp)
        self._bind_all()
        if p.raster == "scanline":
            from polyshade.render.scanline import ScanlinePath  # the classic incremental span form replaces the shade pass

            self.scanline = ScanlinePath(self)
            self._owned.append(self.scanline)
        self._record()

    def _make_chunk(self, sub: Prepared, first: int, need: dict, background: bool) -> "_Chunk":
        p = self.prep
        real = np.float64 if p.precision == "fp64" else np.float32
        nv, nf = len(sub.positions), len(sub.faces)
        pos = np.zeros((max(nv, 1), 4), np.float64)
        pos[:nv, :3] = sub.positions - p.eye
        pos[:nv, 3] = sub.vertex_object
        faces = np.zeros((max(nf, 1), 4), np.uint32)
        if nf:
            faces[:nf, :3] = sub.faces
            faces[:nf, 3] = sub.face_object.astype(np.uint32) | (p.two_sided[sub.face_object].astype(np.uint32) << 31)

        frame = np.zeros(1, L.FRAME)
        R4 = np.eye(4)
        R4[:3, :3] = p.view[:3, :3]
        frame["clip_from_eye_columns"][0] = (p.projection @ R4).T
        frame["view_vector"][0] = [*p.view_vector, 1.0 if p.orthographic else 0.0]
        frame["ambient"][0, :3] = p.ambient
        frame["background"][0, :3] = p.background
        frame["size"][0] = [p.width, p.height, nf, nv]
        frame["lights"][0] = [len(p.dir_to_light), len(p.point_position), first, int(background)]

        ch = _Chunk(first, nf, nv)
        b = ch.buffers
        # only the buffers the plan names are made (plan.py decides, for
        # `polyshade plan` to report exactly what a render uploads)
        b["frame"] = self._upload(frame, ch.name("frame"), (UNIFORM,))
        b["faces"] = self._upload(faces, ch.name("faces"))
        b["positions"] = self._upload(pos, ch.name("positions"))
        b["clip"] = self._buffer(max(nv, 1) * 32, name=ch.name("clip"))
        if "shade_positions" in need:
            b["shade_positions"] = self._upload(pos.astype(real), ch.name("shade_positions"))
        elif self.plan.defines["LIT"]:
            b["shade_positions"] = b["positions"]  # fp64: the float64 positions serve shading as they are
        if "normals" in need:
            nrm = np.zeros((max(nv, 1), 4), real)
            nrm[:nv, :3] = sub.normals
            b["normals"] = self._upload(nrm, ch.name("normals"))
        for name in ("colors", "tri_shade", "tri_flags", "facet_colors"):
            if name in need:
                b[name] = self._buffer(need[name], name=ch.name(name))
        b["counters"] = self._buffer(L.COUNTERS.itemsize, (INDIRECT,), name=ch.name("counters"))
        ch.overflow = b["counters"].array(np.uint32, 1, L.COUNTERS.fields["overflow"][1])
        ch.piece_capacity = piece_capacity(nf)
        ch.fan_capacity = FAN_CAPACITY if self.screen else 0
        ch.clip_capacity = need["clip_list"] // 4
        b["clip_list"] = self._buffer(need["clip_list"], name=ch.name("clip_list"))
        self._sized_lists(ch)
        return ch

    def _replace(self, ch, key, size):
        old = ch.buffers.pop(key, None)
        if old is not None:
            self._owned.remove(old)
            old.destroy()
        ch.buffers[key] = self._buffer(size, name=ch.name(key))

    def _sized_lists(self, ch):
        """(Re)allocate a chunk's piece list and fan table at their current capacities."""
        self._replace(ch, "pieces", ch.piece_capacity * L.PIECE.itemsize)
        if self.screen:
            real4 = 4 * (8 if self.prep.precision == "fp64" else 4)
            self._replace(ch, "fan_shade", max(ch.fan_capacity, 1) * 3 * real4)

    def _bind_all(self):
        B = L.BINDINGS
        for i, ch in enumerate(self.chunks):
            res = dict(self.shared, **ch.buffers, color_out=self.image if self.color_image else self.readback)
            for name, cp in self.passes.items():
                cp.bind({B[k]: res[k] for k in self._pass_binds[name]}, i)
        self.buffers = dict(self.shared, **self.chunks[0].buffers)

    def _push(self, ch, y0, rows) -> bytes:
        return np.array([(y0, rows, ch.piece_capacity, ch.fan_capacity, ch.clip_capacity)], L.PUSH).tobytes()

    def _record(self):
        for rec in getattr(self, "recordings", []):
            self._owned.remove(rec)
            rec.destroy()
        self.recordings = []
        P = self.passes
        chunks = list(enumerate(self.chunks))
        for band, (y0, rows) in enumerate(self.bands):
            rec = Recording(self.ctx, self.pool)
            self._owned.append(rec)
            push = [self._push(ch, y0, rows) for ch in self.chunks]
            rec.begin()
            if self.color_image:
                rec.image_for_shaders(self.image)
            rec.mark("start")
            rec.fill(self.shared["visibility"], 0xFFFFFFFF)
            for _, ch in chunks:
                rec.fill(ch.buffers["counters"], 0)
            rec.barrier()
            rec.mark("clear")
            # stage by stage over the chunks: one barrier per stage, and each
            # stage's timestamp covers every chunk
            if band == 0:
                for i, ch in chunks:
                    rec.dispatch(P["vertex"], _groups_1d(ch.n_vertices), set_index=i)
                rec.barrier()
                rec.mark("vertex")
            for i, ch in chunks:
                rec.dispatch(P["facet"], _groups_1d(ch.n_faces), push[i], set_index=i)
            rec.barrier()
            rec.mark("facet")
            for i, ch in chunks:
                rec.dispatch(P["setup"], (1, 1, 1), set_index=i)
            rec.barrier()
            for i, ch in chunks:
                rec.dispatch_indirect(P["clip"], ch.buffers["counters"], L.COUNTERS_CLIP_DISPATCH_OFFSET, push[i],
                                      set_index=i)
            rec.barrier()
            for i, ch in chunks:
                rec.dispatch(P["setup"], (1, 1, 1), set_index=i)
            rec.barrier()
            for i, ch in chunks:
                rec.dispatch_indirect(P["raster_large"], ch.buffers["counters"], L.COUNTERS_DISPATCH_OFFSET, push[i],
                                      set_index=i)
            rec.barrier()
            rec.mark("raster")
            W = self.prep.width
            if self.prep.raster == "scanline":
                self.scanline.record(rec, push[0], rows)
            else:
                # every chunk's shade pass colours its own pixels (the first, the background too)
                run = self.plan.shade_run  # pixels a lane (glsl/shade/run.glsl)
                groups = (-(-W // (SHADE_GROUP[0] * run)), -(-rows // SHADE_GROUP[1]), 1)
                for i, ch in chunks:
                    rec.dispatch(P["shade"], groups, push[i], set_index=i)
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

    def _grow_lists(self) -> bool:
        """After a submit: grow every list that overflowed; True if any did (then render again)."""
        grown = False
        for ch in self.chunks:
            if not ch.overflow[0]:  # a view of the counters' overflow word, made once
                continue
            counters = ch.buffers["counters"].array(L.COUNTERS, 1)[0]
            overflow = int(counters["overflow"])
            grown = True
            pieces = int(counters["pieces_pairs"]) >> L.PAIR_BITS
            ch.piece_capacity = max(ch.piece_capacity, int(pieces * 1.25) + 16)
            ch.fan_capacity = max(ch.fan_capacity, int(counters["fan_count"] * 1.25) + 16)
            if overflow & 4:
                ch.clip_capacity = max(ch.clip_capacity, int(counters["clip_count"] * 1.25) + 16)
                self._replace(ch, "clip_list", 4 * ch.clip_capacity)
            self._sized_lists(ch)
        if grown:
            self._bind_all()
            self._record()
        return grown

    def run_band(self, band: int, rgba_out=None, keys_out=None):
        """Render one band; returns (y0, color (rows, W, 3) float32 copy, keys (rows, W) uint64 copy, ms).

        With ``rgba_out`` (rows, W, 4) float32 and ``keys_out`` (rows, W) uint64
        the mapped buffers are copied straight into them (one copy, no
        intermediate array) and views of them are returned.
        """
        y0, rows = self.bands[band]
        W = self.prep.width
        self.submit_ms = 0.0
        for _attempt in range(8):
            rec = self.recordings[band]
            rec.submit()
            self.submit_ms += rec.submit_ms
            if not self._grow_lists():
                break
            if band > 0:
                self.recordings[0].submit()  # the vertex pass (band 0 only) runs again for the new buffers
        else:
            raise DeviceError("piece list kept overflowing")
        ms = rec.timings()
        t0 = time.perf_counter()
        if self.rgba8:
            # the packed 8-bit image alone: one copy of 4 bytes a pixel
            rgba8 = self.readback.array(np.uint8, rows * W * 4).reshape(rows, W, 4)
            if rgba_out is None:
                rgba_out = rgba8.copy()
            else:
                np.copyto(rgba_out, rgba8)
            self.copy_ms = 1e3 * (time.perf_counter() - t0)
            return y0, rgba_out[:, :, :3], None, ms
        # one copy of the mapped buffer; the (rows, W, 3) colours are a view of it
        rgba = self.readback.array(np.float32, rows * W * 4).reshape(rows, W, 4)
        vis = self.shared["visibility"].array(np.uint64, rows * W).reshape(rows, W)
        if rgba_out is None:
            rgba_out, keys_out = rgba.copy(), vis.copy()
        else:
            np.copyto(rgba_out, rgba)
            np.copyto(keys_out, vis)
        self.copy_ms = 1e3 * (time.perf_counter() - t0)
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
        from polyshade.scene.prepare import prepare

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
        max_chunk_faces = overrides.pop("max_chunk_faces", None)
        output = overrides.pop("output", "float")
        shade_run = overrides.pop("shade_run", None)
        key = (id(scene) if isinstance(scene, Prepared) else repr(scene), tuple(sorted(overrides.items())),
               max_band_rows, specialize, color_target, max_chunk_faces, output, shade_run)
        gs = self._scenes.get(key)
        if gs is not None:
            self._scenes.move_to_end(key)
            return gs
        prep = self._prepared(scene, overrides)
        if prep.backend == "graphics":
            if output != "float":
                raise InputError(f"output {output}: the compute backend only")
            from polyshade.render.graphics import GraphicsScene  # lavapipe's own vertex + fragment pipeline

            gs = GraphicsScene(self.ctx, self.pool, prep, max_band_rows)
        else:
            gs = GpuScene(self.ctx, self.pool, prep, max_band_rows, specialize=specialize, color_target=color_target,
                          max_chunk_faces=max_chunk_faces, output=output, shade_run=shade_run)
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
            wall_ms = 1e3 * (time.perf_counter() - t0)
            if getattr(gs, "rgba8", False):  # the band's 8-bit image only
                yield y0, Frame(color=None, image=color, srgb=gs.prep.srgb, timings=ms, wall_ms=wall_ms)
            else:
                yield y0, Frame(color=color, visibility=gs.triangle_ids(keys), srgb=gs.prep.srgb, timings=ms,
                                wall_ms=wall_ms)

    def render(self, scene, mode: str | None = None, **overrides) -> Frame:
        """Render ``scene`` (a Scene or Prepared); keyword overrides as on the command line.

        Overrides: mode, interpolation, precision, raster, backend, width,
        height (Scenes only for width and height). ``specialize=False``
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
        """
        t0 = time.perf_counter()
        overrides = {k: v for k, v in dict(overrides, mode=mode).items() if v is not None}
        wanted = overrides.get("mode") or (scene.mode if isinstance(scene, Prepared) else scene.render.mode)
        if wanted == "auto":
            if isinstance(scene, Prepared):
                raise InputError("mode auto: needs a Scene (it may change the tessellation), not a Prepared")
            from polyshade.science import auto

            scene = scene.replace(**overrides)
            choice = auto.choose(self, scene)
            frame = self.render(auto.apply(scene, choice))
            frame.auto = choice
            return frame
        max_band_rows = overrides.pop("max_band_rows", None)
        gs = self._gpu_scene(scene, overrides, max_band_rows)
        H, W = gs.prep.height, gs.prep.width
        chunks = len(getattr(gs, "chunks", [0]))
        rgba8 = getattr(gs, "rgba8", False)
        compute = isinstance(gs, GpuScene)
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
                if compute:
                    _, _, _, ms = gs.run_band(band, rgba[y0 : y0 + rows], None if rgba8 else keys[y0 : y0 + rows])
                else:
                    _, c, k, ms = gs.run_band(band)
                    rgba[y0 : y0 + rows, :, :3] = c
                    keys[y0 : y0 + rows] = k
                submit_ms += gs.submit_ms
                copy_ms += gs.copy_ms
                for name, t in ms.items():
                    timings[name] = timings.get(name, 0.0) + t
            color = rgba[:, :, :3]
        self.ctx.check_validation()
        wall_ms = 1e3 * (time.perf_counter() - t0)
        common = dict(srgb=gs.prep.srgb, timings=timings, wall_ms=wall_ms, bands=len(gs.bands), chunks=chunks)
        if rgba8:
            frame = Frame(color=None, image=color, **common)
        else:
            frame = Frame(color=color, keys=keys, to_ids=gs.triangle_ids, **common)
        # host time from submit to fence, and copying out of the mapped buffers
        frame.submit_ms, frame.readback_ms = submit_ms, copy_ms
        return frame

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
