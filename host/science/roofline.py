"""The device's limits, measured: peak fp32 arithmetic rate and storage-buffer bandwidth.

``measure(ctx)`` dispatches the micro-benchmark shaders of glsl/bench/ on a
polyshade ``Context`` and times them with GPU timestamps:

- ``fma.comp``: every lane runs 16 independent vec4 chains of fused
  multiply-adds (2 flops each), enough independent work for the SIMD units'
  latency to be hidden; GFLOP/s = flops / time, the best of ``repeats``;
- ``stream.comp``: a 64 MiB storage buffer copied into another (read +
  write: 128 MiB moved), read alone (summed per lane) and written alone,
  GB/s = bytes / time, the best of ``repeats``; the memory roof is the
  highest of the three.

``floor_ms(flops, bytes, roof)`` is the roofline's lower bound on a pass's
time: max(flops / peak rate, bytes / the memory roof). The bench's work model of
each pass (``pass_work``) gives the flops and bytes, counted from the
formulas and the buffers each pass must read and write at the least.
"""

from __future__ import annotations

import dataclasses

import numpy as np

from polyshade.gpu.commands import CommandPool, Recording
from polyshade.gpu.memory import Buffer
from polyshade.gpu.pipeline import ComputePass

CHAINS, ITERATIONS = 16, 1024  # 16 chains: 8 and 24 measured no faster
STREAM_BYTES = 64 << 20  # per buffer: within lavapipe's 128 MiB maxStorageBufferRange
PER_LANE = 16


@dataclasses.dataclass
class Roof:
    gflops: float  # fp32, fma counted as 2 flops
    copy_gbs: float  # read + write, bytes moved / s
    read_gbs: float  # read only
    write_gbs: float  # written only

    @property
    def gbs(self) -> float:
        """The memory roof: the highest of the three streaming rates (the least time any bytes can take)."""
        return max(self.copy_gbs, self.read_gbs, self.write_gbs)

    def best(self, other: "Roof") -> "Roof":
        """The higher of two measurements, each figure on its own (the machine is shared: its limit is
        what it reached when least disturbed)."""
        return Roof(*(max(a, b) for a, b in zip(dataclasses.astuple(self), dataclasses.astuple(other))))


