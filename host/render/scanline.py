"""The scanline path: the classic incremental span form as a second way to shade.

With ``raster = "scanline"`` a GpuScene keeps its vertex, facet and raster
passes (so coverage and visibility are the barycentric path's, bit for bit)
and replaces the per-pixel shade pass by:

    background  one lane per pixel: the background where the visibility
                buffer is empty
    jobs        one lane per triangle: every fan triangle crossing the band
                becomes a SpanJob, cut into blocks of scanlines
    dispatch    the job list's pair count -> the indirect dispatch of spans
    spans       one lane per (fan triangle, block) pair: edges walked row by
                row, spans pixel by pixel, I' = I + dI, each pixel written
                where the visibility buffer holds this triangle and fan piece

docs/scanline.md describes the arithmetic and its measured drift. The
lane's work is bounded by construction: a block has at most
``lane_budget // widest_span`` rows, so no lane nears lavapipe's silent
stop at 65,535 loop iterations.
"""

from __future__ import annotations

import numpy as np

from polyshade.gpu import layouts as L
from polyshade.gpu.memory import INDIRECT, STORAGE, Buffer
from polyshade.gpu.pipeline import ComputePass
from polyshade.gpu.commands import groups_1d
from polyshade.gpu.layouts import JOB_PAIR_BITS, SCAN_COUNTERS, SCAN_DISPATCH_OFFSET, SPAN_JOB
from polyshade.gpu.layouts import SCAN_BINDINGS as BINDINGS
from polyshade.gpu.layouts import SCAN_PUSH as PUSH
from polyshade.render.chunks import grown
from polyshade.shading.modes import MODES, PRECISION_BITS, arithmetic_defines

# Loop iterations one span lane may spend: rows x (span columns x
# pixel_cost + 1). Half of lavapipe's 65,535-iteration limit, so an
# underestimated pixel cost still finishes; a Gouraud or flat row of the
# widest image (16,384 px) fits one lane whole.
LANE_BUDGET = 32768
# Lanes whose work stays below this may share a subgroup with other jobs'
# lanes (a subgroup counts the iterations of its longest lane, row by row):
# 16 of them are still within LANE_BUDGET.
SMALL_WORK = 2048
SPAN_GROUP = 16  # lanes per spans.comp workgroup: few heavy lanes still spread over threads

def pixel_cost(mode: str, lit: bool, n_dir: int, n_point: int) -> int:
    """Loop iterations lavapipe counts per pixel of a span: the pixel loop, and
    with Phong the two light loops (each n + 1, measured on Mesa 22.3: a
    16,384-px span with 2 + 2 lights stopped at 65,535 / 7)."""
    if MODES[mode].light_at == "pixel" and lit:
        return 1 + (n_dir + 1) + (n_point + 1)
    return 1


