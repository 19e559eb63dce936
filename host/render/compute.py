"""The compute backend: polyshade's own passes for one prepared scene (the Backend protocol).

    clear -> vertex -> facet (+ small-triangle raster) -> setup -> raster_large
          [-> payload] -> shade/<mode> -> copy to the readback buffer

recorded once per scene and resubmitted. Which buffers exist and which
pass binds what come from the scene plan (polyshade.render.plan) and the
mode table (polyshade.shading.modes); the shaders are compiled with the
scene's lighting model. Images whose visibility buffer would pass the
storage-buffer limit are rendered in horizontal bands, meshes whose buffers
would pass it in chunks of faces.
"""

from __future__ import annotations

import time

import numpy as np

from polyshade.errors import DeviceError, InputError
from polyshade.gpu import layouts as L
from polyshade.gpu.commands import Recording, groups_1d
from polyshade.gpu.memory import INDIRECT, STORAGE, TEXEL, UNIFORM, Buffer, StorageImage
from polyshade.gpu.pipeline import ComputePass
from polyshade.gpu.shaders import compile_many
from polyshade.render import tiles
from polyshade.render.backend import UPLOADED
from polyshade.render.chunks import grown, split
from polyshade.render.frame import quantize_thresholds
from polyshade.render.plan import FAN_CAPACITY, make_plan, piece_capacity, plane_buffers, short_run_for
from polyshade.render.uniform_rows import uniform_rows_defines
from polyshade.scene.prepared import Prepared
from polyshade.shading.modes import MODES

SHADE_GROUP = (8, 8)  # lanes per workgroup of the shade passes (x, y)
# exclusive blocks: the count pass runs where the large pieces average at least this many 8x8
# blocks (glsl/passes/setup.comp, its default there too)
COUNT_MIN_BLOCKS = 64
# the share of the shade tiles showing a triangle above which the shade pass runs over every tile
# (glsl/shade/occupancy.comp): a tile listed costs its flag's stores and two small passes, and
# saves the shading of its background pixels where the mesh leaves them (docs/benchmarks.md
# "Shade tiles"); a scene that fills its image has nothing to save
SHADE_TILES_MAX_SHOWN = 0.5
# the passes of the mode's shade shader (over every tile, over the listed ones, the background of
# the others), and the occupancy shader's, which list the tiles
SHADE_VARIANTS = ("shade", "shade_listed", "background")
OCCUPANCY_PASSES = ("occupancy_list", "occupancy_setup")
# the rasterizing passes, which flag the shade tiles where they may draw (MARK_SHADE_TILES) in the
# recordings with the list, and their shaders
MARKING_PASSES = {"draw": "passes/facet.comp", "clip": "passes/facet.comp",
                  "raster_large": "passes/raster_large.comp", "raster_atomic": "passes/raster_large.comp"}


# What the shade pass gathers per triangle or vertex, read as uniform texel
# buffers where the device allows (ComputeBackend._texel_reads_fit): Vulkan
# format of the view, bytes a texel. glsl/shade/common.glsl declares them.
TEXEL_READ = {
    "faces": ("VK_FORMAT_R32G32B32A32_UINT", 16),
    "tri_flags": ("VK_FORMAT_R32_UINT", 4),
    "tri_shade": ("VK_FORMAT_R32G32B32A32_SFLOAT", 16),
    "shade_positions": ("VK_FORMAT_R32G32B32A32_SFLOAT", 16),
    "normals": ("VK_FORMAT_R32G32B32A32_SFLOAT", 16),
    "colors": ("VK_FORMAT_R32G32B32A32_SFLOAT", 16),
    "facet_colors": ("VK_FORMAT_R32G32B32A32_SFLOAT", 16),
    "visibility": ("VK_FORMAT_R32G32_UINT", 8),
    # the per-triangle payload (glsl/passes/payload.comp), where the plan has one
    "tri_points": ("VK_FORMAT_R32G32B32A32_SFLOAT", 16),
    "tri_normals": ("VK_FORMAT_R32G32B32A32_SFLOAT", 16),
    "tri_colors": ("VK_FORMAT_R32G32B32A32_SFLOAT", 16),
    # interpolants = "planes": the planes' rows (glsl/shade/plane_rows.glsl)
    "tri_planes0": ("VK_FORMAT_R32G32B32A32_SFLOAT", 16),
    "tri_planes1": ("VK_FORMAT_R32G32B32A32_SFLOAT", 16),
    "tri_planes2": ("VK_FORMAT_R32G32B32A32_SFLOAT", 16),
}

# What the facet and clip passes gather per triangle, read as uniform texel
# buffers where the device allows (ComputeScene._facet_texel_reads_fit):
# bytes a texel. The clip positions are float64: two RGBA32UI texels each
# (glsl/passes/facet.comp FACET_TEXEL_READS).
FACET_TEXEL_READ = {"faces": 16, "clip": 16, "shade_positions": 16, "snapped_vertices": 8}
# the vertex pass's texel reads (glsl/passes/vertex.comp VERTEX_TEXEL_READS): bytes a texel
VERTEX_TEXEL_READ = {"positions": 16, "normals": 16}
# the most large-triangle pieces one face can make: up to three fan triangles from the near/far
# clip, each cut into up to five by the guard band (glsl/passes/facet.comp emit_fan_triangle)
MAX_PIECES_A_FACE = 15


class _Chunk:
    """One run of the scene's faces with its own buffers (polyshade.render.chunks)."""

    def __init__(self, first: int, n_faces: int, n_vertices: int):
        self.first, self.n_faces, self.n_vertices = first, n_faces, n_vertices
        self.buffers: dict = {}
        self.piece_capacity = self.fan_capacity = self.clip_capacity = 0
        # views of words of the counters buffer, made once (_make_chunk): read after every frame
        self.overflow = self.clip_count = self.pieces_pairs = None

    def name(self, buffer: str) -> str:
        """A buffer's debug name: the first chunk's plain, the others' with their first face."""
        return f"{buffer}[{self.first}]" if self.first else buffer