def measure(ctx, repeats: int = 5, lanes: int = 1 << 16) -> Roof:
    pool = CommandPool(ctx)
    made = []
    try:
        seed = Buffer(ctx, 16 * (2 + CHAINS), name="seed")
        seed.write(np.r_[[0.999] * 4, [1e-4] * 4, np.linspace(0.1, 0.9, 4 * CHAINS)].astype(np.float32))
        sink = Buffer(ctx, 16 * lanes, name="sink")
        src = Buffer(ctx, STREAM_BYTES, name="src")
        src.write(np.ones(STREAM_BYTES // 4, np.float32))
        dst = Buffer(ctx, STREAM_BYTES, name="dst")
        made += [seed, sink, src, dst]
        fma = ComputePass(ctx, "bench/fma.comp", bindings={0: "storage", 1: "storage"},
                          defines={"CHAINS": CHAINS, "ITERATIONS": ITERATIONS}, name="fma")
        fma.bind({0: seed, 1: sink})
        elements = STREAM_BYTES // 16
        groups = elements // (PER_LANE * 64)
        copy = ComputePass(ctx, "bench/stream.comp", bindings={0: "storage", 1: "storage"},
                           defines={"PER_LANE": PER_LANE, "COPY": 1}, name="copy")
        copy.bind({0: src, 1: dst})
        read = ComputePass(ctx, "bench/stream.comp", bindings={0: "storage", 1: "storage"},
                           defines={"PER_LANE": PER_LANE, "COPY": 0}, name="read")
        read.bind({0: src, 1: dst})
        write = ComputePass(ctx, "bench/stream.comp", bindings={0: "storage", 1: "storage"},
                            defines={"PER_LANE": PER_LANE, "COPY": 2}, name="write")
        write.bind({0: src, 1: dst})
        made += [fma, copy, read, write]
        rec = Recording(ctx, pool)
        made.append(rec)
        rec.begin()
        rec.mark("start")
        rec.dispatch(fma, (lanes // 64,))
        rec.mark("fma")
        rec.barrier()
        rec.mark("b0")
        rec.dispatch(copy, (groups,))
        rec.mark("copy")
        rec.barrier()
        rec.mark("b1")
        rec.dispatch(read, (groups,))
        rec.mark("read")
        rec.barrier()
        rec.mark("b2")
        rec.dispatch(write, (groups,))
        rec.mark("write")
        rec.barrier()
        rec.mark("b3")
        # the copy last again: dst ends as a copy of src, which is checked below
        rec.dispatch(copy, (groups,))
        rec.mark("copy2")
        rec.barrier()
        rec.mark("b4")
        rec.dispatch(read, (groups,))
        rec.mark("read2")
        rec.end()
        best = {"fma": np.inf, "copy": np.inf, "read": np.inf, "write": np.inf}
        for _ in range(repeats + 1):  # the first run compiles the shaders: not counted
            rec.submit()
            t = rec.timings()
            if _:
                for k in best:
                    best[k] = min(best[k], t[k], t.get(k + "2", np.inf))
        # the copy's last element, and the read's sums (PER_LANE ones a component) at the front
        if not (np.allclose(dst.array(np.float32, 4, STREAM_BYTES - 16), 1.0)
                and np.allclose(dst.array(np.float32, 4), PER_LANE)):
            raise RuntimeError("roofline: the stream passes did not move the data")
        flops = 2.0 * 4 * CHAINS * ITERATIONS * lanes
        return Roof(gflops=flops / (best["fma"] * 1e6), copy_gbs=2 * STREAM_BYTES / (best["copy"] * 1e6),
                    read_gbs=STREAM_BYTES / (best["read"] * 1e6), write_gbs=STREAM_BYTES / (best["write"] * 1e6))
    finally:
        ctx.wait_idle()
        for obj in reversed(made):
            obj.destroy()
        pool.destroy()


def floor_ms(flops: float, nbytes: float, roof: Roof) -> float:
    """The roofline's least time for ``flops`` and ``nbytes``: whichever limit binds."""
    return max(flops / (roof.gflops * 1e6), nbytes / (roof.gbs * 1e6))


# -- the work of each pass of the compute backend -------------------------------------------
# Flops per item, counted from the formulas: an add or multiply = 1, an fma
# = 2, a divide, sqrt or inversesqrt = 1 (one instruction each on AVX2);
# pow = exp2(n log2 x) = 30, since a CPU has no instruction for either and
# llvmpipe evaluates each as a range reduction and a polynomial of ~12
# operations. float64 counted like float32 (which flatters the floor:
# lavapipe's fp64 is no faster).
# Bytes: what a pass must read and write at the least (its inputs once, its
# outputs once), in the widths the contract asks for.
VERTEX_FLOPS = 28  # a 4 x 4 matrix by a point (fp64 clip position)
FACET_FLOPS = 150  # face normal, facing, 3 x 3 weights inverse, snapping, bounding box
RASTER_FLOPS = 12  # three edge functions and the depth plane at a pixel (incremental)
# one light: N.L 5, R = 2 (N.L) N - L 6, R.V 5, pow 30, the diffuse and specular terms 8, times I and
# summed 6 = 60; a point light also: L - P 3, its length 6, L normalized 4, the attenuation 9 = 82
LIGHT_FLOPS = {"directional": 60, "point": 82}
# the weights: M (dx, dy, 1) 15 and their normalization 6; then Gouraud's colour 15, or Phong's
# position and normal 30 and the normal normalized 9
INTERP_FLOPS = {"flat": 0, "gouraud": 36, "phong": 60}


def pass_work(mode: str, *, vertices: int, faces: int, pixels: int, covered: int, n_dir: int, n_point: int) -> dict:
    """{pass: (flops, bytes)} of one frame of the compute backend at the least."""
    light = n_dir * LIGHT_FLOPS["directional"] + n_point * LIGHT_FLOPS["point"]
    work = {
        "clear": (0.0, 8.0 * pixels),  # the visibility buffer's 8 bytes a pixel, written
        "vertex": (vertices * (VERTEX_FLOPS + (light if mode == "gouraud" else 0)),
                   vertices * (32 + 32 + (16 + 16 if mode == "gouraud" else 0))),  # dvec4 in and out (+ N, colour)
        # indices in, weights and box out a face; each vertex's clip position read once (shared corners
        # come from cache: the least traffic)
        "facet": (faces * (FACET_FLOPS + (light if mode == "flat" else 0)), faces * (16 + 48) + vertices * 32),
        "raster": (covered * RASTER_FLOPS, 8.0 * covered),  # one 64-bit key a covered pixel
        "shade": (covered * (INTERP_FLOPS[mode] + (light if mode == "phong" else 0)),
                  8.0 * pixels + 16.0 * pixels),  # key read, float colour written
    }
    return {k: (float(f), float(b)) for k, (f, b) in work.items()}