class ScanlinePath:
    """Passes and buffers of the scanline path for one GpuScene (``gs``).

    Reads the GpuScene's buffers (faces, clip, tri_flags, visibility, the
    mode's vertex data) and writes its storage image.
    """

    def __init__(self, gs):
        self.gs, self.ctx = gs, gs.ctx
        p = gs.prep
        self._owned: list = []
        self.lane_budget = int(LANE_BUDGET)
        self.pixel_cost = pixel_cost(p.mode, bool(gs.defines.get("LIT", 1)), len(p.dir_to_light), len(p.point_position))
        nf = max(gs.n_faces, 1)
        # one job per drawn fan triangle crossing the band; clipping makes at
        # most 3 per triangle, but that is rare: start near one, grow on overflow
        self.job_capacity = min(max(256, nf + nf // 8), self._max_jobs())
        self.counters = self._buffer(SCAN_COUNTERS.itemsize, (INDIRECT,), "scan_counters")
        self.counters.write(np.zeros(1, SCAN_COUNTERS))
        self.jobs = self._buffer(self.job_capacity * SPAN_JOB.itemsize, name="jobs")
        d = gs.defines
        defines = {
            "PRECISION": PRECISION_BITS[p.precision],
            **MODES[p.mode].defines,
            "TWO_SIDED": d["TWO_SIDED"],
            "LIT": d.get("LIT", 1),
            # the model's terms as the plan has them (every one a define: none may default to 0)
            **{t.define: d.get(t.define, 1) for t in p.lighting.light_terms},
            "PERSPECTIVE": int(p.interpolation == "perspective" and MODES[p.mode].weights),
            "SPAN_GROUP": SPAN_GROUP,
            "POISON": 0,  # 1: covered pixels start at -1, so a pixel no span wrote shows (shader_defines)
            **arithmetic_defines(p.arithmetic),  # none for "exact"
            # the materials' and lights' rows as the compute scene made them (uniform buffers where they fit)
            **{k: d[k] for k in ("UNIFORM_ROWS", "UNIFORM_ROWS_MAX") if k in d},
            "GREY_POINT_LIGHTS": d.get("GREY_POINT_LIGHTS", 0),  # as the plan found the point lights
            **gs.shader_defines,
        }
        self.defines = defines
        spans = ["frame", "faces", "clip", "tri_flags", "visibility", "color_out", "jobs", "scan_counters"]
        # what the mode's shade pass reads, less the weights the spans do without
        spans += [k for k in MODES[p.mode].binds.get("shade", ()) if k not in spans and k != "tri_shade"]
        available = set(gs.buffers) | {"color_out", "jobs", "scan_counters"}  # a variant binds what it reads
        spans = [k for k in spans if k in available]
        self._binds = {
            "jobs": ["frame", "faces", "clip", "tri_flags", "counters", "jobs", "scan_counters"],
            "dispatch": ["scan_counters"],
            "background": ["frame", "visibility", "color_out"],
            "spans": spans,
        }
        n_dir, n_point = len(p.dir_to_light), len(p.point_position)
        self.passes = {}
        for name, binds in self._binds.items():
            kinds = {BINDINGS[k]: ("uniform" if k in gs.uniform_buffers else "image" if k == "color_out" else "storage")
                     for k in binds}
            cp = ComputePass(self.ctx, f"scanline/{name}.comp", bindings=kinds, defines=defines, model=p.lighting.glsl,
                             push_size=0 if name == "dispatch" else PUSH.itemsize,
                             spec={0: n_dir, 1: n_point} if name == "spans" else None, name=f"scanline_{name}")
            self.passes[name] = cp
            self._owned.append(cp)
        self._bind()

    def _max_jobs(self) -> int:
        return self.ctx.info.max_storage_buffer_range // SPAN_JOB.itemsize

    def _buffer(self, size, usage=(STORAGE,), name=""):
        b = Buffer(self.ctx, size, usage, name)
        self._owned.append(b)
        return b

    def _bind(self):
        res = dict(self.gs.buffers, color_out=self.gs.image, jobs=self.jobs, scan_counters=self.counters)
        for name, cp in self.passes.items():
            cp.bind({BINDINGS[k]: res[k] for k in self._binds[name]})

    def _grow_if_overflowed(self):
        """After a frame whose job list overflowed: a larger list (the renderer renders again)."""
        c = self.counters.array(SCAN_COUNTERS, 1)[0]
        if not int(c["overflow"]):
            return
        needed = int(c["jobs_pairs"]) >> JOB_PAIR_BITS
        capacity = min(max(self.job_capacity * 2, grown(needed)), self._max_jobs())
        if capacity <= self.job_capacity:
            return  # at the storage-buffer limit: the renderer gives up after its retries
        self.counters.array(SCAN_COUNTERS, 1)["overflow"] = 0
        self._owned.remove(self.jobs)
        self.jobs.destroy()
        self.job_capacity = capacity
        self.jobs = self._buffer(capacity * SPAN_JOB.itemsize, name="jobs")
        self._bind()

    def record(self, rec, push: bytes, rows: int):
        """Record the scanline shading of one band in place of the shade pass.

        ``push``: the band's renderer push constants (band_y0 first);
        ``rows``: the band's height in pixels. Descriptor sets change only
        while band 0 is recorded, before any band uses them.
        """
        y0 = int(np.frombuffer(push, L.PUSH, 1)[0]["band_y0"])
        if y0 == 0:
            self._grow_if_overflowed()
        P = self.passes
        W = self.gs.prep.width
        mine = np.array([(y0, rows, self.job_capacity, self.lane_budget, self.pixel_cost, SMALL_WORK,
                          SPAN_GROUP, 0)], PUSH).tobytes()
        rec.fill(self.counters, 0)
        rec.barrier()
        rec.dispatch(P["background"], (-(-W // 8), -(-rows // 8), 1), mine)
        rec.dispatch(P["jobs"], groups_1d(self.gs.n_faces), mine)
        rec.barrier()
        rec.dispatch(P["dispatch"], (1, 1, 1))
        rec.barrier()
        rec.mark("scanline_setup")
        rec.dispatch_indirect(P["spans"], self.counters, SCAN_DISPATCH_OFFSET, mine)

    def destroy(self):
        for obj in reversed(self._owned):
            obj.destroy()
        self._owned = []
