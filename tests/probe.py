"""Run a probe shader of tests/shaders/ once per item of an input buffer and read its raw output back.

A probe evaluates shader functions (a guard, a lighting model) on inputs a
test chooses, with no clamp on the way out, so that what a whole scene would
hide can be checked directly.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from polyshade.gpu.commands import Recording
from polyshade.gpu.memory import Buffer
from polyshade.gpu.pipeline import ComputePass

SHADERS = Path(__file__).resolve().parent / "shaders"


def run_probe(renderer, shader: str, inputs, outputs: int, defines: dict, model=None) -> np.ndarray:
    """``outputs`` vec4 results of tests/shaders/``shader`` dispatched once per output, (outputs, 4) float32."""
    ctx = renderer.ctx
    data = np.ascontiguousarray(inputs, dtype=np.float32).reshape(-1, 4)
    cp = ComputePass(ctx, str(SHADERS / shader), bindings={0: "storage", 1: "storage"}, defines=defines,
                     name=Path(shader).stem, model=model)
    src, dst = Buffer(ctx, data.nbytes), Buffer(ctx, 16 * outputs)
    rec = Recording(ctx, renderer.pool)
    try:
        src.write(data)
        cp.bind({0: src, 1: dst})
        rec.begin()
        rec.dispatch(cp, (outputs, 1, 1))
        rec.barrier()
        rec.end()
        rec.submit()
        out = dst.array(np.float32, 4 * outputs).reshape(outputs, 4).copy()
    finally:
        rec.destroy()
        src.destroy()
        dst.destroy()
        cp.destroy()
    ctx.check_validation()
    return out