class ComputeScene:
    """Buffers, passes and recordings for one prepared scene (one mode, one size): a Backend."""

    submit_ms = copy_ms = 0.0  # of the last band run

    def __init__(self, ctx, pool, prep: Prepared, max_band_rows: int | None = None, specialize: bool = True,
                 color_target: str = "buffer", max_chunk_faces: int | None = None, output: str = "float",
                 shade_run: int | None = None, shader_defines: dict | None = None):
        self.ctx, self.pool, self.prep = ctx, pool, prep
        # extra -D flags on every pass, after the plan's: e.g. GUARD_<NAME>=0 compiles a guard
        # of glsl/include/guards.glsl out, to show what it prevents
        self.shader_defines = dict(shader_defines or {})
        # the vertex pass records each vertex's snapped screen position and outcode, and the facet
        # pass culls from those records where they settle a triangle (glsl/passes/facet.comp
        # cull_snapped: the same decisions); shader_defines={"POLYSHADE_SNAPPED_VERTICES": 0} culls
        # from the float64 clip positions alone (to time it)
        self.snapped_vertices = bool(int(self.shader_defines.get("POLYSHADE_SNAPPED_VERTICES", 1)))
        self.specialize = specialize
        if output not in ("float", "rgba8"):
            raise InputError(f"output {output!r}: one of float, rgba8")
        # "rgba8": the shade pass writes the 8-bit image, packed, and only it is read back
        self.output = output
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
        # the devices the Mesa-specific choices below were measured on: Mesa 22's and Mesa 25's lavapipe
        lavapipe22 = ctx.info.type == "cpu" and ctx.info.mesa_major == 22
        lavapipe25 = ctx.info.type == "cpu" and ctx.info.mesa_major >= 25
        # "tiled": the tile-binned rasterizer (polyshade.render.tiles) replaces the per-pixel atomics
        self.tiled = p.rasterizer == "tiled"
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
        # the per-triangle shade payload: the plan's rule (payload_for), or
        # shader_defines={"POLYSHADE_PAYLOAD": 1 or 0} forcing it on or off
        forced = self.shader_defines.get("POLYSHADE_PAYLOAD")
        # the shade pass over the tiles that show a triangle, a plain pass storing the background of
        # the others (glsl/shade/occupancy.comp), where the plan has room for their list (one chunk,
        # and a scene whose shading at a pixel costs more than its background's store: plan.py
        # shade_tiles_pay), on Mesa 22's lavapipe, which runs a SIMD group's shading at every
        # background pixel (the list 1.01-1.75x faster on the public meshes at 1024²); the rest are
        # to be measured ("Shade tiles", docs/benchmarks.md).
        # shader_defines={"POLYSHADE_SHADE_TILES": 1} forces it on, 0 off (to time it)
        list_tiles = bool(int(self.shader_defines.get("POLYSHADE_SHADE_TILES", lavapipe22)))
        self.plan = make_plan(p, band_rows=rows, specialize=self.specialize, color_image=self.color_image,
                              rgba8=self.rgba8, quantize_table=self.quantize_table, parts=parts,
                              payload=None if forced is None else bool(int(forced)), shade_tiles=list_tiles)
        self.payload = self.plan.payload
        self.bands = [(y0, min(rows, H - y0)) for y0 in range(0, H, rows)]
        if shade_run is not None:
            if shade_run not in (1, 2, 4, 8, 16):
                raise InputError(f"shade_run {shade_run!r}: one of 1, 2, 4, 8, 16")
            self.plan.shade_run = shade_run
        # the shade passes store two neighbouring pixels at once where every pixel is theirs to write
        # (one chunk of faces), the pairs line up with the buffer (an even width, even runs) and the
        # colours go to a buffer (glsl/shade/common.glsl PAIR_STORES): on Mesa 22's lavapipe, where a
        # store is a loop over the lanes and a trip writing both costs less than two (docs/benchmarks.md
        # "Two pixels a store"); not on Mesa 25's, where two colours a store were 0.90x a colour.
        # shader_defines={"POLYSHADE_PAIR_STORES": 1 or 0} forces it where it applies. The same bytes
        pairs = (bool(int(self.shader_defines.get("POLYSHADE_PAIR_STORES", lavapipe22)))
                 and not self.color_image and len(self.plan.chunks) == 1 and W % 2 == 0)
        # with the pairs, flat and Gouraud shade runs of 4 pixels where the plan says 8 or 16: the
        # pairs are made in the runs of 2 and 4 (glsl/shade/run.glsl), whose one loop costs these
        # modes' cheap per-triangle reads less than the nested loops save (shade pass 1.28-1.91x faster
        # in flat at 4096², 1.12-1.20x in Gouraud, the full-screen pair's Gouraud 0.99-1.05; Phong,
        # whose reads cost more, keeps its runs of 8: "Two pixels a store"). A shade_run given stands;
        # shader_defines={"POLYSHADE_PAIR_RUNS": 0} keeps the plan's (to time it). On Mesa 25's
        # lavapipe, without the pairs, the runs of 4 paid as well (flat 1.04-1.40x, Gouraud 0.90-1.55x
        # the shade pass of the runs of 8 at 4096² and the full-screen pair at 1024²)
        short = short_run_for(p.mode, self.plan.shade_run)
        if ((pairs or lavapipe25) and shade_run is None and short
                and bool(int(self.shader_defines.get("POLYSHADE_PAIR_RUNS", 1)))):
            self.plan.shade_run = short
        self.pair_stores = pairs and self.plan.shade_run % 2 == 0
        if len(self.plan.chunks) > 1 and p.raster == "scanline":
            raise InputError(f"raster scanline: {nf} triangles need {len(self.plan.chunks)} chunks of buffers; "
                             f"the scanline path draws at most {self.plan.chunks[0]['faces']} (use raster "
                             f"barycentric)")
        self.face_ids = np.asarray(p.face_ids, np.int64)

        # --- shared by every chunk: materials, lights, visibility, colour out
        need = self.plan.buffers
        shared = {}
        # the materials' and lights' rows: uniform buffers where both fit the device's range
        # (polyshade.render.uniform_rows, glsl/shade/lights.glsl UNIFORM_ROWS), storage buffers otherwise
        row_arrays = {"materials": L.material_rows(p, real)}
        if "lights" in need:
            row_arrays["lights"] = L.light_rows(p, real)
        row_defines = uniform_rows_defines(ctx.info, p.precision, row_arrays.values(), self.shader_defines)
        self.uniform_rows = bool(row_defines)
        # the bindings every pass (and the scanline path's) declares as uniform buffers
        self.uniform_buffers = {"frame", *(("materials", "lights") if self.uniform_rows else ())}
        for k, a in row_arrays.items():
            shared[k] = self._upload(a, k, (STORAGE, UNIFORM) if self.uniform_rows else (STORAGE,))
        shared["visibility"] = self._buffer(need["visibility"], (TEXEL,), name="visibility")
        shared["visibility"].texel_format = ctx.vk.VK_FORMAT_R32G32_UINT
        # exclusive blocks (glsl/passes/raster_large.comp): a count pass before raster_large finds
        # the 8x8 blocks only one large piece can cover, written there without atomics;
        # shader_defines={"POLYSHADE_EXCLUSIVE_BLOCKS": 0} turns it off (every pixel an atomicMin)
        self.exclusive = not self.tiled and bool(int(self.shader_defines.get("POLYSHADE_EXCLUSIVE_BLOCKS", 1)))
        # whether the recording holds the count pass: after a frame of one band and one chunk whose
        # pieces average under COUNT_MIN_BLOCKS blocks (where the setup pass gives the count pass an
        # empty dispatch) it is recorded without it and its barrier (_count_worth); from the start
        # where no piece can reach that many blocks (_count_never_worth)
        self.count_min_blocks = int(self.shader_defines.get("COUNT_MIN_BLOCKS", COUNT_MIN_BLOCKS))
        self.count_recorded = self.exclusive and not self._count_never_worth()
        # raster_large's exclusive blocks read the keys through a uniform texel view (VIS_TEXEL_READ):
        # one vector gather where a storage-buffer read is a loop over the lanes; the same bits.
        # shader_defines={"POLYSHADE_VIS_TEXEL_READ": 0} reads the storage buffer (to time it)
        self.vis_texel_read = (self.exclusive and bool(int(self.shader_defines.get("POLYSHADE_VIS_TEXEL_READ", 1)))
                               and need["visibility"] // 8 <= ctx.info.max_texel_buffer_elements)
        # raster_large's piece list and block counts through uniform texel buffers (PIECE_TEXEL_READS),
        # where the longest list a chunk can grow to fits one: at most MAX_PIECES_A_FACE pieces a face
        # (glsl/passes/facet.comp's near/far fan and guard-band clip), as _grow_lists grows it, six
        # texels a piece (std430 stride 96);
        # shader_defines={"POLYSHADE_PIECE_TEXEL_READS": 0} reads the storage buffers (to time it)
        most = grown(MAX_PIECES_A_FACE * max(max(info["faces"] for info in self.plan.chunks), 1))
        self.piece_texel_reads = (bool(int(self.shader_defines.get("POLYSHADE_PIECE_TEXEL_READS", 1)))
                                  and most * L.PIECE.itemsize // 16 <= ctx.info.max_texel_buffer_elements)
        if "block_counts" in need:
            shared["block_counts"] = self._buffer(need["block_counts"], (TEXEL,), name="block_counts")
            shared["block_counts"].texel_format = ctx.vk.VK_FORMAT_R32_UINT
        # the shade tiles' list, where the plan has made room for it (make_plan shade_tiles). The
        # first frame is recorded with it, the rasterizing passes flagging the tiles where they draw
        # (MARK_SHADE_TILES); after a frame whose tiles show a triangle in more than
        # SHADE_TILES_MAX_SHOWN of the tiles, the scene is recorded without (_drop_shade_tiles)
        self.shade_tiles = "shade_tiles" in need
        self.shade_tiles_recorded = self.shade_tiles
        if self.shade_tiles:
            shared["shade_tiles"] = self._buffer(need["shade_tiles"], (INDIRECT,), name="shade_tiles")
        if self.quantize_table:
            shared["quantize"] = self._upload(quantize_thresholds(p.srgb), "quantize", (TEXEL,))
            shared["quantize"].texel_format = ctx.vk.VK_FORMAT_R32_SFLOAT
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
        self.chunk_list = []
        for i, ((first, sub), info) in enumerate(zip(parts, self.plan.chunks)):
            self.chunk_list.append(self._make_chunk(sub, first, info["buffers"], background=i == 0))
        # the buffers of a one-chunk scene by name (the scanline path and tests read them)
        self.buffers = dict(shared, **self.chunk_list[0].buffers)

        # --- passes
        self.texel_reads = self._texel_reads_fit()
        # 8-bit output's table of thresholds (glsl/shade/common.glsl quantize8, six reads a pixel) as a
        # uniform texel buffer, with the other texel reads; shader_defines={"POLYSHADE_QUANTIZE_TEXEL_READS": 0}
        # reads it from the storage buffer (to time it)
        self.quantize_texel_reads = (self.quantize_table and self.texel_reads
                                     and bool(int(self.shader_defines.get("POLYSHADE_QUANTIZE_TEXEL_READS", 1))))
        self.facet_texel_reads = self._facet_texel_reads_fit()
        # shader_defines={"POLYSHADE_VERTEX_TEXEL_READS": 0} turns the vertex pass's alone off (to time them)
        self.vertex_texel_reads = (bool(int(self.shader_defines.get("POLYSHADE_VERTEX_TEXEL_READS", 1)))
                                   and self._texels_fit(VERTEX_TEXEL_READ))
        # exact SIMD-group early-outs in the Phong pass (glsl/shade/lights.glsl): lavapipe's
        # compiled code runs both sides of every branch under a lane mask, so there the votes
        # only cost (10% of the Phong pass under four point lights, measured); other devices
        # branch. shader_defines={"POLYSHADE_EARLY_OUT": 1} forces them on, 0 off.
        self.early_out = bool(int(self.shader_defines.get("POLYSHADE_EARLY_OUT", self.ctx.info.type != "cpu")))
        # raster_large's atomic writes walk each block's coverage bits (glsl/passes/raster_large.comp
        # POLYSHADE_BLOCK_MASKS) on Mesa 22's lavapipe, whose compiled loop over a block's 64 pixels ran
        # the depth and the atomic's loop over the lanes at every pixel (the raster stage 1.12-1.51x
        # faster at 1024² with the masks); not on Mesa 25's, where the masks were 0.85-1.02x, nor on
        # devices not measured (docs/benchmarks.md "Covered pixels only in raster_large");
        # shader_defines={"POLYSHADE_BLOCK_MASKS": 1} forces them on, 0 off. The same bits either way.
        self.block_masks = bool(int(self.shader_defines.get("POLYSHADE_BLOCK_MASKS", lavapipe22)))
        # the rasterizers read the first key of each row they are about to write with atomics (a
        # large piece's 8x8 block, a small triangle's box) through the visibility buffer's texel
        # view first, so that the rows' cache misses overlap where the atomics' own loads wait one
        # after another (ROW_READS, glsl/include/row_reads.glsl): on Mesa 22's lavapipe, with the
        # masks, frames 1.03-1.37x faster on soup2k, the 5k and 82k spheres and the rock at 1024²;
        # on Mesa 25's, 0.83-1.13 (docs/benchmarks.md "Row reads before the atomics").
        # shader_defines={"POLYSHADE_ROW_READS": 1 or 0} forces it. The same bits
        self.row_reads = (bool(int(self.shader_defines.get("POLYSHADE_ROW_READS", self.block_masks)))
                          and need["visibility"] // 8 <= ctx.info.max_texel_buffer_elements)
        defines = dict(self.plan.defines, COLOR_IMAGE=int(self.color_image), TILED=int(self.tiled))
        defines.update(row_defines)
        spec = {0: self.plan.spec["N_DIR"], 1: self.plan.spec["N_POINT"]} if self.plan.spec else {}
        self.defines = defines
        extra = MODES[p.mode].binds
        facet_binds = ["frame", "faces", "clip", "tri_flags", "visibility", "pieces", "counters", "clip_list",
                       "draw_list",
                       *(["fan_shade"] if self.screen else []), *extra.get("facet", ()),
                       *(tiles.FACET_BINDS if self.tiled else [])]
        shade_binds = list(extra.get("shade", ()))
        # the payload pass's rows: the corners' values, or (interpolants = "planes") plane equations
        if self.plan.planes:
            tri_planes, fan_planes = plane_buffers(p.mode, self.screen)
            payload_rows = [*tri_planes, *fan_planes]
            payload_reads = ["tri_shade", *(["fan_shade"] if self.screen else [])]
        else:
            payload_rows = list(MODES[p.mode].payload.get("rows", ()))
            payload_reads = []
        if self.payload:  # the payload's rows in place of the corners' gathers
            shade_binds = [n for n in shade_binds if n not in MODES[p.mode].payload["replaces"]]
            shade_binds += payload_rows
        records = ["snapped_vertices"] if self.snapped_vertices else []  # written by vertex, read by facet
        row_reads = ["visibility_texels"] if self.row_reads else []  # the rasterizers' rows read first
        self._pass_binds = {
            "vertex": ["frame", "positions", "clip", *records, *extra.get("vertex", ())],
            "facet": [*facet_binds, *records],
            "clip": [*facet_binds, *row_reads],
            "draw": [*facet_binds, *row_reads],
            "setup": ["counters"],
            "raster_large": ["frame", "visibility", "pieces", "counters",
                             *(["block_counts"] if self.exclusive else []),
                             *(["visibility_texels"] if self.vis_texel_read or self.row_reads else [])],
            "count_large": ["frame", "pieces", "counters", "block_counts"],
            # raster_large as it was (every covered pixel an atomicMin), for recordings without the count pass
            "raster_atomic": ["frame", "visibility", "pieces", "counters", *row_reads],
            "shade": ["frame", "tri_flags", "visibility", "color_out", "quantize",
                      *(["fan_shade"] if self.screen else []), *shade_binds],
        }
        if self.shade_tiles:  # the shade pass over the listed tiles, and what lists them
            for name in MARKING_PASSES:
                self._pass_binds[name] = [*self._pass_binds[name], "shade_tiles"]
            self._pass_binds.update(occupancy_setup=["shade_tiles"], occupancy_list=["frame", "shade_tiles"],
                                    shade_listed=[*self._pass_binds["shade"], "shade_tiles"],
                                    background=["frame", "color_out", "quantize", "shade_tiles"])
        if self.payload:
            self._pass_binds["payload"] = ["counters", "clip_list", "draw_list", *MODES[p.mode].payload["reads"],
                                           *payload_reads, *payload_rows]
        shaders = {
            "vertex": "passes/vertex.comp",
            "facet": "passes/facet.comp",
            "clip": "passes/facet.comp",
            "draw": "passes/facet.comp",
            "setup": "passes/setup.comp",
            "raster_large": "passes/raster_large.comp",
            "count_large": "passes/raster_large.comp",
            "raster_atomic": "passes/raster_large.comp",
            "shade": MODES[p.mode].shader,
        }
        if self.payload:
            shaders["payload"] = "passes/payload.comp"
        if self.shade_tiles:
            shaders.update({name: "shade/occupancy.comp" for name in OCCUPANCY_PASSES},
                           shade_listed=MODES[p.mode].shader, background=MODES[p.mode].shader)
        if self.tiled:
            del shaders["raster_large"], self._pass_binds["raster_large"]
            for name, (shader, binds) in tiles.PASSES.items():
                shaders[name], self._pass_binds[name] = shader, binds
        if not self.exclusive:
            for name in ("count_large", "raster_atomic"):
                del shaders[name], self._pass_binds[name]
        else:  # raster_large's variants the first recording does not hold: made when one does (_raster_variants)
            for name in (("raster_atomic",) if self.count_recorded else ("count_large", "raster_large")):
                del shaders[name]
        if not self.plan.clip_pass:  # no triangle can need clipping: neither the pass nor its compilation
            del shaders["clip"]
        # a variant reads only what its defines let it read
        available = set(self.buffers) | {"color_out", "visibility_texels"}
        self._pass_binds = {k: [n for n in v if n in available] for k, v in self._pass_binds.items()}
        self._spec = spec
        self.passes = {}
        # glslangValidator runs as a subprocess: the variants compile side by side on a cold cache
        compile_many([(shader, self._variant(name), "comp") for name, shader in shaders.items()], p.lighting.glsl)
        for name, shader in shaders.items():
            self._make_pass(name, shader)
        self._bind_all()
        if p.raster == "scanline":
            from polyshade.render.scanline import ScanlinePath  # the classic incremental span form replaces the shade pass

            self.scanline = ScanlinePath(self)
            self._owned.append(self.scanline)
        self._record()

    def _texel_reads_fit(self) -> bool:
        """Whether the shade pass reads its gathered data through uniform texel buffers.

        On lavapipe a texelFetch whose index differs between lanes is one
        vector gather, where a storage-buffer read is a loop of scalar loads
        (docs/benchmarks.md, "Shade passes"). Not for fp64 (no 64-bit texel
        format), nor where a buffer holds more texels than the device allows;
        ``shader_defines={"POLYSHADE_NO_TEXEL_READS": 1}`` turns it off.
        """
        if self.prep.precision == "fp64" or int(self.shader_defines.get("POLYSHADE_NO_TEXEL_READS", 0)):
            return False
        limit = self.ctx.info.max_texel_buffer_elements
        for ch in self.chunk_list:
            for k, (_, texel_bytes) in TEXEL_READ.items():
                b = ch.buffers.get(k, self.shared.get(k))
                if b is not None and b.size // texel_bytes > limit:
                    return False
        return True

    def _facet_texel_reads_fit(self) -> bool:
        """Whether the facet and clip passes gather faces and clip positions through texel buffers.

        The same trade as the shade pass's (``_texel_reads_fit``): one vector
        gather a read on lavapipe instead of a loop of scalar loads. The clip
        positions are float64 and go as pairs of 32-bit words, so fp64 scenes
        qualify too (but for their float64 shading positions, which the flat
        facet lighting then reads from the storage buffer). Off where a buffer
        holds more texels than the device allows, or with
        ``shader_defines={"POLYSHADE_NO_TEXEL_READS": 1}``.
        """
        return self._texels_fit(FACET_TEXEL_READ)

    def _texels_fit(self, texel_bytes: dict) -> bool:
        """Whether every buffer named in ``texel_bytes`` ({name: bytes a texel}) holds no more texels than
        the device allows in a texel buffer; False with ``shader_defines={"POLYSHADE_NO_TEXEL_READS": 1}``."""
        if int(self.shader_defines.get("POLYSHADE_NO_TEXEL_READS", 0)):
            return False
        limit = self.ctx.info.max_texel_buffer_elements
        for ch in self.chunk_list:
            for k, n in texel_bytes.items():
                b = ch.buffers.get(k, self.shared.get(k))
                if b is not None and b.size // n > limit:
                    return False
        return True

    def _sampled(self, name: str) -> set:
        """The bindings pass ``name`` reads as uniform texel buffers: the facet and vertex passes' (the
        shade and payload passes' follow TEXEL_READ in _make_pass)."""
        return self._facet_sampled(name) | self._vertex_sampled(name)

    def _vertex_sampled(self, name: str) -> set:
        """The bindings the vertex pass reads as uniform texel buffers (glsl/passes/vertex.comp
        VERTEX_TEXEL_READS): its float64 positions as pairs of 32-bit words, and where it lights the
        vertices in float32 (Gouraud), their normals. The same trade as the
        facet pass's, where every buffer fits (``_texels_fit``). Not the shading reads in float16:
        there texel reads changed low bits of a Gouraud image against storage reads on lavapipe
        (tests/test_shade_reads.py holds every way to the same bits), so fp16 keeps the storage
        buffers for them."""
        if name != "vertex" or not self.vertex_texel_reads:
            return set()
        sampled = {"positions"}
        if self.prep.precision == "fp32" and "normals" in self._pass_binds["vertex"]:
            sampled.add("normals")
        return sampled

    def _facet_sampled(self, name: str) -> set:
        """The bindings pass ``name`` reads as uniform texel buffers (facet and clip passes)."""
        if name not in ("facet", "clip", "draw") or not self.facet_texel_reads:
            return set()
        sampled = {"faces", "clip", *(["snapped_vertices"] if name == "facet" and self.snapped_vertices else [])}
        if self.prep.precision != "fp64":  # float32 shading positions: an RGBA32F texel each
            sampled.add("shade_positions")
        return sampled

    def _variant(self, name: str) -> dict:
        """The defines of pass ``name``: the plan's, the pass's own, then the caller's shader_defines."""
        variant = dict(self.defines, CLIP_PASS=int(name == "clip"), DRAW_PASS=int(name == "draw"))
        if name in ("vertex", "facet", "draw"):
            variant.update(SNAPPED_VERTICES=int(self.snapped_vertices))
        if name == "vertex":
            sampled = self._vertex_sampled(name)
            variant.update(VERTEX_TEXEL_READS=int(bool(sampled)), VERTEX_TEXEL_SHADING=int("normals" in sampled))
        if name in ("clip", "draw"):
            variant.update(ROW_READS=int(self.row_reads))
        if name in ("facet", "clip", "draw"):
            sampled = self._facet_sampled(name)
            variant.update(FACET_TEXEL_READS=int(bool(sampled)),
                           FACET_TEXEL_POSITIONS=int("shade_positions" in sampled))
        if name in MARKING_PASSES and self.shade_tiles_recorded:
            variant.update(MARK_SHADE_TILES=1, SHADE_GROUP_X=SHADE_GROUP[0], SHADE_GROUP_Y=SHADE_GROUP[1],
                           SHADE_RUN=self.plan.shade_run)
        if name in SHADE_VARIANTS + OCCUPANCY_PASSES:
            variant.update(COLOR_RGBA8=int(self.rgba8), SRGB_OUTPUT=int(self.rgba8 and bool(self.prep.srgb)),
                           QUANTIZE_TABLE=int(self.quantize_table),
                           QUANTIZE_TEXEL_READS=int(self.quantize_texel_reads),
                           SHADE_GROUP_X=SHADE_GROUP[0], SHADE_GROUP_Y=SHADE_GROUP[1], SHADE_RUN=self.plan.shade_run,
                           TEXEL_READS=int(self.texel_reads), SUBGROUP_EARLY_OUT=int(self.early_out),
                           PAYLOAD=int(self.payload), PAIR_STORES=int(self.pair_stores),
                           SHADE_TILES={"shade_listed": 1, "background": 2}.get(name, 0),
                           SETUP=int(name == "occupancy_setup"), LIST=int(name == "occupancy_list"))
        elif name == "payload":
            variant.update(TEXEL_READS=int(self.texel_reads))
        elif name in ("raster_large", "count_large", "raster_atomic"):
            variant.update(EXCLUSIVE_BLOCKS=int(self.exclusive and name != "raster_atomic"),
                           COUNT_PASS=int(name == "count_large"),
                           VIS_TEXEL_READ=int(self.vis_texel_read and name == "raster_large"),
                           POLYSHADE_BLOCK_MASKS=int(self.block_masks),
                           ROW_READS=int(self.row_reads and name != "count_large"),
                           PIECE_TEXEL_READS=int(self.piece_texel_reads))
        elif name == "setup":
            variant.update(COUNT_MIN_BLOCKS=self.count_min_blocks)
        variant.update(self.shader_defines)
        if name == "setup" and len(self.plan.chunks) > 1:
            # the chunks count into one array: each must count, or a block one chunk found exclusive
            # could be written by another's pieces too
            variant.update(COUNT_MIN_BLOCKS=0)
        return variant

    def _make_pass(self, name: str, shader: str):
        p, B = self.prep, L.BINDINGS
        push = {"facet": L.PUSH.itemsize, "clip": L.PUSH.itemsize, "draw": L.PUSH.itemsize,
                "raster_large": L.PUSH.itemsize, "count_large": L.PUSH.itemsize, "raster_atomic": L.PUSH.itemsize,
                "payload": L.PUSH.itemsize,
                **{name: L.PUSH.itemsize for name in SHADE_VARIANTS + ("occupancy_list",)},
                **{name: L.TILE_PUSH.itemsize for name in tiles.PASSES}}
        kinds = {B[k]: ("uniform" if k in self.uniform_buffers else "storage") for k in self._pass_binds[name]}
        if name in ("shade", "shade_listed") and self.texel_reads:
            for k in TEXEL_READ:
                if B[k] in kinds:
                    kinds[B[k]] = "sampled"
        if name in SHADE_VARIANTS and self.quantize_texel_reads:
            kinds[B["quantize"]] = "sampled"
        for k in self._sampled(name):
            if B[k] in kinds:
                kinds[B[k]] = "sampled"
        if B["visibility_texels"] in kinds:
            kinds[B["visibility_texels"]] = "sampled"
        if name in ("raster_large", "count_large", "raster_atomic") and self.piece_texel_reads:
            kinds[B["pieces"]] = "sampled"
            if name == "raster_large" and B["block_counts"] in kinds:
                kinds[B["block_counts"]] = "sampled"
        if name == "payload" and self.texel_reads:  # it reads the corners as texels, writes its rows
            for k in [*MODES[p.mode].payload["reads"], *(["tri_shade"] if self.plan.planes else [])]:
                if k in TEXEL_READ:
                    kinds[B[k]] = "sampled"
        if self.color_image and "color_out" in self._pass_binds[name]:
            kinds[B["color_out"]] = "image"
        cp = ComputePass(self.ctx, shader, bindings=kinds, defines=self._variant(name), push_size=push.get(name, 0),
                         spec=self._spec if name in ("vertex", "facet", "clip", "draw", *SHADE_VARIANTS) else None,
                         name=name,
                         sets=len(self.chunk_list), model=p.lighting.glsl)
        self.passes[name] = cp
        self._owned.append(cp)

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
        b["faces"] = self._upload(faces, ch.name("faces"), (TEXEL,))
        b["positions"] = self._upload(pos, ch.name("positions"), (TEXEL,))
        b["clip"] = self._buffer(max(nv, 1) * 32, (TEXEL,), name=ch.name("clip"))
        b["clip"].texel_format = self.ctx.vk.VK_FORMAT_R32G32B32A32_UINT
        if self.snapped_vertices:
            b["snapped_vertices"] = self._buffer(max(nv, 1) * 8, (TEXEL,), name=ch.name("snapped_vertices"))
            b["snapped_vertices"].texel_format = self.ctx.vk.VK_FORMAT_R32G32_UINT
        if "shade_positions" in need:
            b["shade_positions"] = self._upload(pos.astype(real), ch.name("shade_positions"), (TEXEL,))
        elif self.plan.defines["LIT"] and p.precision == "fp64":
            b["shade_positions"] = b["positions"]  # fp64: the float64 positions serve shading as they are
        if "normals" in need:
            nrm = np.zeros((max(nv, 1), 4), real)
            nrm[:nv, :3] = sub.normals
            b["normals"] = self._upload(nrm, ch.name("normals"), (TEXEL,))
        for name in ("colors", "tri_shade", "tri_flags", "facet_colors", "tri_points", "tri_normals", "tri_colors",
                     "tri_planes0", "tri_planes1", "tri_planes2"):
            if name in need:
                b[name] = self._buffer(need[name], (TEXEL,), name=ch.name(name))
        for name, (fmt, _) in TEXEL_READ.items():  # the view's format, where the shade pass reads it as texels
            if name in b:
                b[name].texel_format = getattr(self.ctx.vk, fmt)
        # the vertex pass's view of the float64 positions: two words a float64 (in fp64 they are also
        # the shading positions, which no pass then reads as texels)
        b["positions"].texel_format = self.ctx.vk.VK_FORMAT_R32G32B32A32_UINT
        b["counters"] = self._buffer(L.COUNTERS.itemsize, (INDIRECT,), name=ch.name("counters"))
        ch.overflow = b["counters"].array(np.uint32, 1, L.COUNTERS.fields["overflow"][1])
        ch.clip_count = b["counters"].array(np.uint32, 1, L.COUNTERS.fields["clip_count"][1])
        ch.pieces_pairs = b["counters"].array(np.uint64, 1, L.COUNTERS.fields["pieces_pairs"][1])
        ch.piece_capacity = piece_capacity(nf)
        ch.fan_capacity = FAN_CAPACITY if self.screen else 0
        ch.clip_capacity = need["clip_list"] // 4
        b["clip_list"] = self._buffer(need["clip_list"], name=ch.name("clip_list"))
        b["draw_list"] = self._buffer(need["draw_list"], name=ch.name("draw_list"))
        self._sized_lists(ch)
        if self.tiled:
            tiles.make_buffers(self, ch)
        return ch

    def _replace(self, ch, key, size, usage=(STORAGE,)):
        old = ch.buffers.pop(key, None)
        if old is not None:
            self._owned.remove(old)
            old.destroy()
        ch.buffers[key] = self._buffer(size, usage, name=ch.name(key))

    def _sized_lists(self, ch):
        """(Re)allocate a chunk's piece list and fan table at their current capacities."""
        # raster_large may read the pieces as RGBA32UI texels (PIECE_TEXEL_READS), six a piece
        self._replace(ch, "pieces", ch.piece_capacity * L.PIECE.itemsize, (TEXEL,))
        ch.buffers["pieces"].texel_format = self.ctx.vk.VK_FORMAT_R32G32B32A32_UINT
        if self.screen:
            real4 = 4 * (8 if self.prep.precision == "fp64" else 4)
            self._replace(ch, "fan_shade", max(ch.fan_capacity, 1) * 3 * real4)
            if self.plan.planes:  # the fan pieces' planes, slot for slot
                for name in plane_buffers(self.prep.mode, True)[1]:
                    self._replace(ch, name, max(ch.fan_capacity, 1) * 3 * real4)

    def _bind_all(self, names=None):
        B = L.BINDINGS
        for i, ch in enumerate(self.chunk_list):
            res = dict(self.shared, **ch.buffers, color_out=self.image if self.color_image else self.readback,
                       visibility_texels=self.shared["visibility"])
            for name, cp in self.passes.items() if names is None else ((n, self.passes[n]) for n in names):
                cp.bind({B[k]: res[k] for k in self._pass_binds[name]}, i)
        self.buffers = dict(self.shared, **self.chunk_list[0].buffers)

    def _push(self, ch, y0, rows) -> bytes:
        return np.array([(y0, rows, ch.piece_capacity, ch.fan_capacity, ch.clip_capacity)], L.PUSH).tobytes()

    def _count_never_worth(self) -> bool:
        """Whether _count_worth can only ever say False: one band and one chunk, and the band
        fewer 8x8 blocks than COUNT_MIN_BLOCKS (a piece's box is clipped to the band,
        glsl/passes/facet.comp). Then the first recording too goes without the count pass, as
        its first frame would have decided: the same bits."""
        if self.count_min_blocks <= 0 or len(self.bands) > 1 or len(self.plan.chunks) > 1:
            return False
        return -(-self.prep.width // 8) * -(-self.bands[0][1] // 8) < self.count_min_blocks

    def _raster_variants(self):
        """Make and bind the variants of raster_large a recording holds that are not made yet (the
        scene build makes the first recording's): count_large and raster_large with the count
        pass, raster_atomic without it."""
        if not self.exclusive:
            return
        names = [n for n in (("count_large", "raster_large") if self.count_recorded else ("raster_atomic",))
                 if n not in self.passes]
        for name in names:
            self._make_pass(name, "passes/raster_large.comp")
        if names:
            self._bind_all(names)

    def _record(self):
        self._raster_variants()
        for rec in getattr(self, "recordings", []):
            self._owned.remove(rec)
            rec.destroy()
        self.recordings = []
        P = self.passes
        chunks = list(enumerate(self.chunk_list))
        for band, (y0, rows) in enumerate(self.bands):
            rec = Recording(self.ctx, self.pool)
            self._owned.append(rec)
            push = [self._push(ch, y0, rows) for ch in self.chunk_list]
            rec.begin()
            if self.color_image:
                rec.image_for_shaders(self.image)
            rec.mark("start")
            rec.fill(self.shared["visibility"], 0xFFFFFFFF)
            if self.exclusive:
                rec.fill(self.shared["block_counts"], 0)
            if self.shade_tiles_recorded:
                rec.fill(self.shared["shade_tiles"], 0)
            for _, ch in chunks:
                rec.fill(ch.buffers["counters"], 0)
                # 0: not drawn, unless the draw or clip variant of the facet pass says otherwise
                rec.fill(ch.buffers["tri_flags"], 0)
            if self.tiled:
                tiles.record_clear(self, rec)
            rec.barrier()
            rec.mark("clear")
            # stage by stage over the chunks: one barrier per stage, and each
            # stage's timestamp covers every chunk
            if band == 0:
                for i, ch in chunks:
                    rec.dispatch(P["vertex"], groups_1d(ch.n_vertices), set_index=i)
                rec.barrier()
                rec.mark("vertex")
            # the facet pass culls and lists the triangles that draw; its draw
            # variant, over that list, sets them up and rasterizes the small ones
            for i, ch in chunks:
                rec.dispatch(P["facet"], groups_1d(ch.n_faces), push[i], set_index=i)
            rec.barrier()
            for i, ch in chunks:
                rec.dispatch(P["setup"], (1, 1, 1), set_index=i)
            rec.barrier()
            for i, ch in chunks:
                rec.dispatch_indirect(P["draw"], ch.buffers["counters"], L.COUNTERS_DRAW_DISPATCH_OFFSET,
                                      push[i], set_index=i)
            rec.barrier()
            rec.mark("facet")
            for i, ch in chunks:
                rec.dispatch(P["setup"], (1, 1, 1), set_index=i)
            rec.barrier()
            if "clip" in P:
                for i, ch in chunks:
                    rec.dispatch_indirect(P["clip"], ch.buffers["counters"], L.COUNTERS_CLIP_DISPATCH_OFFSET,
                                          push[i], set_index=i)
                rec.barrier()
                for i, ch in chunks:
                    rec.dispatch(P["setup"], (1, 1, 1), set_index=i)
                rec.barrier()
            if self.tiled:
                tiles.record(self, rec, y0, rows)
            else:
                if self.count_recorded:  # every chunk's pieces counted before any chunk's raster
                    for i, ch in chunks:
                        rec.dispatch_indirect(P["count_large"], ch.buffers["counters"],
                                              L.COUNTERS_COUNT_DISPATCH_OFFSET,
                                              push[i], set_index=i)
                    rec.barrier()
                # without counts, the pass as it was: the exclusive variant's extra work (the block
                # test, the count read and vote, a second loop) buys nothing where no block is counted
                raster = P["raster_large"] if self.count_recorded or not self.exclusive else P["raster_atomic"]
                for i, ch in chunks:
                    rec.dispatch_indirect(raster, ch.buffers["counters"], L.COUNTERS_DISPATCH_OFFSET,
                                          push[i], set_index=i)
                rec.barrier()
            rec.mark("raster")
            if "payload" in P:  # each drawn triangle's record, for this band's shade pass
                for i, ch in chunks:
                    rec.dispatch_indirect(P["payload"], ch.buffers["counters"], L.COUNTERS_PAYLOAD_DISPATCH_OFFSET,
                                          push[i], set_index=i)
                rec.barrier()
                rec.mark("payload")
            W = self.prep.width
            if self.prep.raster == "scanline":
                self.scanline.record(rec, push[0], rows)
            else:
                # every chunk's shade pass colours its own pixels (the first, the background too)
                run = self.plan.shade_run  # pixels a lane (glsl/shade/run.glsl)
                groups = (-(-W // (SHADE_GROUP[0] * run)), -(-rows // SHADE_GROUP[1]), 1)
                if self.shade_tiles_recorded:  # one chunk: the tiles that show a triangle, then the others
                    tiles_ = self.shared["shade_tiles"]
                    rec.dispatch(P["occupancy_list"], (-(-groups[0] * groups[1] // 64), 1, 1), push[0])
                    rec.barrier()
                    rec.dispatch(P["occupancy_setup"], (1, 1, 1))
                    rec.barrier()
                    rec.mark("occupancy")
                    rec.dispatch_indirect(P["shade_listed"], tiles_, 0, push[0])
                    rec.dispatch_indirect(P["background"], tiles_, L.SHADE_TILES_BACKGROUND_OFFSET, push[0])
                else:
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
        """After a submit: grow every list that overflowed; True if any did (then render again).

        Also where the plan left the clip pass out and a triangle needed it
        after all (the plan's test is conservative; this keeps it safe): the
        pass is made and the frame rendered again.
        """
        again = False
        if "clip" not in self.passes and any(ch.clip_count[0] for ch in self.chunk_list):
            self.plan.clip_pass = True
            self._make_pass("clip", "passes/facet.comp")
            again = True
        for ch in self.chunk_list:
            if self.tiled and tiles.grow(self, ch):
                again = True
            if not ch.overflow[0]:  # a view of the counters' overflow word, made once
                continue
            counters = ch.buffers["counters"].array(L.COUNTERS, 1)[0]
            overflow = int(counters["overflow"])
            again = True
            pieces = int(counters["pieces_pairs"]) >> L.PAIR_BITS
            ch.piece_capacity = max(ch.piece_capacity, grown(pieces))
            ch.fan_capacity = max(ch.fan_capacity, grown(int(counters["fan_count"])))
            if overflow & 4:
                ch.clip_capacity = max(ch.clip_capacity, grown(int(counters["clip_count"])))
                self._replace(ch, "clip_list", 4 * ch.clip_capacity)
            self._sized_lists(ch)
        if again:
            self._bind_all()
            self._record()
        return again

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
        worth = self._count_worth()
        if worth is not None and worth != self.count_recorded:  # the next frame records the other way
            self.count_recorded = worth
            self._record()
        if self.shade_tiles_recorded and not self._shade_tiles_worth():
            self._drop_shade_tiles()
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

    def _drop_shade_tiles(self):
        """Record the scene without the shade tiles' list, for good (it is drawn the same way every
        frame): the rasterizing passes made again without their flags. The passes they replace stay
        owned by the scene, and are destroyed with it."""
        self.shade_tiles_recorded = False
        old = [name for name in MARKING_PASSES if name in self.passes]
        for name in old:
            del self.passes[name]
            self._make_pass(name, MARKING_PASSES[name])
        self._bind_all(old)
        self._record()

    def _shade_tiles_worth(self) -> bool:
        """After a frame recorded with the shade tiles: whether few enough of them showed a triangle
        for the list to pay (at most SHADE_TILES_MAX_SHOWN of them). Without the list the shade pass
        runs over every tile: the same bits."""
        header = self.shared["shade_tiles"].array(np.uint32, L.SHADE_TILES_HEADER // 4)
        shown, empty = int(header[8]), int(header[9])
        return shown <= SHADE_TILES_MAX_SHOWN * max(shown + empty, 1)

    def _count_worth(self) -> bool | None:
        """After a frame: whether its pieces were worth counting (glsl/passes/setup.comp's rule:
        some pieces, and pairs >= COUNT_MIN_BLOCKS x pieces); None where the recording keeps the
        count pass whatever they are (several bands or chunks: each band's pieces differ, and
        chunks always count). Without the pass every block count stays 0 and raster_large writes
        with atomics: the same bits."""
        if not self.exclusive or len(self.bands) > 1 or len(self.chunk_list) > 1:
            return None
        packed = int(self.chunk_list[0].pieces_pairs[0])  # a view of the counters' word, made once
        pairs, pieces = packed & ((1 << L.PAIR_BITS) - 1), packed >> L.PAIR_BITS
        return pieces > 0 and pairs >= self.count_min_blocks * pieces

    def triangle_ids(self, keys: np.ndarray) -> np.ndarray:
        """Global face id per pixel from visibility keys; -1 for background."""
        # the empty key's triangle field (0x3FFFFFFF) is past every real
        # triangle: clipped to one past the last, it finds the -1 appended there
        table = np.append(self.face_ids, -1)
        local = ((keys & np.uint64(0xFFFFFFFF)) >> np.uint64(2)).astype(np.int64)
        np.minimum(local, len(self.face_ids), out=local)
        return table[local]

    # -- what the scene holds (the Backend protocol) ---------------------------

    @property
    def chunks(self) -> int:
        return len(self.chunk_list)

    def _tables(self) -> list:
        return [dict(self.shared, **ch.buffers) for ch in self.chunk_list]

    @property
    def compiled(self) -> bool:
        scan = self.scanline.passes.values() if self.prep.raster == "scanline" else ()
        return all(p.reused for p in [*self.passes.values(), *scan])

    @property
    def pass_names(self) -> list:
        names = [n for n in ("vertex", "facet", "draw", "setup", "clip", "count_large", "raster_large",
                             "raster_atomic", *tiles.PASSES, "payload", *OCCUPANCY_PASSES, *SHADE_VARIANTS)
                 if n in self.passes]
        if self.prep.raster == "scanline":
            names = [n for n in names if n != "shade"] + [f"scanline_{n}" for n in self.scanline.passes]
        return names

    @property
    def buffer_sizes(self) -> dict:
        sizes, seen = {}, set()
        for table in self._tables() + [{"readback": self.readback}]:
            for name, b in table.items():
                if id(b) not in seen:
                    seen.add(id(b))
                    sizes[name] = sizes.get(name, 0) + int(b.size)
        return sizes

    @property
    def uploaded_bytes(self) -> int:
        seen, up = set(), 0
        for table in self._tables():
            for name in UPLOADED:
                b = table.get(name)
                if b is not None and id(b) not in seen:
                    seen.add(id(b))
                    up += int(b.size)
        return up

    @property
    def allocated_bytes(self) -> int:
        return sum(int(o.size) for o in self._owned if isinstance(o, Buffer))

    def destroy(self):
        for obj in reversed(self._owned):
            obj.destroy()
        self._owned = []
